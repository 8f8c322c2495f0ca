"""The tokenizers a RigFormer can be trained on, by name, and what every tokenizer offers.

:data:`TOKENIZERS` is the one list of trainable tokenizers: a config's ``tokenizer`` field
names one of them and :func:`make_tokenizer` builds it, a
:class:`~autoconnect_lite.tokenizer.common.Tokenizer`.

Explained in lesson 01.
"""

from __future__ import annotations

from .autoconnect import AutoConnectTokenizer, UnsortedAutoConnectTokenizer
from .baselines import MagicHierTokenizer
from .common import Tokenizer

#: Tokenizers a RigFormer can be trained on, by config name (DESIGN §3):
#: ``autoconnect_unsorted`` is Auto-Connect with siblings in no particular order (the
#: height-sorting ablation of lesson 02's appendix).
TOKENIZERS: dict[str, type] = {
    "autoconnect": AutoConnectTokenizer,
    "magic_hier": MagicHierTokenizer,
    "autoconnect_unsorted": UnsortedAutoConnectTokenizer,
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
