"""Bone heat: skin weights by heat diffusion over the surface (Baran and Popović 2007).

The method behind Blender's Automatic Weights (Ctrl+P > With Automatic Weights), written
with the mesh's cotangent Laplacian and scipy's sparse LU. For every joint ``i`` the
weights ``w_i`` over the V vertices solve

    (-Δ + H) w_i = H p_i,

the steady state of heat spreading over the surface while each vertex is cooled towards
``p_i`` with strength ``H``:

* ``Δ = M⁻¹ L`` is the discrete Laplace-Beltrami operator: ``L`` the cotangent Laplacian
  (``potpourri3d.cotan_laplacian``, positive semi-definite) and ``M`` the lumped vertex
  areas (``potpourri3d.vertex_areas``). Multiplying by ``M`` gives the symmetric system
  ``(L + M H) w_i = M H p_i``, factorized once; every joint is one solve.
* ``H_jj = c · n_j / d_j²``, with ``d_j`` the distance from vertex ``j`` to its nearest
  handle and ``n_j`` the number of handles at that distance (ties within
  ``1 + TIE_TOLERANCE``) that the vertex *sees*: the straight segment from the vertex to
  the handle's closest point crosses no triangle of the mesh (a ray test, ``trimesh``'s
  embree ray caster). A vertex whose nearest handle is hidden (an arm's inner side, facing
  the torso's bone) gets ``H = 0`` and its weights come from its neighbours alone.
  The handles are DESIGN §7's (the bones to a joint's children), with two changes that
  make them Blender's bones: a leaf reaches on past its joint, continuing its parent's
  bone by that bone's length (Blender's glTF importer gives a leaf bone its parent's
  length), and a bone's far end belongs to the child whose bone starts there.
* ``c = 4`` (``BoneHeatConfig.heat``) reproduces Blender's solver, whose Laplacian is
  weaker against ``H`` than ``M⁻¹ L`` (it is normalized by its own vertex areas): on
  subdivided cylinders with chains of 2, 3 and 4 bones these weights lie within avg L1
  0.028, 0.054 and 0.028 of Blender's with ``c = 4``, against 0.065, 0.170 and 0.249 with
  the paper's ``c = 1`` (``tests/test_skinning_bone_heat.py`` holds the comparison).
* ``p_ij = 1 / n_j`` when handle ``i`` is one of those visible nearest handles, else 0.

As in Blender, the raw solution is then cut off below ``WEIGHT_LIMIT_END`` and faded
between that and ``WEIGHT_LIMIT_START`` (``heat_limit_weight`` in Blender's
``meshlaplacian.cc``), and every row is normalized to sum to 1 (Blender's armature
modifier divides by the row's sum when it deforms).

Three things Blender leaves undone are decided here. A connected part of the mesh where no
vertex sees its nearest handle (a closed helmet around the head bone, say) has no source
of heat and a singular system: Blender reports "failed to find a solution" and leaves the
part unweighted; here its vertices use their nearest handle without the visibility test.
Vertices at one position are welded first (:func:`~.weld.weld`), as Blender's
Merge by Distance does, so the heat crosses glTF's UV and normal seams. And triangles
without area (``DEGENERATE_AREA``) are left out, as they have no cotangent weights.

Explained in lesson 05.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import potpourri3d
import trimesh
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from ..skeleton import Skeleton, handle_segments, segment_distances
from .weld import weld

#: Handles this much (relative) further than the nearest still count as nearest.
TIE_TOLERANCE = 1e-4
#: Heat below this is no weight at all; between this and ``WEIGHT_LIMIT_START`` it fades
#: linearly to that value (Blender's limits).
WEIGHT_LIMIT_END, WEIGHT_LIMIT_START = 0.025, 0.05
#: Triangles with less area than this times the square of the mesh's size are left out.
DEGENERATE_AREA = 1e-12
#: A vertex's ray to its handle starts and stops this fraction of the way in, so the
#: triangles around the vertex, and a handle lying on the surface, are not hits.
RAY_MARGIN = 1e-4


@dataclass(frozen=True)
class BoneHeatConfig:
    """Options of :func:`bone_heat_weights`.

    Attributes
    ----------
    heat : float
        ``c`` of ``H_jj = c / d_j²``: 4 is Blender's solver in these units (module
        docstring); Baran and Popović's 1 diffuses twice as far.
    min_distance : float
        Distances below this (normalized units) count as this, so a vertex on a bone gets
        a finite ``H`` (Blender's ``1e-4``).
    visibility : bool
        Source heat only from handles a vertex sees (the paper's rule). ``False`` sources
        every vertex from its nearest handle.
    leaf_length : float
        A leaf's heat comes from a segment continuing its parent's bone by this fraction
        of that bone's length (:func:`heat_segments`); 0: from the leaf's point.
    """

    heat: float = 4.0
    min_distance: float = 1e-4
    visibility: bool = True
    leaf_length: float = 1.0

    def __post_init__(self):
        if not (np.isfinite(self.heat) and self.heat > 0):
            raise ValueError(f"heat must be > 0, got {self.heat}")
        if not (np.isfinite(self.min_distance) and self.min_distance > 0):
            raise ValueError(f"min_distance must be > 0, got {self.min_distance}")
        if not (np.isfinite(self.leaf_length) and self.leaf_length >= 0):
            raise ValueError(f"leaf_length must be >= 0, got {self.leaf_length}")


def heat_segments(
    skeleton: Skeleton, leaf_length: float = 1.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The segments that carry each joint's heat: its handle (DESIGN §7), a leaf extended.

    Parameters
    ----------
    skeleton : Skeleton
        J joints.
    leaf_length : float
        A leaf's handle is a segment continuing its parent's bone by this fraction of that
        bone's length (Blender's glTF importer gives a leaf bone its parent's length); 0
        keeps the leaf's point (:func:`~autoconnect_lite.skeleton.handle_segments`).

    Returns
    -------
    starts, ends : (S, 3) arrays of float64
    owner : (S,) array of int64
        As :func:`~autoconnect_lite.skeleton.handle_segments` returns them.
    """
    starts, ends, owner = handle_segments(skeleton)
    if leaf_length > 0:
        leaf = np.flatnonzero(np.all(starts == ends, axis=1))
        parent = skeleton.parents[owner[leaf]]
        has_parent = parent >= 0
        leaf, parent = leaf[has_parent], parent[has_parent]
        ends = ends.copy()
        ends[leaf] = starts[leaf] + leaf_length * (starts[leaf] - skeleton.joints[parent])
    return starts, ends, owner


def visible_nearest_handles(
    mesh: trimesh.Trimesh,
    skeleton: Skeleton,
    visibility: bool = True,
    leaf_length: float = 1.0,
    min_distance: float = 1e-4,
) -> tuple[np.ndarray, np.ndarray]:
    """Each vertex's nearest handles that it sees, and the distance to the nearest.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles; the rays are tested against these triangles.
    skeleton : Skeleton
        J joints, in the mesh's frame.
    visibility : bool
        ``False``: every nearest handle counts as seen.
    leaf_length : float
        How far leaves reach (:func:`heat_segments`).
    min_distance : float
        A handle closer than this to a vertex is seen without a ray test.

    Returns
    -------
    nearest : (V, J) bool array
        ``nearest[v, j]``: joint ``j``'s handle is at vertex ``v``'s smallest distance
        (within ``1 + TIE_TOLERANCE``) and the segment from ``v`` to its closest point
        crosses no triangle. A row is all False when no nearest handle is seen.
    distance : (V,) float64 array
        Distance from each vertex to its nearest handle, seen or not.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    starts, ends, owner = heat_segments(skeleton, leaf_length)
    seg_d, t = segment_distances(vertices, starts, ends)  # (V, S)
    distance = seg_d.min(axis=1)
    tied = seg_d <= distance[:, None] * (1 + TIE_TOLERANCE)
    # a bone's far end is its child's joint, where the child's handle starts: a vertex
    # nearest to that point belongs to the child (past a chain's last joint, to the leaf)
    at_end = tied & (t >= 1 - TIE_TOLERANCE) & (np.linalg.norm(ends - starts, axis=1) > 0)
    keep = tied & ~at_end
    keep[~keep.any(axis=1)] = tied[~keep.any(axis=1)]
    v_idx, s_idx = np.nonzero(keep)
    seen = np.ones(len(v_idx), dtype=bool)
    if visibility and len(mesh.faces):
        target = starts[s_idx] + t[v_idx, s_idx, None] * (ends[s_idx] - starts[s_idx])
        seen = ~_blocked(mesh, vertices[v_idx], target, min_distance)
    nearest = np.zeros((len(vertices), skeleton.n_joints), dtype=bool)
    nearest[v_idx[seen], owner[s_idx[seen]]] = True
    return nearest, distance


def _blocked(
    mesh: trimesh.Trimesh, origins: np.ndarray, targets: np.ndarray, min_distance: float
) -> np.ndarray:
    """(N,) bool: the open segment from each origin to its target crosses a triangle
    (never when they are closer than ``min_distance``)."""
    span = targets - origins
    length = np.linalg.norm(span, axis=1)
    blocked = np.zeros(len(origins), dtype=bool)
    cast = np.flatnonzero(length > min_distance)
    if not len(cast):
        return blocked
    direction = span[cast] / length[cast, None]
    start = origins[cast] + RAY_MARGIN * span[cast]
    _, ray, hits = mesh.ray.intersects_id(
        start, direction, multiple_hits=False, return_locations=True
    )
    reach = np.linalg.norm(hits - start[ray], axis=1)
    blocked[cast[ray[reach < (1 - 2 * RAY_MARGIN) * length[cast[ray]]]]] = True
    return blocked


def heat_limit(weights: np.ndarray) -> np.ndarray:
    """Blender's cut-off of small heat: 0 below ``WEIGHT_LIMIT_END``, a linear fade from 0
    to ``WEIGHT_LIMIT_START`` up to that value, unchanged above.

    Parameters
    ----------
    weights : array of float

    Returns
    -------
    array of float64, the shape of ``weights``
    """
    w = np.asarray(weights, dtype=np.float64)
    fade = (w - WEIGHT_LIMIT_END) / (WEIGHT_LIMIT_START - WEIGHT_LIMIT_END) * WEIGHT_LIMIT_START
    return np.where(w < WEIGHT_LIMIT_END, 0.0, np.where(w < WEIGHT_LIMIT_START, fade, w))


def bone_heat_weights(
    mesh: trimesh.Trimesh, skeleton: Skeleton, config: BoneHeatConfig | None = None
) -> np.ndarray:
    """Skin weights of a mesh for a skeleton by bone heat (module docstring).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles (any frame; ``min_distance`` is in its units).
    skeleton : Skeleton
        J joints, in the mesh's frame.
    config : BoneHeatConfig, optional

    Returns
    -------
    (V, J) float64 array: non-negative rows summing to 1, in ``mesh``'s vertex order
    (vertices at one position get the same row).

    Raises
    ------
    ValueError
        For a mesh without vertices or triangles, or non-finite coordinates.

    Examples
    --------
    >>> import trimesh
    >>> tube = trimesh.creation.cylinder(radius=0.1, height=1.0, sections=16)
    >>> sk = Skeleton([[0, 0, -0.5], [0, 0, 0], [0, 0, 0.5]], [-1, 0, 1])
    >>> w = bone_heat_weights(tube, sk)
    >>> bool(np.allclose(w.sum(axis=1), 1.0))
    True
    """
    config = config or BoneHeatConfig()
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    if len(vertices) == 0 or len(mesh.faces) == 0:
        raise ValueError("bone heat needs a mesh with vertices and triangles")
    if not np.isfinite(vertices).all():
        raise ValueError("the mesh has NaN or infinite vertex coordinates")
    welded, index = weld(mesh)
    points = np.asarray(welded.vertices)
    faces = np.asarray(welded.faces, dtype=np.int64)
    # triangles without area (repeated or collinear corners) have no cotangent weights
    size = float(np.ptp(points, axis=0).max())
    faces = faces[welded.area_faces > DEGENERATE_AREA * size**2]
    welded = trimesh.Trimesh(points, faces, process=False)
    n = len(points)
    nearest, distance = visible_nearest_handles(
        welded, skeleton, config.visibility, config.leaf_length, config.min_distance
    )
    # parts of the surface where no vertex sees its nearest handle: no visibility test there
    adjacency = sparse.coo_matrix(
        (np.ones(3 * len(faces)), (faces.ravel(), np.roll(faces, 1, axis=1).ravel())),
        shape=(n, n),
    )
    _, part = connected_components(adjacency, directed=False)
    sourced = np.bincount(part, weights=nearest.any(axis=1), minlength=part.max() + 1) > 0
    cold = ~sourced[part]
    if cold.any():
        blind, _ = visible_nearest_handles(welded, skeleton, False, config.leaf_length)
        nearest[cold] = blind[cold]
    count = nearest.sum(axis=1)
    p = nearest / np.maximum(count, 1)[:, None]  # (U, J)
    h = config.heat * count / np.maximum(distance, config.min_distance) ** 2
    area = potpourri3d.vertex_areas(points, faces) if len(faces) else np.zeros(n)
    # a vertex in no triangle has no area: it is its own part, sourced, and takes p
    area = np.where(area > 0, area, 1.0)
    laplacian = potpourri3d.cotan_laplacian(points, faces) if len(faces) else None
    system = sparse.diags(area * h)
    if laplacian is not None:
        system = system + laplacian
    heat = splu(sparse.csc_matrix(system)).solve((area * h)[:, None] * p)
    weights = heat_limit(np.clip(heat, 0.0, None))
    total = weights.sum(axis=1, keepdims=True)
    # a vertex whose heat is all cut off keeps its largest raw heat
    empty = total[:, 0] <= 0
    if empty.any():
        weights[empty] = 0.0
        weights[empty, np.argmax(heat[empty], axis=1)] = 1.0
        total = weights.sum(axis=1, keepdims=True)
    return (weights / total)[index]


__all__ = [
    "DEGENERATE_AREA",
    "RAY_MARGIN",
    "TIE_TOLERANCE",
    "WEIGHT_LIMIT_END",
    "WEIGHT_LIMIT_START",
    "BoneHeatConfig",
    "bone_heat_weights",
    "heat_limit",
    "heat_segments",
    "visible_nearest_handles",
]
