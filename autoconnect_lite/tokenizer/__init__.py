"""Skeletons as token sequences: Auto-Connect's connectivity-preserving tokenizer, its
grammar for constrained decoding (one sequence at a time, or a batch as tensors), the baselines it is compared with (DESIGN §3), and the
one registry of trainable tokenizers with the level rule they share.

The tokenizers and the one-sequence grammar are numpy algorithms and import no torch; the
batched grammar (:class:`~autoconnect_lite.tokenizer.batched.BatchedGrammar`, tensors for
constrained decoding) is imported when first used.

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


def __getattr__(name: str):
    """``BatchedGrammar`` on first use: it works on torch tensors, the rest does not."""
    if name == "BatchedGrammar":
        from .batched import BatchedGrammar

        return BatchedGrammar
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
