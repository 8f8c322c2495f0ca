"""The tokenizers Auto-Connect is compared with (DESIGN §3, paper Table 3).

- :class:`MagicHierTokenizer` and :class:`MagicSpatialTokenizer` (MagicArticulate): every
  bone is six coordinate tokens, parent xyz then child xyz; the two differ only in the
  order of the bones. ``6(J - 1) + 2`` tokens.
- :class:`ChainTokenizer` (UniRig-like): joints in depth-first preorder; a joint whose
  parent is not the joint just before it is preceded by ``BRANCH`` and its parent's xyz.
  ``3J + 4(leaves - 1) + 2`` tokens.

None of these sequences says *which* joint a coordinate triple refers to: decoding
rediscovers the joints by merging coincident endpoints (identical bins), as MagicArticulate
does. That works on clean sequences, but a single perturbed coordinate (what a sampler
produces) makes an endpoint match nothing, and the decoder must repair the result into a
tree. Every decoder here returns the repaired skeleton together with a
:class:`RepairReport` saying what it had to do (``decode_with_report``); plain ``decode``
issues a :class:`RepairWarning` when anything was repaired, never silently. Only a
malformed stream (wrong special tokens, a truncated triple) raises
:class:`~.common.TokenizationError`.

Explained in lesson 01.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..skeleton import Skeleton, dequantize
from .autoconnect import AutoConnectTokenizer
from .common import (
    TokenizationError,
    Tokenizer,
    as_token_list,
    check_bits,
    quantize_skeleton,
)


class RepairWarning(UserWarning):
    """A baseline decoder had to repair the skeleton its tokens spelled."""


@dataclass
class RepairReport:
    """What a baseline decoder had to repair to turn its tokens into a tree.

    Joint indices refer to the decoded skeleton (joints in order of first appearance).

    Attributes
    ----------
    n_items : int
        Bones read (bone-pair schemes) or joints read (chains).
    n_joints : int
        Joints after merging coincident endpoints.
    self_loops : list of int
        Bones whose two endpoints coincide; dropped.
    duplicate_bones : list of int
        Bones repeating an earlier bone; dropped.
    unseen_parents : list of int
        Hierarchical order only: bones whose parent endpoint matched no earlier joint
        (the parent should have been written before).
    extra_parents : list of (int, int)
        ``(joint, parent)``: a bone that would give ``joint`` a second parent (or give the
        root one); dropped, the first bone wins.
    cycles_broken : list of int
        Joints whose parent link was cut because the parent links formed a cycle.
    extra_roots : list of (int, int)
        ``(joint, attached_to)``: a piece not connected to the root, attached by its top
        joint to the nearest joint already in the tree.
    unmatched_branches : list of (int, int)
        Chains only: ``(joint, attached_to)``: the parent written after ``BRANCH`` matched
        no earlier joint; attached to the nearest earlier joint.
    ambiguous_branches : list of int
        Chains only: joints whose ``BRANCH`` parent matched several earlier joints (the
        most recent one on the current path was taken).
    root_guessed : bool
        Spatial order only: not exactly one joint was parentless, so the root was taken as
        the candidate nearest the centre of the normalized frame.
    """

    n_items: int = 0
    n_joints: int = 0
    self_loops: list = field(default_factory=list)
    duplicate_bones: list = field(default_factory=list)
    unseen_parents: list = field(default_factory=list)
    extra_parents: list = field(default_factory=list)
    cycles_broken: list = field(default_factory=list)
    extra_roots: list = field(default_factory=list)
    unmatched_branches: list = field(default_factory=list)
    ambiguous_branches: list = field(default_factory=list)
    root_guessed: bool = False

    _FIELDS = (
        "self_loops",
        "duplicate_bones",
        "unseen_parents",
        "extra_parents",
        "cycles_broken",
        "extra_roots",
        "unmatched_branches",
        "ambiguous_branches",
    )

    @property
    def repaired(self) -> bool:
        """Whether the decoder changed anything the tokens spelled."""
        return self.root_guessed or any(getattr(self, f) for f in self._FIELDS)

    def summary(self) -> str:
        """One line listing the repairs (``"no repairs"`` when there were none)."""
        parts = [
            f"{len(getattr(self, f))} {f.replace('_', ' ')}"
            for f in self._FIELDS
            if getattr(self, f)
        ]
        if self.root_guessed:
            parts.append("root guessed")
        return ", ".join(parts) if parts else "no repairs"


# ---------------------------------------------------------------------- shared pieces
class _BaselineTokenizer(ABC):
    """Coordinate bins ``0 … n - 1`` followed by the scheme's special tokens."""

    _specials: tuple[str, ...] = ()
    #: Special ids every scheme has, numbered after the bins in ``_specials`` order.
    BOS: int
    EOS: int
    PAD: int

    @abstractmethod
    def encode(self, skeleton: Skeleton) -> list[int]:
        """Token ids of ``skeleton`` (normalized frame), ``BOS`` … ``EOS``."""

    @abstractmethod
    def decode_with_report(self, tokens) -> tuple[Skeleton, RepairReport]:
        """The skeleton the tokens spell, repaired into a tree, and what was repaired."""

    def __init__(self, bits: int = 7):
        self.bits = check_bits(bits)
        self.n_bins = 2**self.bits
        for k, name in enumerate(self._specials):
            setattr(self, name, self.n_bins + k)
        self.vocab_size = self.n_bins + len(self._specials)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(bits={self.bits})"

    def decode(self, tokens) -> Skeleton:
        """The skeleton the tokens spell, repaired into a tree if needed.

        Issues a :class:`RepairWarning` naming the repairs when there were any; use
        :meth:`decode_with_report` to get them as data.

        Raises
        ------
        TokenizationError
            For a malformed stream, naming the position and what was expected.
        """
        skeleton, report = self.decode_with_report(tokens)
        if report.repaired:
            warnings.warn(f"{type(self).__name__}: {report.summary()}", RepairWarning, stacklevel=2)
        return skeleton

    def token_name(self, t: int) -> str:
        """Readable name of token id ``t`` (``"coordinate bin 17"``, ``"EOS"``, …)."""
        if t < self.n_bins:
            return f"coordinate bin {t}"
        return {getattr(self, s): s for s in self._specials}.get(t, f"id {t}")

    def _body(self, tokens) -> tuple[list[int], int]:
        """Check ``BOS … EOS PAD*``; return the tokens between and their offset (1)."""
        toks = as_token_list(tokens, self.vocab_size)
        if not toks or toks[0] != self.BOS:
            got = "the end of the sequence" if not toks else self.token_name(toks[0])
            raise TokenizationError(f"position 0: got {got}, expected BOS")
        try:
            end = toks.index(self.EOS)
        except ValueError:
            raise TokenizationError(
                f"position {len(toks)}: the sequence ended without EOS"
            ) from None
        for pos in range(end + 1, len(toks)):
            if toks[pos] != self.PAD:
                raise TokenizationError(
                    f"position {pos}: got {self.token_name(toks[pos])}, expected PAD "
                    "or the end of the sequence after EOS"
                )
        return toks[1:end], 1

    def _bins_to_skeleton(self, bins: np.ndarray, parents) -> Skeleton:
        return Skeleton(dequantize(bins, self.bits), parents)


