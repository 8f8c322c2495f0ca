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


def _zss(p: SkeletonGeometry, g: SkeletonGeometry, return_operations: bool = False):
    """Run ``zss.distance`` on the two ordered trees; nodes are joint indices, those of the
    ground truth shifted by ``|JP|`` so that one children table serves both trees.

    Returns the distance (a float), or ``(distance, operations)`` with ``zss``'s
    :class:`zss.Operation` list when ``return_operations``."""
    offset = p.n_joints
    kids = p.children + [[c + offset for c in cs] for cs in g.children]
    return zss.distance(
        p.skeleton.root,
        g.skeleton.root + offset,
        kids.__getitem__,
        insert_cost=lambda node: 1,
        remove_cost=lambda node: 1,
        update_cost=lambda a, b: 0,
        return_operations=return_operations,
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
    return round(_zss(p, g))


def _postorder(geo: SkeletonGeometry) -> list[int]:
    """Joints in left-to-right post-order (canonical child order), as ``zss`` numbers them."""
    return zss.AnnotatedTree(geo.skeleton.root, geo.children.__getitem__).nodes


def tree_edit_script(pred, gt) -> tuple[int, list[EditOperation]]:
    """The tree edit distance and one optimal edit script turning ``pred`` into ``gt``.

    Both come from the same ``zss`` run as :func:`tree_edit_distance`
    (``return_operations=True``). ``zss`` 1.2's operation list holds every match of its
    optimal mapping but may drop deletes and inserts (it keeps only the last one along the
    empty-forest border of its tables), so the script is rebuilt from the matches: every
    unmatched predicted joint is deleted, every unmatched ground-truth joint inserted. For
    unit insert/delete costs that is exactly the mapping's cost, the distance.

    Parameters
    ----------
    pred, gt : Skeleton or SkeletonGeometry

    Returns
    -------
    distance : int
        Equal to :func:`tree_edit_distance`.
    operations : list of EditOperation
        Every predicted joint is deleted or matched, every ground-truth joint inserted or
        matched; the matches preserve ancestry and sibling order, and the deletes plus
        inserts number ``distance``. In post-order: each match comes after the deletes and
        inserts of the joints that precede its two joints in their trees' post-orders.

    Explained in lesson 03.
    """
    p, g = as_geometry(pred), as_geometry(gt)
    distance, zss_ops = _zss(p, g, return_operations=True)
    offset = p.n_joints
    to_gt = {
        op.arg1: op.arg2 - offset
        for op in zss_ops
        if op.type in (zss.Operation.match, zss.Operation.update)
    }
    gt_order = _postorder(g)
    gt_pos = {j: k for k, j in enumerate(gt_order)}
    matched_gt = set(to_gt.values())
    pending = [j for j in gt_order if j not in matched_gt]  # the inserts, in post-order
    ops: list[EditOperation] = []
    for j in _postorder(p):
        if j not in to_gt:
            ops.append(EditOperation("delete", j, None))
            continue
        while pending and gt_pos[pending[0]] < gt_pos[to_gt[j]]:
            ops.append(EditOperation("insert", None, pending.pop(0)))
        ops.append(EditOperation("match", j, to_gt[j]))
    ops.extend(EditOperation("insert", None, j) for j in pending)
    return round(distance), ops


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
