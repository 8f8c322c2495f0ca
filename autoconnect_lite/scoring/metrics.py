"""Skeleton metrics: Chamfer distances, joint matching, tree edit distance, HJS (DESIGN §4).

All metrics compare a predicted skeleton ``P`` with a ground truth ``G`` in the normalized
frame of DESIGN §1 and return normalized units (0.01 is reported as 1 %):

- ``cd_j2j``, ``cd_j2b``, ``cd_b2b``: symmetric Chamfer distances between joints and the
  bone samples :func:`bone_samples` (RigNet / MagicArticulate definitions).
- ``joint_matching_scores``: a minimum-cost one-to-one assignment between the joints
  (Hungarian); matched pairs closer than ``tau`` count as true positives, giving IoU,
  precision and recall.
- ``tree_edit_distance``: the ordered tree edit distance (canonical child order, insert and
  delete cost 1, relabel cost 0) computed with ``zss``.
- ``hierarchical_jaccard``: for each matched pair, the Jaccard similarity of the two
  children sets, identified through the matching.

Every function takes ``(pred, gt)`` as :class:`~autoconnect_lite.skeleton.Skeleton` objects,
or as :class:`SkeletonGeometry` objects, which cache a skeleton's bone samples, KD-trees and
ordered tree so that one ground truth can be scored against many predictions cheaply
(:class:`autoconnect_lite.reward.RewardModel` does this).

Explained in lesson 03.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import zss
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from ..skeleton import Skeleton

#: Spacing of the bone samples in normalized units (DESIGN §4).
BONE_SAMPLE_SPACING = 0.005
#: Default distance below which a matched joint pair counts (DESIGN §4).
DEFAULT_TAU = 0.05


# ---------------------------------------------------------------------- cached geometry
class SkeletonGeometry:
    """A skeleton with the quantities the metrics need, each computed once on first use.

    Parameters
    ----------
    skeleton : Skeleton
        The skeleton, in the normalized frame.

    Attributes
    ----------
    skeleton : Skeleton
    joints : (J, 3) float array
    """

    def __init__(self, skeleton: Skeleton):
        if not isinstance(skeleton, Skeleton):
            raise ValueError(
                f"expected a Skeleton, got {type(skeleton).__name__}; a prediction that failed "
                "to decode (None) has no metrics, score it with reward.topology_reward"
            )
        self.skeleton = skeleton
        self.joints = skeleton.joints

    @property
    def n_joints(self) -> int:
        """Number of joints ``J``."""
        return self.skeleton.n_joints

    @cached_property
    def samples(self) -> np.ndarray:
        """(N, 3) bone samples :func:`bone_samples` of the skeleton."""
        return bone_samples(self.skeleton)

    @cached_property
    def joint_tree(self) -> cKDTree:
        """KD-tree over the joints."""
        return cKDTree(self.joints)

    @cached_property
    def sample_tree(self) -> cKDTree:
        """KD-tree over the bone samples."""
        return cKDTree(self.samples)

    @cached_property
    def children(self) -> list[list[int]]:
        """Children of every joint in canonical child order (DESIGN §2), as lists."""
        return [list(c) for c in self.skeleton.children]

    @cached_property
    def shape(self) -> str:
        """The ordered tree without positions, as a bracket string: ``"(()(()))"`` is a
        root whose first child is a leaf and whose second child has one leaf child.

        Two skeletons with the same shape have tree edit distance 0.
        """
        out: list[str] = []
        stack: list[int | None] = [self.skeleton.root]
        while stack:
            j = stack.pop()
            if j is None:
                out.append(")")
                continue
            out.append("(")
            stack.append(None)
            stack.extend(reversed(self.children[j]))
        return "".join(out)


def as_geometry(skeleton: Skeleton | SkeletonGeometry) -> SkeletonGeometry:
    """``skeleton`` wrapped in a :class:`SkeletonGeometry` (returned as is if it is one)."""
    if isinstance(skeleton, SkeletonGeometry):
        return skeleton
    return SkeletonGeometry(skeleton)


def check_tau(tau: float) -> float:
    """``tau`` as a float; ValueError unless it is a positive finite distance."""
    tau = float(tau)
    if not (math.isfinite(tau) and tau > 0):
        raise ValueError(f"tau must be a positive distance, got {tau!r}")
    return tau


# ---------------------------------------------------------------------- Chamfer distances
def bone_samples(skeleton: Skeleton, spacing: float = BONE_SAMPLE_SPACING) -> np.ndarray:
    """Evenly spaced points on every bone (DESIGN §4).

    Each bone of length ``l`` gets ``k = round(l / spacing) + 1`` points from its parent
    joint to its child joint, both ends included (so a zero-length bone gives one point).
    Shared joints appear once per bone that ends there. A skeleton without bones (one
    joint) samples to its joints.

    Parameters
    ----------
    skeleton : Skeleton
    spacing : float
        Target spacing, 0.005 by default.

    Returns
    -------
    (N, 3) float64 array
        The samples, bone by bone in the order of ``skeleton.bones``.

    Explained in lesson 03.
    """
    bones = skeleton.bones
    if len(bones) == 0:
        return skeleton.joints.copy()
    a = skeleton.joints[bones[:, 0]]
    b = skeleton.joints[bones[:, 1]]
    k = np.rint(np.linalg.norm(b - a, axis=1) / spacing).astype(np.int64) + 1
    bone_of = np.repeat(np.arange(len(bones)), k)
    start = np.cumsum(k) - k
    step = np.arange(len(bone_of)) - start[bone_of]
    t = np.where(k[bone_of] > 1, step / np.maximum(k[bone_of] - 1, 1), 0.0)
    t = t[:, None]
    return (1.0 - t) * a[bone_of] + t * b[bone_of]  # exact at both ends


def one_way_distance(points: np.ndarray, tree: cKDTree) -> float:
    """Mean over ``points`` (N, 3) of the distance to the nearest point of ``tree``."""
    return float(np.mean(tree.query(points)[0]))


def cd_j2j(pred, gt) -> float:
    """Chamfer distance joint to joint: ½ [one_way(JP, JG) + one_way(JG, JP)].

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry

    Returns
    -------
    float
        In normalized units.

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    return 0.5 * (
        one_way_distance(p.joints, g.joint_tree) + one_way_distance(g.joints, p.joint_tree)
    )