def _attach_pieces(parents: list, root: int, points: np.ndarray, report: RepairReport) -> None:
    """Make ``parents`` a tree rooted at ``root``: break cycles, attach loose pieces.

    Parameters
    ----------
    parents : list of int (J,)
        ``-1`` for joints without a parent; modified in place.
    root : int
    points : (J, 3) float array
        Joint positions, for "nearest joint" attachments.
    report : RepairReport
        Receives ``cycles_broken`` and ``extra_roots``.
    """
    J = len(parents)
    parents[root] = -1
    state = [0] * J  # 0 unknown, 1 on the current walk, 2 hangs from the root or a top
    state[root] = 2
    for start in range(J):
        walk = []
        j = start
        while j != -1 and state[j] == 0:
            state[j] = 1
            walk.append(j)
            j = parents[j]
        if j != -1 and state[j] == 1:  # the walk closed a cycle: cut its earliest joint
            cycle = walk[walk.index(j) :]
            cut = min(cycle)
            parents[cut] = -1
            report.cycles_broken.append(cut)
        for k in walk:
            state[k] = 2
    children: list[list[int]] = [[] for _ in range(J)]
    for c, p in enumerate(parents):
        if p >= 0:
            children[p].append(c)
    reached = np.zeros(J, dtype=bool)

    def reach(top: int) -> None:
        stack = [top]
        while stack:
            j = stack.pop()
            reached[j] = True
            stack.extend(children[j])

    reach(root)
    for top in range(J):
        if top == root or parents[top] != -1:
            continue
        inside = np.flatnonzero(reached)
        d = np.linalg.norm(points[inside] - points[top], axis=1)
        target = int(inside[np.argmin(d)])
        parents[top] = target
        report.extra_roots.append((top, target))
        reach(top)


