"""The tokenizers a RigFormer can be trained on, by name, and what every tokenizer offers.

:data:`TOKENIZERS` is the one list of trainable tokenizers: a config's ``tokenizer`` field
names one of them and :func:`make_tokenizer` builds it. :class:`Tokenizer` is the protocol
that data, grammar-constrained sampling and likelihoods rely on (DESIGN §0 and §3).

Explained in lesson 01.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..skeleton import Skeleton
from .autoconnect import AutoConnectTokenizer
from .baselines import MagicHierTokenizer


@runtime_checkable
class Tokenizer(Protocol):
    """What the course's code needs of a tokenizer (DESIGN §0).

    Coordinate bins are ids ``0 … n_bins - 1``; the special ids come after them.
    Auto-Connect also has ``E1`` and ``E2`` (the level structure, read by
    :class:`~autoconnect_lite.tokenizer.common.LevelCounter`); the baselines have their own.
    """

    bits: int
    n_bins: int
    vocab_size: int
    BOS: int
    EOS: int
    PAD: int

    def encode(self, skeleton: Skeleton) -> list[int]:
        """Token ids of ``skeleton`` (normalized frame), ``BOS`` … ``EOS``."""
        ...

    def decode(self, tokens, strict: bool = True) -> Skeleton:
        """The skeleton ``tokens`` spell; raises ``TokenizationError`` when malformed."""
        ...


#: Tokenizers a RigFormer can be trained on, by config name (DESIGN §3).
TOKENIZERS: dict[str, type] = {
    "autoconnect": AutoConnectTokenizer,
    "magic_hier": MagicHierTokenizer,
}


def make_tokenizer(name: str, bits: int = 7) -> Tokenizer:
    """The tokenizer a RigFormer config names (a key of :data:`TOKENIZERS`).

    Examples
    --------
    >>> make_tokenizer("autoconnect").vocab_size
    133
    """
    try:
        cls = TOKENIZERS[name]
    except KeyError:
        choices = ", ".join(repr(k) for k in TOKENIZERS)
        raise ValueError(f"unknown tokenizer {name!r}; choose {choices}") from None
    return cls(bits=bits)
