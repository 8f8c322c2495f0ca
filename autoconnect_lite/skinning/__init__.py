"""Skinning weight prediction with a geodesic-aware bone selection (paper §3.3, DESIGN §7).

- :mod:`.metrics`: :func:`skinning_metrics` (precision, recall, avg L1, avg dist);
- :mod:`.features`: per-(vertex, joint) inputs built from :mod:`autoconnect_lite.skinning.geodesic`;
- :mod:`.model`: the bone probability module, top-k selection, the weight predictor;
- :mod:`.predict`: weights for any mesh and skeleton, by a model or by inverse distance;
- :mod:`.train`: training on the zoo; :mod:`.checkpoint`: safetensors I/O;
- :mod:`.evaluation`: scoring a checkpoint on zoo test characters (``evaluate-skin``);
- :mod:`.bone_heat`: bone heat (Baran and Popović 2007, Blender's Automatic Weights), a
  baseline that needs no training;
- :mod:`.blender_baseline`: Blender's own Automatic Weights, run in ``.venv-blender``;
- :mod:`.real_rigs`: scoring weights against the artists' weights of real rigs
  (``evaluate-skin --real-rigs``).

Explained in lesson 05.
"""

from ..character import INFLUENCE_THRESHOLD
from .checkpoint import load_skinning_model, save_skinning_model
from .features import SkinFeatures, compute_features, pair_features, weight_features
from .metrics import SkinningMetrics, avg_l1, mean_metrics, skinning_metrics
from .model import (
    BoneProbabilityModule,
    SkinningConfig,
    SkinningModel,
    WeightPredictor,
    top_k_joints,
)
from .predict import inverse_distance_weights, predict_weights, welded_features
from .weld import weld

__all__ = [
    "INFLUENCE_THRESHOLD",
    "BoneProbabilityModule",
    "SkinFeatures",
    "SkinningConfig",
    "SkinningMetrics",
    "SkinningModel",
    "WeightPredictor",
    "avg_l1",
    "compute_features",
    "inverse_distance_weights",
    "load_skinning_model",
    "mean_metrics",
    "pair_features",
    "predict_weights",
    "save_skinning_model",
    "skinning_metrics",
    "top_k_joints",
    "weight_features",
    "weld",
    "welded_features",
]
