"""Auto-Connect's connectivity-preserving tokenizer (paper §3.1, DESIGN §3).

A skeleton tree is written breadth first, one level at a time::

    BOS  x y z(root)  E2
         [children of joint a]  E1  [children of joint b]  E1 …  E2      <- level 1
         [children of the first joint of level 1]  E1 …              E2  <- level 2
         …
    EOS

Each child is three coordinate tokens; ``E1`` closes the children of one parent (a leaf
above the deepest level still gets its ``E1``) and ``E2`` closes a level. The parent of
every joint is therefore implied by *where* it is written, so decoding always yields a
connected tree; bone-pair schemes (:mod:`.baselines`) must instead rediscover connectivity
from coincident coordinates. Siblings are written in canonical child order (ascending
quantized ``(z, y, x)``), the height-aware prior of the paper.

Length: ``3J + M + L + 2`` tokens for ``J`` joints, ``M`` joints above the deepest level and
``L`` levels.

Explained in lesson 01.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..skeleton import Skeleton, dequantize
from .common import (
    TokenizationError,
    as_token_list,
    check_bits,
    pad_sequences,
    quantize_skeleton,
    split_token_ids,
    stream_level_ids,
)
from .grammar import AutoConnectGrammar

if TYPE_CHECKING:  # torch is imported where tensors are made: the tokenizer needs none
    import torch

_AXES = "xyz"

#: How siblings are ordered: ``height`` is the paper's canonical (height-aware) order;
#: ``index`` writes them in the skeleton's joint order, which training shuffles for every
#: example (:func:`autoconnect_lite.pretrain.data.make_example`): the unsorted ablation.
SIBLING_ORDERS = ("height", "index")


def _index_children(skeleton: Skeleton) -> list[list[int]]:
    """Children of every joint in ascending joint index."""
    kids: list[list[int]] = [[] for _ in range(skeleton.n_joints)]
    for c, p in enumerate(skeleton.parents.tolist()):
        if p >= 0:
            kids[p].append(c)
    return kids


@dataclass
class _Parse:
    """What the parser read: the complete joints."""

    bins: list  # (3,) int lists of complete joints, in order of appearance
    parents: list  # parent index of each complete joint (-1 for the root)
    complete: bool  # EOS reached (and only padding after it)
    error: str | None  # why reading stopped early (None when complete)
    at_end: bool  # reading stopped because the tokens ran out


class _Stop(Exception):
    def __init__(self, message: str, at_end: bool):
        super().__init__(message)
        self.at_end = at_end


class AutoConnectTokenizer:
    """Connectivity-preserving tokenizer of Auto-Connect (DESIGN §3).

    Parameters
    ----------
    bits : int
        Bits per coordinate axis; ``n_bins = 2**bits`` coordinate tokens.

    Attributes
    ----------
    n_bins : int
        Number of coordinate bins ``n``; ids ``0 … n - 1`` are coordinates.
    E1, E2, BOS, EOS, PAD : int
        Special ids ``n``, ``n + 1``, ``n + 2``, ``n + 3``, ``n + 4``.
    vocab_size : int
        ``n + 5``.

    Examples
    --------
    >>> from autoconnect_lite import Skeleton
    >>> tok = AutoConnectTokenizer()
    >>> sk = Skeleton([[0, 0, -0.4], [0, 0, 0], [0.2, 0, 0]], [-1, 0, 1])
    >>> tokens = tok.encode(sk)
    >>> len(tokens) == 3 * 3 + 2 + 3 + 2
    True
    >>> tok.decode(tokens).parents.tolist()
    [-1, 0, 1]
    """

    def __init__(self, bits: int = 7, sibling_order: str = "height"):
        if sibling_order not in SIBLING_ORDERS:
            raise ValueError(
                f"sibling_order must be one of {', '.join(SIBLING_ORDERS)}, got {sibling_order!r}"
            )
        self.sibling_order = sibling_order
        self.bits = check_bits(bits)
        self.n_bins = 2**self.bits
        n = self.n_bins
        self.E1, self.E2, self.BOS, self.EOS, self.PAD = n, n + 1, n + 2, n + 3, n + 4
        self.vocab_size = n + 5

    def __repr__(self) -> str:
        return f"{type(self).__name__}(bits={self.bits})"

    # ------------------------------------------------------------------ encoding
    def encode(self, skeleton: Skeleton) -> list[int]:
        """Write a skeleton as a token sequence.

        Parameters
        ----------
        skeleton : Skeleton
            In the normalized frame; coordinates are clipped into the outer bins (joints
            far outside the cube are refused, see :func:`.common.quantize_skeleton`).
            Siblings are written in the skeleton's canonical child order, which DESIGN §2
            fixes at 7 bits whatever ``bits`` is (with ``sibling_order="index"``, the
            ablation, in the skeleton's own joint order instead).

        Returns
        -------
        list of int
            ``3J + M + L + 2`` ids.

        Explained in lesson 01.
        """
        q = quantize_skeleton(skeleton, self.bits).tolist()
        children = (
            skeleton.children if self.sibling_order == "height" else _index_children(skeleton)
        )
        out = [self.BOS, *q[skeleton.root], self.E2]
        level = [skeleton.root]
        while True:
            below = []
            for j in level:
                for c in children[j]:
                    out.extend(q[c])
                    below.append(c)
                out.append(self.E1)
            if not below:
                break
            out.append(self.E2)
            level = below
        out[-len(level) :] = [self.EOS]  # the deepest level's joints get no E1
        return out

    def encode_tensor(self, skeleton: Skeleton) -> torch.Tensor:
        """:meth:`encode` as a (T,) long tensor."""
        import torch

        return torch.tensor(self.encode(skeleton), dtype=torch.long)

    def batch_encode(self, skeletons, max_len: int | None = None) -> dict[str, torch.Tensor]:
        """Encode several skeletons into padded tensors.

        Parameters
        ----------
        skeletons : sequence of Skeleton
        max_len : int, optional
            Pad every sequence to this length; a longer sequence raises
            :class:`TokenizationError` (it is never truncated). Default: the longest.

        Returns
        -------
        dict of torch tensors
            ``tokens`` (B, T) long, padded with ``PAD``; ``attention_mask`` (B, T) bool,
            ``True`` on real tokens; ``level_ids`` (B, T) long, 0 on padding.
        """
        seqs = [self.encode(s) for s in skeletons]
        if not seqs:
            raise ValueError("batch_encode needs at least one skeleton")
        longest = max(len(s) for s in seqs)
        T = longest if max_len is None else int(max_len)
        if longest > T:
            i = max(range(len(seqs)), key=lambda k: len(seqs[k]))
            raise TokenizationError(
                f"skeleton {i} needs {len(seqs[i])} tokens, more than max_len={T}"
            )
        return pad_sequences(seqs, self.PAD, [self.level_ids(s) for s in seqs], length=T)

    # ------------------------------------------------------------------ decoding
    def decode(self, tokens, strict: bool = True) -> Skeleton:
        """Read a skeleton back from a token sequence.

        Parameters
        ----------
        tokens : sequence of int, numpy array or torch tensor (T,)
            ``PAD`` tokens after ``EOS`` are ignored.
        strict : bool
            ``True``: the whole sequence must be valid and end with ``EOS``. ``False``:
            return the largest valid tree that the sequence spells before its first
            invalid token or its end (see :meth:`decode_prefix`).

        Returns
        -------
        Skeleton
            Joints in order of appearance, at bin centres; names ``joint_0`` ….

        Raises
        ------
        TokenizationError
            Strict: any malformed sequence, naming the position and what was expected
            there. Lenient: when not even the root is complete.

        Explained in lesson 01.
        """
        parse = self._parse(tokens)
        if strict and not parse.complete:
            raise TokenizationError(parse.error)
        if not parse.bins:
            raise TokenizationError(f"no complete root joint: {parse.error}")
        return Skeleton(dequantize(np.asarray(parse.bins), self.bits), parse.parents)

    def decode_prefix(self, tokens) -> Skeleton:
        """The largest valid tree a (possibly unfinished or partly invalid) sequence spells.

        Reading stops at the end of ``tokens`` or at the first token the grammar does not
        allow; every joint whose three coordinates were read is kept (its parent is always
        known by then). A half-written joint is dropped.

        Raises
        ------
        TokenizationError
            When not even the root joint is complete.
        """
        return self.decode(tokens, strict=False)

    def level_ids(self, tokens) -> list[int]:
        """Level id of every token (DESIGN §3).

        The level whose segment the token belongs to: ``BOS`` and the root segment 0,
        ``EOS`` the deepest level, padding after ``EOS`` 0.

        Parameters
        ----------
        tokens : sequence of int (T,)
            A valid sequence or a valid prefix of one.

        Returns
        -------
        list of int (T,)

        Raises
        ------
        TokenizationError
            When a token is not allowed where it stands.
        """
        parse = self._parse(tokens)
        if not parse.complete and not parse.at_end:
            raise TokenizationError(parse.error)
        return stream_level_ids(as_token_list(tokens, self.vocab_size), self)

    def token_strings(self, tokens) -> list[str]:
        """Readable names of the tokens: ``"BOS"``, ``"x64"``, ``"y12"``, ``"z90"``,
        ``"E1"``, …; coordinates are named by their axis (they come in x, y, z triples).

        Parameters
        ----------
        tokens : sequence of int (T,)

        Returns
        -------
        list of str (T,)
        """
        names = {self.E1: "E1", self.E2: "E2", self.BOS: "BOS", self.EOS: "EOS", self.PAD: "PAD"}
        out, k = [], 0
        for t in as_token_list(tokens, self.vocab_size):
            if t < self.n_bins:
                out.append(f"{_AXES[k % 3]}{t}")
                k += 1
            else:
                out.append(names[t])
        return out

    def grammar(self, max_joints: int | None = None, max_length: int | None = None):
        """A fresh :class:`AutoConnectGrammar` for this vocabulary."""
        return AutoConnectGrammar(self, max_joints=max_joints, max_length=max_length)

    # ------------------------------------------------------------------ the parser
    def _parse(self, tokens) -> _Parse:
        """Read ``tokens`` as far as they are valid (a recursive-descent twin of the
        grammar machine, kept separate so tests can check one against the other)."""
        toks, bad_id = split_token_ids(tokens, self.vocab_size)
        parse = self._parse_ids(toks)
        if bad_id is not None and (parse.complete or parse.at_end):
            # the ids ran out at an entry that is no id at all: that entry is the error
            parse.complete, parse.error, parse.at_end = False, bad_id, False
        return parse

    def _parse_ids(self, toks: list) -> _Parse:
        n, T = self.n_bins, len(toks)
        E1, E2, EOS, PAD = self.E1, self.E2, self.EOS, self.PAD
        names = {self.E1: "E1", self.E2: "E2", self.BOS: "BOS", self.EOS: "EOS", PAD: "PAD"}
        bins: list = []
        parents: list = []
        pos = 0

        def stop(expected: str):
            if pos >= T:
                raise _Stop(f"position {pos}: the sequence ended, expected {expected}", True)
            got = f"coordinate bin {toks[pos]}" if toks[pos] < n else names[toks[pos]]
            raise _Stop(f"position {pos}: got {got}, expected {expected}", False)

        def triple(parent: int, what: str) -> None:
            nonlocal pos
            for axis in range(3):
                if pos >= T or toks[pos] >= n:
                    stop(f"the {_AXES[axis]} coordinate of {what} (a bin 0 … {n - 1})")
                pos += 1
            bins.append(toks[pos - 3 : pos])
            parents.append(parent)

        try:
            if T == 0 or toks[0] != self.BOS:
                stop("BOS")
            pos = 1
            triple(-1, "the root")
            if pos >= T or toks[pos] != E2:
                stop("E2 closing level 0 (the root level has one joint)")
            pos += 1
            first, count, level = 0, 1, 0  # the previous level: its first joint and size
            while True:
                if pos < T and toks[pos] == EOS:
                    pos += 1
                    break
                if pos >= T or (toks[pos] != E1 and toks[pos] >= n):
                    opening = "a coordinate bin or E1" if count > 1 else "a coordinate bin"
                    stop(f"EOS or the first token of level {level + 1} ({opening})")
                level += 1
                start = len(bins)
                for k in range(count):
                    parent = first + k
                    while True:
                        if pos < T and toks[pos] == E1:
                            if k == count - 1 and len(bins) == start:
                                stop(
                                    f"the x coordinate of a child of joint {parent}: E1 here "
                                    f"would leave level {level} empty (a level whose joints "
                                    "all end without children must not be written)"
                                )
                            pos += 1
                            break
                        if pos >= T or toks[pos] >= n:
                            stop(
                                f"a coordinate bin (a child of joint {parent}) or E1 closing "
                                f"the children of joint {parent}"
                            )
                        triple(parent, f"joint {len(bins)}")
                if pos >= T or toks[pos] != E2:
                    stop(f"E2 closing level {level} (all its parents are closed)")
                pos += 1
                first, count = start, len(bins) - start
            while pos < T:
                if toks[pos] != PAD:
                    stop("PAD or the end of the sequence after EOS")
                pos += 1
        except _Stop as s:
            return _Parse(bins, parents, False, str(s), s.at_end)
        return _Parse(bins, parents, True, None, False)


class UnsortedAutoConnectTokenizer(AutoConnectTokenizer):
    """Auto-Connect with siblings in the skeleton's own joint order instead of the height
    order (``sibling_order="index"``): the sorting ablation of lesson 02's appendix, whose training
    shuffles the joint order of every example."""

    def __init__(self, bits: int = 7):
        super().__init__(bits, sibling_order="index")
