"""Skinning weight prediction with a geodesic-aware bone selection (paper §3.3, DESIGN §7).

- :mod:`.metrics`: :func:`skinning_metrics` (precision, recall, avg L1, avg dist);
- :mod:`.features`: per-(vertex, joint) inputs built from :mod:`autoconnect_lite.skinning.geodesic`;
- :mod:`.model`: the bone probability module, top-k selection, the weight predictor;
- :mod:`.train`: training on the zoo; :mod:`.checkpoint`: safetensors I/O;
- :mod:`.evaluation`: scoring a checkpoint on zoo test characters (``evaluate-skin``).

Explained in lesson 05.
"""

from .checkpoint import load_checkpoint, save_checkpoint
from .features import SkinFeatures, compute_features, pair_features
from .metrics import INFLUENCE_THRESHOLD, SkinningMetrics, mean_metrics, skinning_metrics
from .model import (
    BoneProbabilityModule,
    SkinningConfig,
    SkinningModel,
    WeightPredictor,
    top_k_joints,
)

__all__ = [
    "INFLUENCE_THRESHOLD",
    "BoneProbabilityModule",
    "SkinFeatures",
    "SkinningConfig",
    "SkinningMetrics",
    "SkinningModel",
    "WeightPredictor",
    "compute_features",
    "load_checkpoint",
    "mean_metrics",
    "pair_features",
    "save_checkpoint",
    "skinning_metrics",
    "top_k_joints",
]
