"""The skeleton tree: joints, parents, levels, canonical child order, bones.

A skeleton is a rooted tree of ``J`` joints. Joint ``i`` sits at ``joints[i]`` and hangs
from ``parents[i]``; the root's parent is ``-1``. Everything else the course needs
(children, levels, bones, breadth-first order, subtrees) is derived from those two arrays
and cached, because a ``Skeleton`` never changes after construction.

Explained in lesson 00 (the tree) and lesson 01 (canonical order).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np

#: Bits of the quantization that defines the canonical child order (DESIGN §2).
ORDER_BITS = 7


class SkeletonError(ValueError):
    """An invalid skeleton: the message names the joint and what is wrong with it."""


def quantize(points: np.ndarray, bits: int = ORDER_BITS) -> np.ndarray:
    """Quantize coordinates of the normalized frame into ``2**bits`` bins per axis.

    ``d = clip(floor((x + 0.5) * n), 0, n - 1)`` with ``n = 2**bits`` (DESIGN §3).

    Parameters
    ----------
    points : (..., 3) array of float
        Coordinates, normally inside ``[-0.5, 0.5]``; values outside are clipped.
    bits : int
        Bits per axis.

    Returns
    -------
    (..., 3) array of int64
        Bin indices in ``[0, 2**bits - 1]``.
    """
    n = 2**bits
    return np.clip(np.floor((np.asarray(points, dtype=np.float64) + 0.5) * n), 0, n - 1).astype(
        np.int64
    )


def dequantize(bins, bits: int = ORDER_BITS):
    """Bin centres of quantized coordinates: ``(d + 0.5) / n - 0.5``.

    Parameters
    ----------
    bins : (..., 3) array of int, or a torch tensor of them
    bits : int

    Returns
    -------
    (..., 3) array of float64; for a tensor, a float32 tensor on its device (the decoder's
    parent embedding reads its parents' positions this way)
    """
    if not isinstance(bins, np.ndarray) and hasattr(bins, "float"):  # a torch tensor
        return (bins.float() + 0.5) / 2**bits - 0.5
    return (np.asarray(bins, dtype=np.float64) + 0.5) / 2**bits - 0.5


class Skeleton:
    """A rooted tree of joints (DESIGN §2).

    Parameters
    ----------
    joints : (J, 3) array_like of float
        Joint positions; all finite.
    parents : (J,) array_like of int
        ``parents[i]`` is the index of joint ``i``'s parent; exactly one entry is ``-1``
        (the root). The parent links must form a tree (no cycles).
    names : sequence of str, optional
        Unique joint names; ``joint_0`` … ``joint_{J-1}`` when omitted.

    Raises
    ------
    SkeletonError
        For any invalid input, naming the joint and the problem.

    Examples
    --------
    >>> sk = Skeleton([[0, 0, 0], [0, 0, 0.2], [0.1, 0, 0.2]], [-1, 0, 1])
    >>> sk.n_joints, sk.n_levels, sk.bones.tolist()
    (3, 3, [[0, 1], [1, 2]])
    """

    def __init__(self, joints, parents, names: Sequence[str] | None = None):
        joints_arr = _as_joints(joints)
        parents_arr = _as_parents(parents, len(joints_arr))
        self.joints: np.ndarray = joints_arr
        self.parents: np.ndarray = parents_arr
        self.names: tuple[str, ...] = _as_names(names, len(joints_arr))
        self.joints.setflags(write=False)
        self.parents.setflags(write=False)
        self._check_tree()

    # ------------------------------------------------------------------ validation
    def _check_tree(self) -> None:
        """Every joint must reach the root by following parents (no cycles)."""
        state = np.zeros(self.n_joints, dtype=np.int8)  # 0 unknown, 1 on path, 2 reaches root
        state[self.root] = 2
        for start in range(self.n_joints):
            path = []
            j = start
            while state[j] == 0:
                state[j] = 1
                path.append(j)
                j = int(self.parents[j])
            if state[j] == 1:
                cycle = path[path.index(j) :]
                names = " -> ".join(self.names[k] for k in cycle + [j])
                raise SkeletonError(
                    f"joint {j} ({self.names[j]!r}) lies on a cycle of parents: {names}; "
                    "the hierarchy must be a tree"
                )
            state[path] = 2

    # ------------------------------------------------------------------ basic facts
    @property
    def n_joints(self) -> int:
        """Number of joints ``J``."""
        return len(self.parents)

    def __len__(self) -> int:
        return self.n_joints

    @cached_property
    def root(self) -> int:
        """Index of the root joint (the one whose parent is ``-1``)."""
        return int(np.flatnonzero(self.parents == -1)[0])

    @cached_property
    def bones(self) -> np.ndarray:
        """(J - 1, 2) int array of ``(parent, child)`` pairs, ordered by child index."""
        child = np.flatnonzero(self.parents >= 0)
        return np.stack([self.parents[child], child], axis=1).astype(np.int64)

    @cached_property
    def children(self) -> tuple[tuple[int, ...], ...]:
        """Children of every joint in canonical child order (DESIGN §2).

        The canonical order sorts siblings ascending by their quantized ``(z, y, x)`` at
        7 bits, ties broken by joint index.
        """
        q = quantize(self.joints)
        kids: list[list[int]] = [[] for _ in range(self.n_joints)]
        for c in range(self.n_joints):
            p = int(self.parents[c])
            if p >= 0:
                kids[p].append(c)
        return tuple(tuple(sorted(ks, key=lambda c: (q[c, 2], q[c, 1], q[c, 0], c))) for ks in kids)

    @cached_property
    def bfs_order(self) -> np.ndarray:
        """(J,) joint indices in breadth-first order from the root, canonical child order.

        This is the order in which the Auto-Connect tokenizer writes the joints.
        """
        order = [self.root]
        for j in order:  # the list grows while we walk it
            order.extend(self.children[j])
        return np.asarray(order, dtype=np.int64)

    @cached_property
    def levels(self) -> np.ndarray:
        """(J,) int array: the depth of each joint, the root at level 0."""
        lv = np.zeros(self.n_joints, dtype=np.int64)
        for j in self.bfs_order[1:]:
            lv[j] = lv[self.parents[j]] + 1
        return lv

    @property
    def n_levels(self) -> int:
        """Number of levels ``L`` (the depth of the deepest joint plus one)."""
        return int(self.levels.max()) + 1

    @cached_property
    def level_members(self) -> tuple[tuple[int, ...], ...]:
        """For each level, its joints in breadth-first (emission) order."""
        members: list[list[int]] = [[] for _ in range(self.n_levels)]
        for j in self.bfs_order:
            members[self.levels[j]].append(int(j))
        return tuple(tuple(m) for m in members)

    @cached_property
    def leaves(self) -> np.ndarray:
        """(n_leaves,) indices of joints without children, ascending."""
        return np.asarray([j for j in range(self.n_joints) if not self.children[j]], np.int64)

    @property
    def bone_lengths(self) -> np.ndarray:
        """(J - 1,) length of each bone of :attr:`bones`."""
        b = self.bones
        return np.linalg.norm(self.joints[b[:, 1]] - self.joints[b[:, 0]], axis=1)

    def subtree(self, joint: int) -> np.ndarray:
        """Indices of ``joint`` and all its descendants, in breadth-first order.

        Parameters
        ----------
        joint : int
            A joint index.

        Returns
        -------
        (n,) array of int64
        """
        self._check_index(joint)
        out = [int(joint)]
        for j in out:
            out.extend(self.children[j])
        return np.asarray(out, dtype=np.int64)

    def ancestors(self, joint: int) -> list[int]:
        """Indices from ``joint``'s parent up to the root (empty for the root)."""
        self._check_index(joint)
        out = []
        j = int(self.parents[joint])
        while j >= 0:
            out.append(j)
            j = int(self.parents[j])
        return out

    def index(self, name: str) -> int:
        """Index of the joint called ``name``; ``KeyError`` naming it when absent."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint named {name!r} in this skeleton") from None

    def _check_index(self, joint: int) -> None:
        if not 0 <= int(joint) < self.n_joints:
            raise SkeletonError(f"joint index {joint} is out of range for {self.n_joints} joints")

    # ------------------------------------------------------------------ new skeletons
    def with_joints(self, joints) -> Skeleton:
        """The same tree and names with new joint positions (J, 3)."""
        return Skeleton(joints, self.parents, self.names)

    def transformed(self, scale: float, translation) -> Skeleton:
        """Joints mapped by ``x -> scale * x + translation``; same tree and names."""
        return self.with_joints(self.joints * float(scale) + np.asarray(translation, float))

    def reordered(self, order) -> Skeleton:
        """The same skeleton with its joints renumbered so that new joint ``i`` is old
        joint ``order[i]``.

        Parameters
        ----------
        order : (J,) array_like of int
            A permutation of ``range(J)``; :attr:`bfs_order` gives the tokenizer's order.
        """
        order = np.asarray(order, dtype=np.int64)
        if sorted(order.tolist()) != list(range(self.n_joints)):
            raise SkeletonError(f"reordering needs a permutation of 0..{self.n_joints - 1}")
        new_index = np.empty_like(order)
        new_index[order] = np.arange(self.n_joints)
        old_parents = self.parents[order]
        parents = np.where(old_parents >= 0, new_index[np.maximum(old_parents, 0)], -1)
        return Skeleton(self.joints[order], parents, [self.names[i] for i in order])

    def without_leaves(self, leaves) -> tuple[Skeleton, np.ndarray]:
        """The skeleton with some of its leaves removed, the other joints renumbered in order.

        Parameters
        ----------
        leaves : (n,) array_like of int
            Distinct leaf joints (no children) to remove; the root cannot be removed.

        Returns
        -------
        skeleton : Skeleton
            J - n joints, names kept.
        kept : (J - n,) int64 array
            New joint ``i`` is old joint ``kept[i]``.

        Raises
        ------
        SkeletonError
            For an index that is out of range, repeated, not a leaf, or the root.

        Examples
        --------
        >>> sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2], [1, 0, 1]], [-1, 0, 1, 1])
        >>> short, kept = sk.without_leaves([2])
        >>> short.parents.tolist(), kept.tolist()
        ([-1, 0, 1], [0, 1, 3])
        """
        drop = np.asarray(leaves, dtype=np.int64).reshape(-1)
        for j in drop.tolist():
            self._check_index(j)
            if self.children[j] or j == self.root:
                raise SkeletonError(f"joint {j} is not a leaf other than the root")
        if len(set(drop.tolist())) != len(drop):
            raise SkeletonError(f"repeated leaves to remove: {drop.tolist()}")
        kept = np.setdiff1d(np.arange(self.n_joints), drop)
        new_index = np.full(self.n_joints, -1, dtype=np.int64)
        new_index[kept] = np.arange(len(kept))
        old_parents = self.parents[kept]
        parents = np.where(old_parents >= 0, new_index[np.maximum(old_parents, 0)], -1)
        return Skeleton(self.joints[kept], parents, [self.names[i] for i in kept]), kept

    def without_end_joints(self) -> Skeleton:
        """The skeleton without its end joints: every leaf but a lone root removed.

        A zoo skeleton, and so a RigFormer prediction, ends each chain in a tip joint (the
        crown of the head, a fingertip) that moves nothing; an artist's exported rig usually
        stops one joint earlier, at the head, hand or foot, whose handle is then its own
        point (DESIGN §7). See :meth:`Character.without_end_joints` for the weights.

        Examples
        --------
        >>> sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2], [1, 0, 1]], [-1, 0, 1, 1])
        >>> sk.without_end_joints().parents.tolist()
        [-1, 0]
        """
        return self.without_leaves([int(j) for j in self.leaves if j != self.root])[0]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Skeleton):
            return NotImplemented
        return (
            self.n_joints == other.n_joints
            and np.array_equal(self.parents, other.parents)
            and np.array_equal(self.joints, other.joints)
            and self.names == other.names
        )

    __hash__ = None  # type: ignore[assignment]  # mutable-looking arrays: not hashable

    def allclose(self, other: Skeleton, atol: float = 1e-6) -> bool:
        """Same hierarchy (parents) and joints within ``atol``; names are ignored."""
        return (
            self.n_joints == other.n_joints
            and np.array_equal(self.parents, other.parents)
            and np.allclose(self.joints, other.joints, atol=atol, rtol=0)
        )

    def __repr__(self) -> str:
        return (
            f"Skeleton(J={self.n_joints}, levels={self.n_levels}, root={self.names[self.root]!r})"
        )


# ---------------------------------------------------------------------- handles (DESIGN §7)
def as_points(points) -> np.ndarray:
    """``points`` as a checked (N, 3) float64 array; a clear ``ValueError`` otherwise."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (V, 3), got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError(f"point {int(np.flatnonzero(~np.isfinite(p).all(1))[0])} is not finite")
    return p