# ---------------------------------------------------------------------- MagicArticulate
class _BonePairTokenizer(_BaselineTokenizer):
    """MagicArticulate: ``BOS, (parent xyz, child xyz) per bone, EOS``; 6(J − 1) + 2.

    Subclasses define ``bones(skeleton)``, the (J − 1, 2) ``(parent, child)`` pairs in
    their order, and ``hierarchical`` (how the root is found when decoding).
    """

    _specials = ("BOS", "EOS", "PAD")
    #: Bones in BFS order (the root is the first bone's parent) or in spatial order.
    hierarchical: bool

    @abstractmethod
    def bones(self, skeleton: Skeleton) -> np.ndarray:
        """(J − 1, 2) int64 ``(parent, child)`` joint pairs, in the scheme's order."""

    def encode(self, skeleton: Skeleton) -> list[int]:
        """``BOS``, six coordinate tokens per bone in :meth:`bones` order, ``EOS``.

        Raises
        ------
        TokenizationError
            For a one-joint skeleton: it has no bone to write.
        """
        q = quantize_skeleton(skeleton, self.bits)
        if skeleton.n_joints < 2:
            raise TokenizationError(
                "a bone-pair sequence cannot hold a skeleton with a single joint (no bones)"
            )
        bones = self.bones(skeleton)
        body = np.concatenate([q[bones[:, 0]], q[bones[:, 1]]], axis=1).reshape(-1)
        return [self.BOS, *body.tolist(), self.EOS]

    def decode_with_report(self, tokens) -> tuple[Skeleton, RepairReport]:
        """Rebuild the skeleton from bone pairs, merging coincident endpoints.

        Joints are the distinct endpoints in order of first appearance. The root is the
        first bone's parent (hierarchical order, as MagicArticulate) or the one joint that
        is no bone's child (spatial order). A joint claimed as child by several bones keeps
        the first; cycles are cut; pieces not connected to the root are attached by their
        top joint to the nearest joint of the tree. All of it is reported.

        Returns
        -------
        (Skeleton, RepairReport)

        Raises
        ------
        TokenizationError
            When the stream is not ``BOS``, a multiple of six coordinate tokens, ``EOS``
            (then only ``PAD``), or holds no bone.
        """
        body, offset = self._body(tokens)
        for k, t in enumerate(body):
            if t >= self.n_bins:
                raise TokenizationError(
                    f"position {offset + k}: got {self.token_name(t)}, expected a coordinate "
                    f"bin (bone {k // 6})"
                )
        if len(body) % 6:
            pos = offset + len(body)
            raise TokenizationError(
                f"position {pos}: got EOS, expected {6 - len(body) % 6} more coordinate "
                f"token(s) to complete bone {len(body) // 6} (6 per bone)"
            )
        if not body:
            raise TokenizationError("position 1: got EOS, expected a bone (6 coordinate tokens)")
        pairs = np.asarray(body, dtype=np.int64).reshape(-1, 2, 3)
        report = RepairReport(n_items=len(pairs))
        index: dict[tuple, int] = {}
        first_bins: list = []

        def joint_of(b) -> tuple[int, bool]:
            key = tuple(b.tolist())
            if key in index:
                return index[key], False
            index[key] = len(first_bins)
            first_bins.append(b)
            return index[key], True

        edges: list[tuple[int, int]] = []
        seen = set()
        for b, (pb, cb) in enumerate(pairs):
            p, p_new = joint_of(pb)
            c, _ = joint_of(cb)
            if p == c:
                report.self_loops.append(b)
                continue
            if (p, c) in seen:
                report.duplicate_bones.append(b)
                continue
            if self.hierarchical and p_new and edges:
                report.unseen_parents.append(b)
            seen.add((p, c))
            edges.append((p, c))
        J = len(first_bins)
        report.n_joints = J
        bins = np.asarray(first_bins, dtype=np.int64)
        points = dequantize(bins, self.bits)
        if not edges:  # every bone was a self loop: one joint
            return self._bins_to_skeleton(bins, [-1] * J), report
        if self.hierarchical:
            root = edges[0][0]
        else:
            is_child = np.zeros(J, dtype=bool)
            is_child[[c for _, c in edges]] = True
            candidates = np.flatnonzero(~is_child)
            if len(candidates) != 1:
                report.root_guessed = True
                pool = candidates if len(candidates) else np.arange(J)
                root = int(pool[np.argmin(np.linalg.norm(points[pool], axis=1))])
            else:
                root = int(candidates[0])
        parents = [-1] * J
        for p, c in edges:
            if c == root or parents[c] != -1:
                report.extra_parents.append((c, p))
            else:
                parents[c] = p
        _attach_pieces(parents, root, points, report)
        return self._bins_to_skeleton(bins, parents), report


