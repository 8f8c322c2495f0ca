"""What every tokenizer shares: the error type, checking a token stream, quantizing joints.

All tokenizers of the course write coordinates into the same ``2**bits`` bins per axis
(DESIGN §3); their special tokens come after the bins.

Explained in lesson 01.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from ..skeleton import Skeleton, quantize

if TYPE_CHECKING:  # torch is imported where tensors are made: the tokenizer needs none
    import torch

#: How far outside the normalized cube ``[-0.5, 0.5]^3`` a joint may lie before encoding
#: refuses it. Within the margin coordinates are clipped into the outer bins as DESIGN §3
#: says; beyond it the skeleton was almost certainly not normalized, and clipping would
#: silently move joints.
OUTSIDE_MARGIN = 0.5


@runtime_checkable
class Tokenizer(Protocol):
    """What the course's code needs of a tokenizer (DESIGN §0).

    Coordinate bins are ids ``0 … n_bins - 1``; the special ids come after them.
    Auto-Connect also has ``E1`` and ``E2`` (the level structure, read by
    :class:`LevelCounter`); the baselines have their own. Data batches, grammar-constrained
    sampling and likelihoods take any object of this shape.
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

    def decode(self, tokens) -> Skeleton:
        """The skeleton ``tokens`` spell; raises ``TokenizationError`` when malformed."""
        ...


class TokenizationError(ValueError):
    """A malformed token stream (or a skeleton that cannot be written as tokens).

    The message names the position in the stream and what was expected there.
    """


def check_bits(bits) -> int:
    """Validate the number of bits per axis (1 … 16) and return it as an int."""
    if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 1 <= bits <= 16:
        raise ValueError(f"bits must be an integer between 1 and 16, got {bits!r}")
    return int(bits)


def quantize_skeleton(skeleton: Skeleton, bits: int) -> np.ndarray:
    """Bins of every joint of ``skeleton``, refusing joints far outside the unit cube.

    Parameters
    ----------
    skeleton : Skeleton
        A skeleton in the normalized frame (DESIGN §1).
    bits : int
        Bits per axis.

    Returns
    -------
    (J, 3) array of int64
        ``clip(floor((x + 0.5) * 2**bits), 0, 2**bits - 1)`` per axis.

    Raises
    ------
    TokenizationError
        When ``skeleton`` is not a :class:`Skeleton`, or a joint lies more than
        :data:`OUTSIDE_MARGIN` outside ``[-0.5, 0.5]^3`` (not normalized).
    """
    if not isinstance(skeleton, Skeleton):
        raise TokenizationError(f"expected a Skeleton to encode, got {type(skeleton).__name__}")
    far = np.abs(skeleton.joints) > 0.5 + OUTSIDE_MARGIN
    if far.any():
        j = int(np.flatnonzero(far.any(axis=1))[0])
        raise TokenizationError(
            f"joint {j} ({skeleton.names[j]!r}) at {np.round(skeleton.joints[j], 4).tolist()} "
            f"lies far outside the normalized cube [-0.5, 0.5]^3; normalize the character "
            "first (autoconnect_lite.normalize)"
        )
    return quantize(skeleton.joints, bits)


def as_token_list(tokens, vocab_size: int) -> list[int]:
    """Check that ``tokens`` is a 1-D sequence of integer ids below ``vocab_size``.

    Parameters
    ----------
    tokens : sequence of int, (T,) numpy array or (T,) torch tensor
        The stream to check.
    vocab_size : int
        Ids must lie in ``0 … vocab_size - 1``.

    Returns
    -------
    list of int

    Raises
    ------
    TokenizationError
        Naming the first position that is not a valid id, or the wrong shape.
    """
    ids, error = split_token_ids(tokens, vocab_size)
    if error is not None:
        raise TokenizationError(error)
    return ids


def split_token_ids(tokens, vocab_size: int) -> tuple[list[int], str | None]:
    """The ids before the first invalid entry of ``tokens``, and what is wrong with it.

    Like :func:`as_token_list`, but an entry that is not an id of the vocabulary (a float
    that is not an integer, a negative or too large value) ends the list instead of
    raising, for lenient decoding.

    Returns
    -------
    ids : list of int
        The valid ids before the first invalid entry (all of them when none is).
    error : str or None
        ``"position P: token … is not …"`` for the first invalid entry, else ``None``.

    Raises
    ------
    TokenizationError
        When ``tokens`` is not a 1-D sequence of numbers at all.
    """
    if hasattr(tokens, "detach") and hasattr(tokens, "cpu"):  # a torch tensor
        tokens = tokens.detach().cpu().numpy()
    try:
        arr = np.asarray(tokens)
    except (TypeError, ValueError) as exc:
        raise TokenizationError(f"tokens must be a 1-D sequence of integer ids: {exc}") from None
    if arr.ndim != 1:
        raise TokenizationError(f"tokens must be a 1-D sequence of ids, got shape {arr.shape}")
    if arr.dtype.kind == "b" or (arr.dtype.kind not in "iuf" and len(arr)):
        raise TokenizationError(f"tokens must be integer ids, got dtype {arr.dtype}")
    not_integer = np.zeros(len(arr), dtype=bool)
    if arr.dtype.kind == "f":
        not_integer = ~np.isfinite(arr) | (arr != np.round(arr))
    out_of_range = ~not_integer & ((arr < 0) | (arr >= vocab_size))
    bad = np.flatnonzero(not_integer | out_of_range)
    if not len(bad):
        return arr.astype(np.int64).tolist(), None
    pos = int(bad[0])
    if not_integer[pos]:
        error = f"position {pos}: token {arr[pos].item()!r} is not an integer id"
    else:
        error = (
            f"position {pos}: token {arr[pos].item()!r} is not an id of this vocabulary "
            f"(0 … {vocab_size - 1})"
        )
    return arr[:pos].astype(np.int64).tolist(), error


