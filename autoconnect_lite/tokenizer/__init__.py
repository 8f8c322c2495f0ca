"""Skeletons as token sequences: Auto-Connect's connectivity-preserving tokenizer, its
grammar for constrained decoding (one sequence at a time, or a batch as tensors), the baselines it is compared with (DESIGN §3), and the
one registry of trainable tokenizers with the level rule they share.

Explained in lesson 01.
"""

from .autoconnect import AutoConnectTokenizer, UnsortedAutoConnectTokenizer
from .baselines import (
    ChainTokenizer,
    MagicHierTokenizer,
    MagicSpatialTokenizer,
    RepairReport,
    RepairWarning,
)
from .batched import BatchedGrammar
from .common import (
    LevelCounter,
    TokenizationError,
    pad_sequences,
    stream_level_ids,
    strip_padding,
)
from .grammar import AutoConnectGrammar
from .registry import TOKENIZERS, Tokenizer, make_tokenizer

__all__ = [
    "TOKENIZERS",
    "AutoConnectGrammar",
    "AutoConnectTokenizer",
    "BatchedGrammar",
    "ChainTokenizer",
    "LevelCounter",
    "MagicHierTokenizer",
    "MagicSpatialTokenizer",
    "RepairReport",
    "RepairWarning",
    "TokenizationError",
    "Tokenizer",
    "UnsortedAutoConnectTokenizer",
    "make_tokenizer",
    "pad_sequences",
    "stream_level_ids",
    "strip_padding",
]