class MagicHierTokenizer(_BonePairTokenizer):
    """MagicArticulate, hierarchical order: bones in BFS order of their child joint
    (canonical child order). Special ids ``BOS = n``, ``EOS = n + 1``, ``PAD = n + 2``.

    Explained in lesson 01.
    """

    hierarchical = True

    def bones(self, skeleton: Skeleton) -> np.ndarray:
        """(J − 1, 2) ``(parent, child)`` in BFS order of the child."""
        child = skeleton.bfs_order[1:]
        return np.stack([skeleton.parents[child], child], axis=1).astype(np.int64)


class MagicSpatialTokenizer(_BonePairTokenizer):
    """MagicArticulate, spatial order: bones sorted by the quantized ``(z, y, x)`` of the
    parent joint, then of the child (ties in BFS order). Special ids as
    :class:`MagicHierTokenizer`.

    Explained in lesson 01.
    """

    hierarchical = False

    def bones(self, skeleton: Skeleton) -> np.ndarray:
        """(J − 1, 2) ``(parent, child)`` sorted by parent then child ``(z, y, x)``."""
        q = quantize_skeleton(skeleton, self.bits)
        child = skeleton.bfs_order[1:]
        parent = skeleton.parents[child]
        qp, qc = q[parent], q[child]
        order = np.lexsort((qc[:, 0], qc[:, 1], qc[:, 2], qp[:, 0], qp[:, 1], qp[:, 2]))
        return np.stack([parent[order], child[order]], axis=1).astype(np.int64)


# ---------------------------------------------------------------------- UniRig-like chains
def dfs_preorder(skeleton: Skeleton) -> np.ndarray:
    """(J,) joint indices in depth-first preorder from the root, canonical child order."""
    order = []
    stack = [skeleton.root]
    children = skeleton.children
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children[j]))
    return np.asarray(order, dtype=np.int64)


class ChainTokenizer(_BaselineTokenizer):
    """UniRig-like chains: joints in DFS preorder (canonical child order); a joint whose
    parent is not the previous joint is written ``BRANCH, parent xyz, joint xyz``.

    Special ids ``BRANCH = n``, ``BOS = n + 1``, ``EOS = n + 2``, ``PAD = n + 3``.
    Length ``3J + 4(leaves - 1) + 2``.

    Explained in lesson 01.
    """

    _specials = ("BRANCH", "BOS", "EOS", "PAD")
    BRANCH: int

    def encode(self, skeleton: Skeleton) -> list[int]:
        """Write the DFS chains of ``skeleton``."""
        q = quantize_skeleton(skeleton, self.bits).tolist()
        out = [self.BOS]
        previous = -1
        for j in dfs_preorder(skeleton).tolist():
            p = int(skeleton.parents[j])
            if p != previous and p != -1:
                out.append(self.BRANCH)
                out.extend(q[p])
            out.extend(q[j])
            previous = j
        out.append(self.EOS)
        return out

    def decode_with_report(self, tokens) -> tuple[Skeleton, RepairReport]:
        """Rebuild the skeleton from chains.

        A joint written without ``BRANCH`` hangs from the joint before it. The parent
        written after ``BRANCH`` is matched to an earlier joint with the same bins,
        preferring the most recent one on the path from the previous joint to the root; a
        parent that matches no earlier joint is replaced by the nearest earlier joint and
        reported.

        Returns
        -------
        (Skeleton, RepairReport)

        Raises
        ------
        TokenizationError
            When the stream is malformed (``BRANCH`` first or twice in a row, a triple cut
            short, special tokens out of place), naming the position.
        """
        body, offset = self._body(tokens)
        n = self.n_bins
        report = RepairReport()
        bins: list = []
        parents: list = []
        index: dict[tuple, list] = {}
        path: list = []  # the previous joint and its ancestors, root first
        k = 0

        def triple(what: str) -> tuple:
            nonlocal k
            for axis in range(3):
                if k >= len(body) or body[k] >= n:
                    got = "EOS" if k >= len(body) else self.token_name(body[k])
                    raise TokenizationError(
                        f"position {offset + k}: got {got}, expected the {'xyz'[axis]} "
                        f"coordinate of {what}"
                    )
                k += 1
            return tuple(body[k - 3 : k])

        while k < len(body):
            j = len(bins)
            if body[k] != self.BRANCH and body[k] >= n:
                raise TokenizationError(
                    f"position {offset + k}: got {self.token_name(body[k])}, expected a "
                    "coordinate bin or BRANCH"
                )
            if body[k] == self.BRANCH:
                if j == 0:
                    raise TokenizationError(
                        f"position {offset + k}: got BRANCH, expected the root's x coordinate"
                    )
                k += 1
                key = triple(f"the parent of joint {j} (after BRANCH)")
                point = triple(f"joint {j}")
                parent = self._match_parent(key, index, path, bins, j, report)
            else:
                point = triple("the root" if j == 0 else f"joint {j}")
                parent = j - 1
            bins.append(point)
            parents.append(parent)
            index.setdefault(point, []).append(j)
            if parent >= 0 and path and path[-1] != parent:
                path = _path_to_root(parents, parent)
            path.append(j)
        if not bins:
            raise TokenizationError("position 1: got EOS, expected the root's x coordinate")
        report.n_items = report.n_joints = len(bins)
        return self._bins_to_skeleton(np.asarray(bins, dtype=np.int64), parents), report

    def _match_parent(self, key, index, path, bins, j, report) -> int:
        candidates = index.get(key, [])
        if not candidates:
            earlier = dequantize(np.asarray(bins, dtype=np.int64), self.bits)
            target = dequantize(np.asarray(key, dtype=np.int64), self.bits)
            parent = int(np.argmin(np.linalg.norm(earlier - target, axis=1)))
            report.unmatched_branches.append((j, parent))
            return parent
        on_path = set(path)
        preferred = [c for c in candidates if c in on_path] or candidates
        if len(preferred) > 1:
            report.ambiguous_branches.append(j)
        return preferred[-1]


