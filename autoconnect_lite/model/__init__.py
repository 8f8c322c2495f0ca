"""The RigFormer model: config presets, Perceiver shape encoder, decoder with KV cache,
and safetensors checkpoints.

Explained in lesson 02.
"""

from .checkpoint import (
    ancestry,
    dpo_reference,
    lineage_from,
    load_checkpoint,
    read_config,
    save_checkpoint,
    warm_start,
    weights_digest,
)
from .config import PRESETS, TOKENIZERS, Augmentation, RigFormerConfig
from .encoder import FourierFeatures, LocalPatchEncoder, PointEncoder, farthest_point_indices
from .rigformer import DecodeState, RigFormer, decoder_input, next_token_loss

__all__ = [
    "PRESETS",
    "TOKENIZERS",
    "Augmentation",
    "DecodeState",
    "FourierFeatures",
    "LocalPatchEncoder",
    "PointEncoder",
    "RigFormer",
    "RigFormerConfig",
    "ancestry",
    "decoder_input",
    "dpo_reference",
    "farthest_point_indices",
    "lineage_from",
    "load_checkpoint",
    "next_token_loss",
    "read_config",
    "save_checkpoint",
    "warm_start",
    "weights_digest",
]