def handle_segments(skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The segments that make up every joint's handle (DESIGN §7).

    Joint ``j`` deforms the region of its bones, the segments from ``j`` to each of its
    children; a leaf's handle is its own point (a segment of length 0).

    Parameters
    ----------
    skeleton : Skeleton
        J joints.

    Returns
    -------
    starts : (S, 3) array of float64
        Start point of each segment (always the handle's own joint).
    ends : (S, 3) array of float64
        End point (a child joint; equal to the start for a leaf's point handle).
    owner : (S,) array of int64
        The joint whose handle each segment belongs to, sorted, so a joint's segments are
        adjacent. Every joint owns at least one segment: one per child, or its own point
        when it is a leaf.
    """
    owner: list[int] = []
    end_joint: list[int] = []
    for j in range(skeleton.n_joints):
        kids = skeleton.children[j] or (j,)
        owner.extend([j] * len(kids))
        end_joint.extend(kids)
    owner_arr = np.asarray(owner, dtype=np.int64)
    return skeleton.joints[owner_arr], skeleton.joints[np.asarray(end_joint)], owner_arr


def segment_distances(
    points: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from every point to every segment, and the closest point's parameter.

    Parameters
    ----------
    points : (V, 3) array of float64
    starts, ends : (S, 3) arrays of float64
        Segment end points; a segment with ``start == end`` is a point.

    Returns
    -------
    distances : (V, S) array of float64
    t : (V, S) array of float64
        In ``[0, 1]``: the closest point is ``start + t (end - start)`` (0 for a point).
    """
    d = ends - starts  # (S, 3)
    len2 = np.einsum("sa,sa->s", d, d)
    rel = points[:, None, :] - starts[None, :, :]  # (V, S, 3)
    t = np.einsum("vsa,sa->vs", rel, d) / np.where(len2 > 0, len2, 1.0)
    t = np.clip(np.where(len2 > 0, t, 0.0), 0.0, 1.0)
    sq = np.zeros(t.shape)
    for a in range(3):  # |point - (start + t d)|^2 a coordinate at a time: no (V, S, 3) copies
        gap = points[:, a, None] - (starts[:, a] + t * d[:, a])
        sq += gap * gap
    return np.sqrt(sq), t


def nearest_handle_segment(points, skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray]:
    """Distance to every joint's handle, and which of its segments is the closest.

    Parameters
    ----------
    points : (V, 3) array of float
    skeleton : Skeleton
        J joints.

    Returns
    -------
    distances : (V, J) array of float64
        Euclidean distance from each point to each joint's handle (DESIGN §7).
    end_points : (V, J, 3) array of float64
        For each (point, joint), the far end of the handle segment closest to the point
        (the child joint of that bone; the joint itself for a leaf).
    """
    p = as_points(points)
    starts, ends, owner = handle_segments(skeleton)
    seg_d, _ = segment_distances(p, starts, ends)
    # (J, K) segments of every joint (K = most children), padded with a column of inf: the
    # first nearest segment of each joint is an argmin over K instead of a loop over S
    n_seg = np.bincount(owner, minlength=skeleton.n_joints)
    first = np.r_[0, np.cumsum(n_seg)[:-1]]  # owner is sorted: a joint's segments are adjacent
    k = np.arange(n_seg.max())
    table = np.where(k < n_seg[:, None], first[:, None] + k, len(owner))
    padded = np.concatenate([seg_d, np.full((len(p), 1), np.inf)], axis=1)[:, table]  # (V, J, K)
    pick = np.argmin(padded, axis=2)
    best = table[np.arange(skeleton.n_joints), pick]
    return np.take_along_axis(padded, pick[..., None], axis=2)[..., 0], ends[best]


def handle_distances(points, skeleton: Skeleton) -> np.ndarray:
    """Straight-line distance from every point to every joint's handle (DESIGN §7).

    Parameters
    ----------
    points : (V, 3) array of float
    skeleton : Skeleton
        J joints.

    Returns
    -------
    (V, J) array of float64
        Distance to the nearest of joint ``j``'s bones, or to the joint itself for a leaf.

    Examples
    --------
    >>> sk = Skeleton([[0, 0, 0], [0, 0, 1]], [-1, 0])
    >>> handle_distances([[1.0, 0.0, 0.5]], sk).tolist()  # the bone; then the leaf's point
    [[1.0, 1.118033988749895]]
    """
    return nearest_handle_segment(points, skeleton)[0]


# ---------------------------------------------------------------------- input checks
def _as_joints(joints) -> np.ndarray:
    try:
        arr = np.array(joints, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise SkeletonError(f"joints must be a (J, 3) array of numbers: {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise SkeletonError(f"joints must have shape (J, 3), got {arr.shape}")
    if len(arr) == 0:
        raise SkeletonError("a skeleton needs at least one joint, got 0")
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if len(bad):
        raise SkeletonError(
            f"joint {bad[0]} has a non-finite coordinate {arr[bad[0]].tolist()} "
            f"({len(bad)} joint(s) with NaN or inf)"
        )
    return arr


def _as_parents(parents, n: int) -> np.ndarray:
    raw = np.asarray(parents)
    if raw.shape != (n,):
        raise SkeletonError(f"parents must have shape ({n},) to match the joints, got {raw.shape}")
    if raw.dtype.kind == "f":
        if not np.all(np.isfinite(raw)) or not np.all(raw == np.round(raw)):
            bad = int(np.flatnonzero(~np.isfinite(raw) | (raw != np.round(raw)))[0])
            raise SkeletonError(f"joint {bad} has a non-integer parent {raw[bad]!r}")
    elif raw.dtype.kind not in "iub":
        raise SkeletonError(f"parents must be integers, got dtype {raw.dtype}")
    arr = raw.astype(np.int64)
    roots = np.flatnonzero(arr == -1)
    if len(roots) != 1:
        what = "no joint has" if len(roots) == 0 else f"joints {roots.tolist()} have"
        raise SkeletonError(f"exactly one joint must have parent -1 (the root); {what} it")
    outside = np.flatnonzero((arr < -1) | (arr >= n))
    if len(outside):
        raise SkeletonError(
            f"joint {outside[0]} has parent {arr[outside[0]]}, which is not a joint index "
            f"(0..{n - 1})"
        )
    selfp = np.flatnonzero(arr == np.arange(n))
    if len(selfp):
        raise SkeletonError(f"joint {selfp[0]} is its own parent")
    return arr


def _as_names(names, n: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"joint_{i}" for i in range(n))
    names = tuple(names)
    if len(names) != n:
        raise SkeletonError(f"got {len(names)} names for {n} joints")
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise SkeletonError(f"joint {i} has an invalid name {name!r}: names are non-empty str")
        if name in seen:
            raise SkeletonError(f"joints {seen[name]} and {i} share the name {name!r}")
        seen[name] = i
    return names