def _path_to_root(parents: list, j: int) -> list:
    path = []
    while j >= 0:
        path.append(j)
        j = parents[j]
    return path[::-1]


# ---------------------------------------------------------------------- comparing lengths
#: Mean tokens per skeleton on Articulation-XL2.0 reported by the paper
#: (Table 3, ``tab:ab tokenize strategy`` in the .tex).
PAPER_TABLE3 = {"MagicArticulate": 201.00, "UniRig": 140.26, "Auto-Connect": 142.01}


def sequence_lengths(skeletons, bits: int = 7, encode=None) -> dict[str, np.ndarray]:
    """Tokens per skeleton under every scheme of the course.

    Parameters
    ----------
    skeletons : iterable of Skeleton
        Each with at least 2 joints (bone pairs cannot hold a single joint).
    bits : int
    encode : callable, optional
        ``encode(skeleton, tokenizer) -> list of int``, what writes the Auto-Connect
        sequences (lesson 01 passes the student's encoder); by default
        :meth:`AutoConnectTokenizer.encode`.

    Returns
    -------
    dict of str to (N,) int arrays
        Keys ``"Auto-Connect"``, ``"Magic-hier"``, ``"Magic-spatial"``, ``"Chain (UniRig)"``.

    Explained in lesson 01.
    """
    schemes: dict[str, Tokenizer] = {
        "Auto-Connect": AutoConnectTokenizer(bits),
        "Magic-hier": MagicHierTokenizer(bits),
        "Magic-spatial": MagicSpatialTokenizer(bits),
        "Chain (UniRig)": ChainTokenizer(bits),
    }
    writers = {name: lambda sk, tok: tok.encode(sk) for name in schemes}
    if encode is not None:
        writers["Auto-Connect"] = encode
    lengths: dict[str, list] = {name: [] for name in schemes}
    for sk in skeletons:
        for name, tok in schemes.items():
            lengths[name].append(len(writers[name](sk, tok)))
    return {name: np.asarray(v, dtype=np.int64) for name, v in lengths.items()}


def length_table(lengths: dict[str, np.ndarray]) -> list[tuple[str, float, float]]:
    """``(scheme, mean tokens, mean / mean of Magic-hier)`` rows of :func:`sequence_lengths`."""
    magic = float(np.mean(lengths["Magic-hier"]))
    return [(name, float(np.mean(v)), float(np.mean(v)) / magic) for name, v in lengths.items()]
