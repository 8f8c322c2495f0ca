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
  interior voxels (:func:`solid_distances`, the part lesson 06's students write). A path from the hip bone to the hand must go up the body and down the
  arm, so it cannot shortcut through the air between them.
- :func:`surface_distances`: an optional geodesic along the surface (heat method of
  potpourri3d), from the vertices closest to each handle.

Explained in lesson 05.
"""

from __future__ import annotations

from collections.abc import Callable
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


def _numbered(solid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (N, 3) indices of the solid voxels (``np.argwhere`` order) and a grid holding each
    solid voxel's number in that order (-1 elsewhere)."""
    cells = np.argwhere(solid)
    number = np.full(solid.shape, -1, dtype=np.int64)
    number[tuple(cells.T)] = np.arange(len(cells))
    return cells, number


def _interior_graph(solid: np.ndarray, pitch: float) -> sparse.csr_matrix:
    """Symmetric 26-neighbour graph of the solid voxels (numbered as :func:`_numbered`);
    edge weight = centre distance."""
    cells, number = _numbered(solid)
    padded = np.pad(number, 1, constant_values=-1)
    rows, cols, vals = [], [], []
    for off in _OFFSETS:
        sl = tuple(slice(1 + o, 1 + o + n) for o, n in zip(off, solid.shape, strict=True))
        nb = padded[sl][solid]  # neighbour number of every solid voxel at this offset
        ok = nb >= 0
        src = np.flatnonzero(ok)
        rows.append(src)
        cols.append(nb[ok])
        vals.append(np.full(len(src), pitch * float(np.linalg.norm(off))))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    n = len(cells)
    return sparse.coo_matrix((np.r_[w, w], (np.r_[r, c], np.r_[c, r])), shape=(n, n)).tocsr()


def solid_distances(solid: np.ndarray, pitch: float, start: np.ndarray) -> np.ndarray:
    """Shortest-path lengths inside a solid voxel grid, from K sets of start voxels.

    The volumetric geodesic's core (HeterSkinNet's HollowDist): a path steps from a solid
    voxel to any of its 26 solid neighbours, each step as long as the distance between the
    two centres (``pitch`` times 1, sqrt 2 or sqrt 3), and starts at a start voxel with that
    voxel's start length. One virtual source per field is joined to its start voxels (edges
    as long as the start lengths) and ``scipy.sparse.csgraph.dijkstra`` runs from the K
    sources.

    Parameters
    ----------
    solid : (X, Y, Z) array of bool
        The solid voxels; the N of them are numbered in ``np.argwhere(solid)`` order.
    pitch : float
        Side of a voxel (> 0).
    start : (K, N) array of float
        Field k's length at each solid voxel where its paths may start (for a handle: the
        distance from the voxel's centre to the handle), ``inf`` elsewhere.

    Returns
    -------
    (K, N) array of float64
        ``D[k, n] = min over start voxels s of start[k, s] + the shortest path from s to
        n``; ``inf`` where no path of solid voxels leads from a start voxel of field k.

    Explained in lesson 06 (its central exercise).
    """
    solid = np.asarray(solid)
    if solid.ndim != 3 or solid.dtype != bool:
        raise ValueError(f"solid must be a 3D bool array, got {solid.dtype} of shape {solid.shape}")
    if not (np.isfinite(pitch) and pitch > 0):
        raise ValueError(f"pitch must be > 0, got {pitch}")
    n = int(solid.sum())
    start = np.asarray(start, dtype=np.float64)
    if start.ndim != 2 or start.shape[1] != n:
        raise ValueError(f"start must be (K, {n}), one column per solid voxel, got {start.shape}")
    if np.isnan(start).any() or (start < 0).any():
        raise ValueError("start lengths must be >= 0 (inf where a path may not start)")
    k = len(start)
    g = _interior_graph(solid, float(pitch)).tocoo()
    field, cell = np.nonzero(np.isfinite(start))
    full = sparse.coo_matrix(
        (
            np.r_[g.data, np.maximum(start[field, cell], 1e-12)],  # csgraph drops explicit zeros
            (np.r_[g.row, n + field], np.r_[g.col, cell]),
        ),
        shape=(n + k, n + k),
    ).tocsr()
    return csgraph.dijkstra(full, directed=True, indices=np.arange(n, n + k))[:, :n]


def volumetric_distances(
    mesh: trimesh.Trimesh,
    skeleton: Skeleton,
    resolution: int = DEFAULT_RESOLUTION,
    points=None,
    path_lengths: Callable[[np.ndarray, float, np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """Shortest-path distance inside the solid from each vertex to each joint's handle.

    The watertight mesh is voxelized (:func:`voxelize`). Each handle starts its paths at the
    solid voxels it passes through, at the distance of their centres from it (a handle that
    lies wholly outside the solid starts at the solid voxels nearest to it instead), and
    :func:`solid_distances` finds every solid voxel's shortest path from there over the
    26-neighbour graph of the solid voxels. A vertex reads the distance of its nearest solid voxel. Because no path through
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
    path_lengths : callable, optional
        ``path_lengths(solid, pitch, start) -> (J, N)`` in place of :func:`solid_distances`
        (lesson 06 skins its creature with the student's).

    Returns
    -------
    (V, J) or (P, J) array of float64

    Explained in lesson 05.
    """
    _check_mesh(mesh)
    p = as_points(mesh.vertices if points is None else points)
    grid = voxelize(mesh, resolution)
    cells, number = _numbered(grid.solid)
    centers = grid.centers(cells)
    tree = cKDTree(centers)
    starts, ends, owner = handle_segments(skeleton)

    # the start voxels of each handle: the solid voxels it passes through, at their centre's
    # distance from it
    start = np.full((skeleton.n_joints, len(cells)), np.inf)
    for j in range(skeleton.n_joints):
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
        start[j, near] = segment_distances(centers[near], starts[segs], ends[segs])[0].min(axis=1)
    paths = solid_distances if path_lengths is None else path_lengths
    dist = np.asarray(paths(grid.solid, grid.pitch, start), dtype=np.float64)  # (J, n_cells)
    if dist.shape != start.shape:
        name = getattr(paths, "__name__", "path_lengths")
        raise ValueError(f"{name} returned shape {dist.shape}, expected {start.shape} (K, N)")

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
    "solid_distances",
    "surface_distances",
    "volumetric_distances",
    "voxelize",
]