class LevelCounter:
    """The level-id rule of DESIGN §3, read one token at a time.

    A token's level is the number of ``E2`` before it, except ``EOS``, which carries the
    deepest level (one less, never below 0); ``BOS`` and the root segment are level 0 and
    everything after ``EOS`` (padding) is 0. On a valid sequence this is the level whose
    segment each token belongs to; it is defined on any stream, so unconstrained sampling
    can embed what it wrote. A tokenizer without ``E2`` (the MagicArticulate baseline)
    gives 0 everywhere.

    Parameters
    ----------
    tokenizer : a tokenizer of :mod:`autoconnect_lite.tokenizer`
        Only its ``EOS`` and (optional) ``E2`` ids are read.

    Examples
    --------
    >>> from autoconnect_lite.tokenizer import AutoConnectTokenizer
    >>> tk = AutoConnectTokenizer(bits=7)
    >>> counter = LevelCounter(tk)
    >>> [counter.feed(t) for t in (tk.BOS, 64, 64, 64, tk.E2, tk.EOS, tk.PAD)]
    [0, 0, 0, 0, 0, 0, 0]
    """

    __slots__ = ("_e2", "_eos", "done", "e2_seen")

    def __init__(self, tokenizer: Tokenizer):
        e2 = getattr(tokenizer, "E2", None)
        self._e2 = None if e2 is None else int(e2)
        self._eos = int(tokenizer.EOS)
        self.e2_seen = 0
        self.done = False

    @property
    def level(self) -> int:
        """Level id that the next token carries unless it is ``EOS``."""
        return 0 if self._e2 is None or self.done else self.e2_seen

    def level_of(self, token: int) -> int:
        """Level id that ``token`` would carry if it came next."""
        if int(token) == self._eos and self.level:
            return self.level - 1
        return self.level

    def copy(self) -> LevelCounter:
        """An independent counter in the same state."""
        other = object.__new__(LevelCounter)
        for name in LevelCounter.__slots__:
            setattr(other, name, getattr(self, name))
        return other

    def feed(self, token: int) -> int:
        """Consume ``token`` and return its level id."""
        level = self.level_of(token)
        token = int(token)
        self.e2_seen += token == self._e2
        self.done = self.done or token == self._eos
        return level


def stream_level_ids(tokens, tokenizer: Tokenizer) -> list[int]:
    """Level id of every token of a (possibly malformed) stream (:class:`LevelCounter`).

    Parameters
    ----------
    tokens : sequence of int (T,)
    tokenizer : a tokenizer of :mod:`autoconnect_lite.tokenizer`

    Returns
    -------
    list of int (T,)
    """
    counter = LevelCounter(tokenizer)
    return [counter.feed(t) for t in tokens]


def pad_sequences(
    sequences, pad: int, level_lists, length: int | None = None
) -> dict[str, torch.Tensor]:
    """Right-pad token lists into tensors ``tokens``, ``attention_mask``, ``level_ids``.

    Parameters
    ----------
    sequences : sequence of B token lists
    pad : int
        The tokenizer's ``PAD`` id.
    level_lists : sequence of B level-id lists, each as long as its sequence
    length : int, optional
        T, at least the longest sequence; default: the longest.

    Returns
    -------
    dict of torch tensors
        ``tokens`` (B, T) long padded with ``pad``; ``attention_mask`` (B, T) bool, ``True``
        on real tokens; ``level_ids`` (B, T) long, 0 on padding.
    """
    import torch

    t = max(len(s) for s in sequences) if length is None else int(length)
    b = len(sequences)
    tokens = torch.full((b, t), pad, dtype=torch.long)
    levels = torch.zeros((b, t), dtype=torch.long)
    mask = torch.zeros((b, t), dtype=torch.bool)
    for i, (s, lv) in enumerate(zip(sequences, level_lists, strict=True)):
        tokens[i, : len(s)] = torch.as_tensor(s, dtype=torch.long)
        levels[i, : len(s)] = torch.as_tensor(lv, dtype=torch.long)
        mask[i, : len(s)] = True
    return {"tokens": tokens, "attention_mask": mask, "level_ids": levels}


def strip_padding(tokens, pad: int) -> list[int]:
    """Inverse of :func:`pad_sequences` for one row: the tokens before the trailing ``pad`` run.

    Parameters
    ----------
    tokens : (T,) sequence of int (list, array or tensor row)
    pad : int
        The tokenizer's PAD id.

    Examples
    --------
    >>> strip_padding([130, 5, 133, 133], pad=133)
    [130, 5]
    """
    end = len(tokens)
    while end > 0 and int(tokens[end - 1]) == pad:
        end -= 1
    return [int(t) for t in tokens[:end]]
