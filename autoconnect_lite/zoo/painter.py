"""The weight painter: artist-like skinning weights from body-part ownership.

Every vertex of a zoo mesh came from the primitive that dominates the smooth union there
(the one with the smallest signed distance), and that primitive's owner joint moves it
rigidly. Near a joint the weights blend smoothly into the joints near the owner in the
tree (at most ``reach`` bones away: parent, children, siblings, grandparent): a candidate
joint ``c`` gets

    w_c ∝ exp(-(e_c - e_min) / tau_c),

where ``e_c`` is the smallest signed distance from the vertex to a primitive owned by
``c``, ``e_min`` that of the dominant primitive, and ``tau_c`` a fraction of the two
parts' thickness. Because only tree neighbours of the dominant part may take weight, a hand
resting on a hip is still moved by the hand alone: influences follow the surface, not the
straight line. At most ``max_influences`` joints keep weight; rows are a partition of unity.
Leaf joints own no primitive (their handle is a point, DESIGN §7) and get no weight.

Explained in lesson 00 (and lesson 05, where these weights are what a predictor learns).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..skeleton import Skeleton
from .primitives import primitive_distances


@dataclass(frozen=True)
class PainterConfig:
    """Settings of :func:`paint_weights`.

    Attributes
    ----------
    blend : float
        ``tau`` as a fraction of the mean thickness of the two parts that blend.
    reach : int
        Joints at most this many bones away from a vertex's part may take weight.
    max_influences : int
        Joints kept per vertex (the largest weights).
    min_weight : float
        Weights below this (before renormalizing) are dropped.
    """

    blend: float = 0.15
    reach: int = 2
    max_influences: int = 4
    min_weight: float = 0.01


def paint_weights(
    vertices, skeleton: Skeleton, primitives, config: PainterConfig = PainterConfig()
):
    """Skinning weights (V, J) of a mesh built from owned primitives.

    Parameters
    ----------
    vertices : (V, 3) array of float
        Mesh vertices.
    skeleton : Skeleton
        J joints; primitive owners index them.
    primitives : sequence of Capsule or Ellipsoid
        The primitives the mesh was made from (each with an ``owner`` joint).
    config : PainterConfig

    Returns
    -------
    weights : (V, J) array of float64
        Non-negative rows summing to 1, at most ``config.max_influences`` non-zeros each.
    part : (V,) array of int
        Index of the dominant primitive of each vertex.
    """
    v = np.asarray(vertices, dtype=np.float64)
    n_joints = skeleton.n_joints
    owners = np.array([p.owner for p in primitives])
    sizes = np.array([p.size for p in primitives])
    d = primitive_distances(primitives, v)  # (V, P)
    part = np.argmin(d, axis=1)

    # per-joint nearest primitive distance e (V, J), inf for joints owning nothing
    e = np.full((len(v), n_joints), np.inf)
    for j in np.unique(owners):
        e[:, j] = d[:, owners == j].min(axis=1)
    thickness = np.zeros(n_joints)
    for j in np.unique(owners):
        thickness[j] = sizes[owners == j].mean()

    # tree neighbourhood: joints at most config.reach bones away
    step = np.eye(n_joints, dtype=bool)
    for parent, child in skeleton.bones:
        step[parent, child] = step[child, parent] = True
    adjacent = np.eye(n_joints, dtype=bool)
    for _ in range(config.reach):
        adjacent = (adjacent.astype(np.int32) @ step.astype(np.int32)) > 0

    owner = owners[part]  # (V,)
    e_min = d[np.arange(len(v)), part]
    tau = config.blend * 0.5 * (thickness[owner][:, None] + thickness[None, :])
    with np.errstate(invalid="ignore", over="ignore"):
        w = np.exp(-(e - e_min[:, None]) / np.maximum(tau, 1e-12))
    w[~adjacent[owner] | ~np.isfinite(e)] = 0.0
    w[np.arange(len(v)), owner] = 1.0

    if n_joints > config.max_influences:
        kth = np.partition(w, n_joints - config.max_influences, axis=1)[
            :, n_joints - config.max_influences
        ]
        w[w < kth[:, None]] = 0.0
    w /= w.sum(axis=1, keepdims=True)
    w[w < config.min_weight] = 0.0
    # ties at the k-th value could leave more than max_influences; keep the first ones
    over = (w > 0).sum(axis=1) > config.max_influences
    for i in np.flatnonzero(over):
        keep = np.argsort(-w[i], kind="stable")[: config.max_influences]
        row = np.zeros(n_joints)
        row[keep] = w[i, keep]
        w[i] = row
    w /= w.sum(axis=1, keepdims=True)
    return w, part
