"""What every tokenizer shares: the error type, checking a token stream, quantizing joints.

All tokenizers of the course write coordinates into the same ``2**bits`` bins per axis
(DESIGN §3); their special tokens come after the bins.

Explained in lesson 01.
"""

from __future__ import annotations

import numpy as np

from ..skeleton import Skeleton, quantize

#: How far outside the normalized cube ``[-0.5, 0.5]^3`` a joint may lie before encoding
#: refuses it. Within the margin coordinates are clipped into the outer bins as DESIGN §3
#: says; beyond it the skeleton was almost certainly not normalized, and clipping would
#: silently move joints.
OUTSIDE_MARGIN = 0.5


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
    if arr.dtype.kind == "b" or arr.dtype.kind not in "iuf" and len(arr):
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
