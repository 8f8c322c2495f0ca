"""Skinning metrics of DESIGN §7: influence precision and recall, avg L1, avg dist.

Explained in lesson 05.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..character import INFLUENCE_THRESHOLD
from ..lbs import linear_blend_skinning, random_rotations
from ..scoring.registry import SKIN_KEYS
from ..skeleton import Skeleton


@dataclass(frozen=True)
class SkinningMetrics:
    """Skinning quality of predicted weights against the ground truth (DESIGN §7).

    Attributes
    ----------
    precision : float
        ``|pred ∩ gt influences| / |pred influences|``, pooled over (vertex, joint) entries.
    recall : float
        ``|pred ∩ gt influences| / |gt influences|``.
    avg_l1 : float
        Mean over vertices of ``sum_j |W^_vj - W_vj|`` (between 0 and 2).
    avg_dist : float
        Mean over vertices and poses of ``||x^' - x'||``, normalized units.
    """

    precision: float
    recall: float
    avg_l1: float
    avg_dist: float

    def as_dict(self) -> dict[str, float]:
        """The four figures as a flat dict keyed by the DESIGN names."""
        return {k: float(v) for k, v in asdict(self).items()}


def _check_weights(name: str, w, shape) -> np.ndarray:
    a = np.asarray(w, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape (V, J) = {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(
            f"{name} contain NaN or inf (vertex {int(np.flatnonzero(~np.isfinite(a).all(1))[0])})"
        )
    return a


def avg_l1(pred_weights, gt_weights) -> float:
    """``mean_v sum_j |W^_vj - W_vj|``, the avg L1 of DESIGN §7 on its own.

    For where the posed distance of :func:`skinning_metrics` is not needed (it poses the mesh).

    Parameters
    ----------
    pred_weights, gt_weights : (V, J) arrays of float
        Predicted and ground-truth weights, finite.

    Returns
    -------
    float, between 0 and 2 for rows that sum to 1
    """
    gt = np.asarray(gt_weights, dtype=np.float64)
    if gt.ndim != 2:
        raise ValueError(f"gt_weights must have shape (V, J), got {gt.shape}")
    pred = _check_weights("pred_weights", pred_weights, gt.shape)
    gt = _check_weights("gt_weights", gt, gt.shape)
    return _avg_l1(pred, gt)


def _avg_l1(pred: np.ndarray, gt: np.ndarray) -> float:
    """:func:`avg_l1` of weights already checked."""
    return float(np.abs(pred - gt).sum(axis=1).mean())


def skinning_metrics(
    pred_weights,
    gt_weights,
    vertices,
    skeleton: Skeleton,
    n_poses: int = 10,
    seed: int = 0,
) -> SkinningMetrics:
    """Compare predicted skinning weights with the ground truth on one mesh (DESIGN §7).

    A joint influences a vertex when its weight is ``>= 0.05``. Precision and recall are
    pooled over all (vertex, joint) entries of the mesh (an empty denominator gives 1.0:
    nothing predicted is nothing wrong, nothing to find is nothing missed).
    ``avg_l1 = mean_v sum_j |W^_vj - W_vj|``. ``avg_dist`` poses the mesh ``n_poses`` times
    by linear blend skinning with both weight matrices and averages ``||x^' - x'||`` over
    vertices and poses.

    The poses: ``rng = np.random.default_rng(seed)``, and pose ``i`` (``i = 0 … n_poses-1``)
    is the ``i``-th call ``autoconnect_lite.lbs.random_rotations(J, rng)``, each joint turned
    about a uniformly random axis by an angle uniform in ``[-45°, 45°]``. The same seed gives
    the same poses, so two predictions on one mesh are compared on identical poses.

    Parameters
    ----------
    pred_weights : (V, J) array of float
        Predicted weights.
    gt_weights : (V, J) array of float
        Ground-truth weights.
    vertices : (V, 3) array of float
        Rest-pose vertices, normalized frame.
    skeleton : Skeleton
        J joints.
    n_poses : int
        Random poses of ``avg_dist`` (10 as in DESIGN §7).
    seed : int
        Seed of those poses.

    Returns
    -------
    SkinningMetrics

    Explained in lesson 05.
    """
    x = np.asarray(vertices, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {x.shape}")
    shape = (len(x), skeleton.n_joints)
    pred = _check_weights("pred_weights", pred_weights, shape)
    gt = _check_weights("gt_weights", gt_weights, shape)
    if n_poses < 1:
        raise ValueError(f"n_poses must be at least 1, got {n_poses}")

    p_inf, g_inf = pred >= INFLUENCE_THRESHOLD, gt >= INFLUENCE_THRESHOLD
    hits = int((p_inf & g_inf).sum())
    n_pred, n_gt = int(p_inf.sum()), int(g_inf.sum())
    precision = hits / n_pred if n_pred else 1.0
    recall = hits / n_gt if n_gt else 1.0

    rng = np.random.default_rng(seed)
    dists = []
    for _ in range(n_poses):
        rot = random_rotations(skeleton.n_joints, rng)
        a = linear_blend_skinning(x, skeleton, pred, rot)
        b = linear_blend_skinning(x, skeleton, gt, rot)
        dists.append(np.linalg.norm(a - b, axis=1).mean())
    return SkinningMetrics(
        float(precision), float(recall), _avg_l1(pred, gt), float(np.mean(dists))
    )


def mean_metrics(rows: list[SkinningMetrics]) -> SkinningMetrics:
    """Mean of per-mesh metrics (DESIGN §7: per mesh, then averaged over meshes)."""
    if not rows:
        raise ValueError("cannot average an empty list of skinning metrics")
    return SkinningMetrics(*(float(np.mean([getattr(r, k) for r in rows])) for k in SKIN_KEYS))
