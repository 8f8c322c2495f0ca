"""Skeletons as token sequences: Auto-Connect's connectivity-preserving tokenizer, its
grammar for constrained decoding, and the baselines it is compared with (DESIGN §3).

Explained in lesson 01.
"""

from .autoconnect import AutoConnectTokenizer
from .baselines import (
    ChainTokenizer,
    MagicHierTokenizer,
    MagicSpatialTokenizer,
    RepairReport,
    RepairWarning,
)
from .common import TokenizationError
from .grammar import AutoConnectGrammar

__all__ = [
    "AutoConnectGrammar",
    "AutoConnectTokenizer",
    "ChainTokenizer",
    "MagicHierTokenizer",
    "MagicSpatialTokenizer",
    "RepairReport",
    "RepairWarning",
    "TokenizationError",
]
