"""Vertex-to-joint distances for skinning: Euclidean, smoothed, volumetric and surface.

Every distance here is measured to a joint's **handle** (DESIGN §7): joint ``j`` deforms
the region of its bones, the segments from ``j`` to each of its children, so its handle is
the union of those segments; a leaf's handle is its own point. All functions return a
``(V, J)`` array ``D`` with ``D[v, j]`` the distance from vertex ``v`` to joint ``j``'s handle.

- :func:`euclidean_distances`: the straight line, ``autoconnect_lite.skeleton.handle_distances``
  (the one definition of the handle distance, under the name this lesson compares). It is
  what static k-nearest skinning uses, and it is wrong where two parts touch (a hand resting
  on the hip is closer to the hip bone than to the hand's own bones).
- :func:`smoothed_distances`: the Euclidean distance measured from the vertices of a
  Laplacian-smoothed copy of the mesh (the paper's appendix A.1 uses 5 and 10 iterations).
  Smoothing pulls thin parts towards their own bones and apart from their neighbours.
- :func:`volumetric_distances`: the length of the shortest path that stays inside the solid
  (HeterSkinNet's "HollowDist", the paper's §3.3 at 256^3): the watertight mesh is voxelized,
  and a multi-source Dijkstra runs from each handle's voxels over the 26-neighbour graph of
  interior voxels. A path from the hip bone to the hand must go up the body and down the
  arm, so it cannot shortcut through the air between them.
- :func:`surface_distances`: an optional geodesic along the surface (heat method of
  potpourri3d), from the vertices closest to each handle.

Explained in lesson 05.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy import ndimage, sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from ..skeleton import Skeleton, as_points, handle_segments, segment_distances
from ..skeleton import handle_distances as euclidean_distances

#: Default voxel resolution of the volumetric distance (voxels along the longest side).
DEFAULT_RESOLUTION = 64
#: Laplacian smoothing iterations of the smoothed distances (paper, appendix A.1).
SMOOTHING_ITERATIONS = (5, 10)


def _check_mesh(mesh) -> trimesh.Trimesh:
    if not isinstance(mesh, trimesh.Trimesh):
        raise ValueError(f"mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
    if len(mesh.vertices) == 0 or len(mesh.faces) == 0:
        raise ValueError("mesh has no vertices or no faces")
    as_points(mesh.vertices)
    return mesh


def smoothed_vertices(mesh: trimesh.Trimesh, iterations: int) -> np.ndarray:
    """Vertices of a Laplacian-smoothed copy of ``mesh`` (``trimesh.smoothing.filter_laplacian``,
    lambda 0.5, volume preserving); the input is not modified.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices.
    iterations : int
        Smoothing iterations (>= 0).

    Returns
    -------
    (V, 3) array of float64
    """
    _check_mesh(mesh)
    if iterations < 0:
        raise ValueError(f"iterations must be >= 0, got {iterations}")
    copy = trimesh.Trimesh(
        np.array(mesh.vertices, dtype=np.float64), np.array(mesh.faces), process=False
    )
    if iterations:
        trimesh.smoothing.filter_laplacian(copy, iterations=int(iterations))
    return np.asarray(copy.vertices, dtype=np.float64)


def smoothed_distances(mesh: trimesh.Trimesh, skeleton: Skeleton, iterations: int) -> np.ndarray:
    """Distance from each vertex of a Laplacian-smoothed copy of the mesh to each handle.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices.
    skeleton : Skeleton
        J joints (not smoothed).
    iterations : int
        Smoothing iterations; the paper uses 5 and 10.

    Returns
    -------
    (V, J) array of float64

    Explained in lesson 05.
    """
    return euclidean_distances(smoothed_vertices(mesh, iterations), skeleton)


@dataclass(frozen=True)
class Voxelization:
    """A solid voxelization of a watertight mesh.

    Attributes
    ----------
    solid : (X, Y, Z) array of bool
        True for voxels inside the solid or crossed by its surface.
    origin : (3,) array of float64
        Centre of voxel ``(0, 0, 0)``.
    pitch : float
        Side of a voxel.
    """

    solid: np.ndarray
    origin: np.ndarray
    pitch: float

    def centers(self, index: np.ndarray) -> np.ndarray:
        """(N, 3) centres of voxels given as (N, 3) integer indices."""
        return self.origin + np.asarray(index, dtype=np.float64) * self.pitch

    def index_of(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) integer index of the voxel containing each point (clipped to the grid)."""
        idx = np.rint((np.asarray(points, dtype=np.float64) - self.origin) / self.pitch)
        return np.clip(idx.astype(np.int64), 0, np.asarray(self.solid.shape) - 1)