def cd_j2b(pred, gt) -> float:
    """Chamfer distance joint to bone: ½ [one_way(JP, S(G)) + one_way(JG, S(P))].

    ``S`` is :func:`bone_samples`. Parameters and result as :func:`cd_j2j`.

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    return 0.5 * (
        one_way_distance(p.joints, g.sample_tree) + one_way_distance(g.joints, p.sample_tree)
    )


def cd_b2b(pred, gt) -> float:
    """Chamfer distance bone to bone: ½ [one_way(S(P), S(G)) + one_way(S(G), S(P))].

    Parameters and result as :func:`cd_j2j`.

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    return 0.5 * (
        one_way_distance(p.samples, g.sample_tree) + one_way_distance(g.samples, p.sample_tree)
    )


# ---------------------------------------------------------------------- joint matching
@dataclass(frozen=True)
class JointMatching:
    """The Hungarian matching of predicted to ground-truth joints and its scores.

    Attributes
    ----------
    pairs : (K, 2) int64 array
        ``(pred joint, gt joint)`` pairs of the assignment whose distance is ``< tau``
        (the true positives), sorted by predicted joint.
    distances : (K,) float64 array
        Their distances.
    n_pred, n_gt : int
        ``|JP|`` and ``|JG|``.
    tau : float
        The threshold used.
    """

    pairs: np.ndarray
    distances: np.ndarray
    n_pred: int
    n_gt: int
    tau: float

    @property
    def tp(self) -> int:
        """Number of true positives ``TP`` (matched pairs closer than ``tau``)."""
        return len(self.pairs)

    @property
    def iou(self) -> float:
        """``2 TP / (|JP| + |JG|)``."""
        return 2.0 * self.tp / (self.n_pred + self.n_gt)

    @property
    def precision(self) -> float:
        """``TP / |JP|``."""
        return self.tp / self.n_pred

    @property
    def recall(self) -> float:
        """``TP / |JG|``."""
        return self.tp / self.n_gt

    def as_map(self) -> dict[int, int]:
        """``{pred joint: gt joint}`` for the matched pairs."""
        return {int(p): int(g) for p, g in self.pairs}