def voxelize(mesh: trimesh.Trimesh, resolution: int = DEFAULT_RESOLUTION) -> Voxelization:
    """Voxelize a watertight mesh into a solid grid.

    The surface is subdivided until every edge is shorter than half a voxel, the voxels of
    its vertices are marked, and the enclosed cavities are filled
    (``scipy.ndimage.binary_fill_holes``). Two parts closer than about one voxel merge. A mesh
    with holes wider than a voxel is not filled: only its shell is solid.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        A closed (watertight) mesh.
    resolution : int
        Voxels along the longest side of the mesh's bounding box (64 by default; the paper
        uses 256).

    Returns
    -------
    Voxelization
    """
    _check_mesh(mesh)
    if not 4 <= int(resolution) <= 1024:
        raise ValueError(f"resolution must be between 4 and 1024 voxels, got {resolution}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    pitch = float((hi - lo).max()) / int(resolution)
    if not pitch > 0:
        raise ValueError("cannot voxelize a mesh of zero extent")
    origin = lo - pitch  # one empty voxel of padding on every side
    shape = np.ceil((hi - lo) / pitch).astype(np.int64) + 3
    dense, _ = trimesh.remesh.subdivide_to_size(
        vertices, np.asarray(mesh.faces), max_edge=pitch / 2, max_iter=20
    )
    grid = Voxelization(np.zeros(shape, dtype=bool), origin, pitch)
    idx = grid.index_of(dense)
    surface = np.zeros(shape, dtype=bool)
    surface[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    return Voxelization(ndimage.binary_fill_holes(surface), origin, pitch)


_OFFSETS = np.array(
    [
        (a, b, c)
        for a in (-1, 0, 1)
        for b in (-1, 0, 1)
        for c in (-1, 0, 1)
        if (a, b, c) > (0, 0, 0)
    ],
    dtype=np.int64,
)  # the 13 "forward" offsets of the 26-neighbourhood


def _interior_graph(grid: Voxelization) -> tuple[sparse.csr_matrix, np.ndarray, np.ndarray]:
    """Symmetric 26-neighbour graph of the solid voxels; edge weight = centre distance."""
    solid = grid.solid
    number = np.full(solid.shape, -1, dtype=np.int64)
    cells = np.argwhere(solid)
    number[tuple(cells.T)] = np.arange(len(cells))
    padded = np.pad(number, 1, constant_values=-1)
    rows, cols, vals = [], [], []
    for off in _OFFSETS:
        sl = tuple(slice(1 + o, 1 + o + n) for o, n in zip(off, solid.shape, strict=True))
        nb = padded[sl][solid]  # neighbour number of every solid voxel at this offset
        ok = nb >= 0
        src = np.flatnonzero(ok)
        rows.append(src)
        cols.append(nb[ok])
        vals.append(np.full(len(src), grid.pitch * float(np.linalg.norm(off))))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    n = len(cells)
    return (
        sparse.coo_matrix((np.r_[w, w], (np.r_[r, c], np.r_[c, r])), shape=(n, n)).tocsr(),
        cells,
        number,
    )


def volumetric_distances(
    mesh: trimesh.Trimesh,
    skeleton: Skeleton,
    resolution: int = DEFAULT_RESOLUTION,
    points=None,
) -> np.ndarray:
    """Shortest-path distance inside the solid from each vertex to each joint's handle.

    The watertight mesh is voxelized (:func:`voxelize`); the solid voxels form a graph with
    edges to their 26 neighbours, weighted by the distance between centres. Each handle
    becomes a virtual source joined to the solid voxels it passes through (weight: centre to
    handle distance; a handle that lies wholly outside the solid is joined to the solid
    voxels nearest to it instead), and ``scipy.sparse.csgraph.dijkstra`` runs once per
    joint. A vertex reads the distance of its nearest solid voxel. Because no path through
    the solid is shorter than the straight line, the result is
    ``max(euclidean, voxel path length)``: close to the Euclidean distance where the
    straight line stays inside (the 26-neighbour paths run a few percent long, plus about
    one voxel), and much longer where the line would leave the solid. Accurate to about one
    voxel (``longest side / resolution``); parts closer than a voxel merge. Vertices in a
    part of the solid that no path reaches from the handle get ``inf``.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        A closed mesh with V vertices.
    skeleton : Skeleton
        J joints in the mesh's frame.
    resolution : int
        Voxels along the longest side (64 by default, 256 as in the paper).
    points : (P, 3) array of float, optional
        Where to measure (the mesh vertices when omitted).

    Returns
    -------
    (V, J) or (P, J) array of float64

    Explained in lesson 05.
    """
    _check_mesh(mesh)
    p = as_points(mesh.vertices if points is None else points)
    grid = voxelize(mesh, resolution)
    graph, cells, number = _interior_graph(grid)
    n_cells = len(cells)
    centers = grid.centers(cells)
    tree = cKDTree(centers)
    starts, ends, owner = handle_segments(skeleton)
    n_joints = skeleton.n_joints

    # virtual source node n_cells + j -> solid voxels near handle j
    src_rows, src_cols, src_w = [], [], []
    for j in range(n_joints):
        segs = np.flatnonzero(owner == j)
        pieces = []
        for s in segs:
            n = max(2, int(np.ceil(np.linalg.norm(ends[s] - starts[s]) / (grid.pitch / 4))) + 1)
            pieces.append(starts[s] + np.linspace(0, 1, n)[:, None] * (ends[s] - starts[s]))
        samples = np.concatenate(pieces)
        idx = grid.index_of(samples)
        near = np.unique(number[tuple(idx.T)])
        near = near[near >= 0]
        if len(near) == 0:  # the handle lies outside the solid: join its nearest voxels
            _, nearest = tree.query(samples, k=1)
            near = np.unique(nearest)
        d = segment_distances(centers[near], starts[segs], ends[segs])[0].min(axis=1)
        src_rows.append(np.full(len(near), n_cells + j))
        src_cols.append(near)
        src_w.append(np.maximum(d, 1e-12))  # csgraph drops explicit zeros
    g = graph.tocoo()
    n_all = n_cells + n_joints
    full = sparse.coo_matrix(
        (
            np.r_[g.data, np.concatenate(src_w)],
            (np.r_[g.row, np.concatenate(src_rows)], np.r_[g.col, np.concatenate(src_cols)]),
        ),
        shape=(n_all, n_all),
    ).tocsr()
    dist = csgraph.dijkstra(full, directed=True, indices=np.arange(n_cells, n_all))  # (J, n_all)

    idx = grid.index_of(p)
    cell = number[tuple(idx.T)]
    outside = cell < 0
    if outside.any():
        cell[outside] = tree.query(p[outside], k=1)[1]
    voxel_d = dist[:, cell].T  # (P, J)
    return np.maximum(euclidean_distances(p, skeleton), voxel_d)


def surface_distances(mesh: trimesh.Trimesh, skeleton: Skeleton) -> np.ndarray:
    """Geodesic distance along the surface (heat method, potpourri3d) to each handle.

    For each joint, the sources are the vertices within one mean edge length of the
    vertex nearest to its handle; the result is ``max(euclidean, d_near + surface
    distance from those sources)``, where ``d_near`` is the handle's nearest vertex
    distance. Unlike the volumetric distance it also grows across a hollow (a path must
    walk around the surface), so it over-separates thick parts; it is shown in lesson 05 as
    a comparison.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, manifold triangles.
    skeleton : Skeleton
        J joints.

    Returns
    -------
    (V, J) array of float64
    """
    import potpourri3d as pp3d

    _check_mesh(mesh)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    euclid = euclidean_distances(vertices, skeleton)
    solver = pp3d.MeshHeatMethodDistanceSolver(vertices, np.asarray(mesh.faces, dtype=np.int64))
    edge = float(np.asarray(mesh.edges_unique_length).mean())
    out = np.empty_like(euclid)
    for j in range(skeleton.n_joints):
        d_near = euclid[:, j].min()
        sources = np.flatnonzero(euclid[:, j] <= d_near + edge)
        geo = solver.compute_distance_multisource(sources.tolist())
        out[:, j] = np.maximum(euclid[:, j], d_near + geo)
    return out


__all__ = [
    "DEFAULT_RESOLUTION",
    "SMOOTHING_ITERATIONS",
    "Voxelization",
    "euclidean_distances",
    "smoothed_distances",
    "smoothed_vertices",
    "surface_distances",
    "volumetric_distances",
    "voxelize",
]