def joint_matching_scores(pred, gt, tau: float = DEFAULT_TAU) -> JointMatching:
    """Match joints one-to-one at minimum total Euclidean distance and score the matches.

    The assignment is ``scipy.optimize.linear_sum_assignment`` on the (JP, JG) distance
    matrix (it pairs ``min(JP, JG)`` joints); a pair counts when its distance is ``< tau``.

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry
    tau : float
        Distance threshold in normalized units (0.05 by default).

    Returns
    -------
    JointMatching
        With ``.iou = 2 TP / (|JP| + |JG|)``, ``.precision = TP / |JP|``,
        ``.recall = TP / |JG|`` and the matched ``.pairs``.

    Explained in lesson 03.
    """
    tau = check_tau(tau)
    p, g = as_geometry(pred), as_geometry(gt)
    dist = np.linalg.norm(p.joints[:, None, :] - g.joints[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(dist)
    d = dist[rows, cols]
    keep = d < tau
    order = np.argsort(rows[keep], kind="stable")
    pairs = np.stack([rows[keep], cols[keep]], axis=1).astype(np.int64)[order]
    return JointMatching(pairs.reshape(-1, 2), d[keep][order], p.n_joints, g.n_joints, tau)


# ---------------------------------------------------------------------- tree edit distance
@dataclass(frozen=True)
class EditOperation:
    """One step of a tree edit script.

    Attributes
    ----------
    kind : str
        ``"delete"`` (a predicted joint is removed, cost 1), ``"insert"`` (a ground-truth
        joint is added, cost 1) or ``"match"`` (a predicted joint is kept as a ground-truth
        joint, cost 0: positions are ignored).
    pred : int or None
        The predicted joint (None for an insert).
    gt : int or None
        The ground-truth joint (None for a delete).
    """

    kind: str
    pred: int | None
    gt: int | None


def _zss(p: SkeletonGeometry, g: SkeletonGeometry) -> float:
    """Run ``zss.distance`` on the two ordered trees; nodes are joint indices, those of the
    ground truth shifted by ``|JP|`` so that one children table serves both trees."""
    offset = p.n_joints
    kids = p.children + [[c + offset for c in cs] for cs in g.children]
    return zss.distance(
        p.skeleton.root,
        g.skeleton.root + offset,
        kids.__getitem__,
        insert_cost=lambda node: 1,
        remove_cost=lambda node: 1,
        update_cost=lambda a, b: 0,
    )


def tree_edit_distance(pred, gt) -> int:
    """Ordered tree edit distance between the two hierarchies (DESIGN §4).

    Both trees are ordered by the canonical child order (DESIGN §2). Inserting or deleting
    a joint costs 1, relabelling costs 0, so only the structure counts. Computed with the
    Zhang–Shasha algorithm of ``zss``; identical shapes short-cut to 0.

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry

    Returns
    -------
    int
        Between ``||JP| - |JG||`` and ``|JP| + |JG| - 2`` (keeping just the two roots
        matched costs that much).

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    if p.shape == g.shape:
        return 0
    return int(round(_zss(p, g)))


def _postorder(geo: SkeletonGeometry) -> tuple[list[int], list[int]]:
    """Joints in left-to-right post-order and, for each post-order position, the position
    of its leftmost leaf descendant."""
    order: list[int] = []
    stack = [(geo.skeleton.root, False)]
    while stack:
        j, done = stack.pop()
        if done:
            order.append(j)
            continue
        stack.append((j, True))
        stack.extend((c, False) for c in reversed(geo.children[j]))
    pos = {j: k for k, j in enumerate(order)}
    lmd = [0] * len(order)
    for k, j in enumerate(order):
        kids = geo.children[j]
        lmd[k] = lmd[pos[kids[0]]] if kids else k
    return order, lmd


class _ZhangShasha:
    """Zhang–Shasha with unit insert/delete and free relabel, keeping the tree distances
    so that an optimal edit script can be traced back (``zss``'s own operation lists are
    incomplete on some trees)."""

    def __init__(self, p: SkeletonGeometry, g: SkeletonGeometry):
        self.order1, self.l1 = _postorder(p)
        self.order2, self.l2 = _postorder(g)
        n, m = len(self.order1), len(self.order2)
        self.td = [[0] * m for _ in range(n)]
        for i in sorted({li: i for i, li in enumerate(self.l1)}.values()):
            for j in sorted({lj: j for j, lj in enumerate(self.l2)}.values()):
                self._forest(i, j)
        self.distance = self.td[n - 1][m - 1]

    def _forest(self, i: int, j: int) -> list[list[int]]:
        l1, l2, td = self.l1, self.l2, self.td
        li, lj = l1[i], l2[j]
        fd = [[x + y for y in range(j - lj + 2)] for x in range(i - li + 2)]
        for x in range(li, i + 1):
            row, prev = fd[x - li + 1], fd[x - li]
            for y in range(lj, j + 1):
                yy = y - lj + 1
                if l1[x] == li and l2[y] == lj:
                    row[yy] = min(prev[yy] + 1, row[yy - 1] + 1, prev[yy - 1])
                    td[x][y] = row[yy]
                else:
                    row[yy] = min(
                        prev[yy] + 1, row[yy - 1] + 1, fd[l1[x] - li][l2[y] - lj] + td[x][y]
                    )
        return fd

    def script(self, i: int, j: int, out: list[EditOperation]) -> None:
        """Append (in reverse post-order) an optimal script for the subtrees at ``i, j``."""
        fd = self._forest(i, j)
        li, lj = self.l1[i], self.l2[j]
        x, y = i, j
        while x >= li or y >= lj:
            xx, yy = x - li + 1, y - lj + 1
            if x >= li and fd[xx][yy] == fd[xx - 1][yy] + 1:
                out.append(EditOperation("delete", self.order1[x], None))
                x -= 1
            elif y >= lj and fd[xx][yy] == fd[xx][yy - 1] + 1:
                out.append(EditOperation("insert", None, self.order2[y]))
                y -= 1
            elif self.l1[x] == li and self.l2[y] == lj:
                out.append(EditOperation("match", self.order1[x], self.order2[y]))
                x, y = x - 1, y - 1
            else:
                self.script(x, y, out)
                x, y = self.l1[x] - 1, self.l2[y] - 1


def tree_edit_script(pred, gt) -> tuple[int, list[EditOperation]]:
    """The tree edit distance and one optimal edit script turning ``pred`` into ``gt``.

    Computed by a Zhang–Shasha pass that keeps its tables (pure Python, for the small
    trees of a lesson's pictures; :func:`tree_edit_distance` is the fast path).

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry

    Returns
    -------
    distance : int
        Equal to :func:`tree_edit_distance`.
    operations : list of EditOperation
        Every predicted joint is deleted or matched, every ground-truth joint inserted or
        matched, in post-order; the matches preserve ancestry and sibling order, and the
        deletes plus inserts number ``distance``.

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    zs = _ZhangShasha(p, g)
    ops: list[EditOperation] = []
    zs.script(len(zs.order1) - 1, len(zs.order2) - 1, ops)
    return zs.distance, ops[::-1]


# ---------------------------------------------------------------------- HJS
def hierarchical_jaccard_terms(pred, gt, matching: JointMatching) -> np.ndarray:
    """The Jaccard similarity of the children sets for each matched pair.

    For a matched pair ``(p, g)`` the children of ``p`` are mapped through the matching; a
    child without a match stays in ``p``'s set as an element that equals no child of ``g``
    (it enlarges the union, never the intersection). So the term is
    ``|M| / (|C(p)| + |C(g)| - |M|)`` with ``M`` the children of ``p`` matched to children
    of ``g``, and 1 when both joints are leaves.

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry
    matching : JointMatching
        From :func:`joint_matching_scores` on the same pair.

    Returns
    -------
    (K,) float64 array
        One term per row of ``matching.pairs``.

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    to_gt = matching.as_map()
    terms = np.empty(matching.tp)
    for k, (pj, gj) in enumerate(matching.pairs):
        cp = p.children[pj]
        cg = set(g.children[gj])
        if not cp and not cg:
            terms[k] = 1.0
            continue
        shared = sum(1 for c in cp if to_gt.get(c, -1) in cg)
        terms[k] = shared / (len(cp) + len(cg) - shared)
    return terms


def hierarchical_jaccard(
    pred, gt, tau: float = DEFAULT_TAU, matching: JointMatching | None = None
) -> float:
    """Hierarchical Jaccard similarity (DESIGN §4).

    The mean over the matched joint pairs of :func:`joint_matching_scores` of the Jaccard
    similarity of their children sets (see :func:`hierarchical_jaccard_terms` for how an
    unmatched child counts); 0 when no joint is matched.

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry
    tau : float
        Matching threshold (0.05 by default).
    matching : JointMatching, optional
        The matching of this pair at ``tau``, when already computed.

    Returns
    -------
    float in [0, 1]

    Explained in lesson 03.
    """
    if matching is None:
        matching = joint_matching_scores(pred, gt, tau)
    if matching.tp == 0:
        return 0.0
    return float(np.mean(hierarchical_jaccard_terms(pred, gt, matching)))
