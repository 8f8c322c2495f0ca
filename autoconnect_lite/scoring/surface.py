"""Inside or outside the mesh: a signed distance read from surface samples with normals.

Artists place joints inside the body, and so does the zoo: none of its ground-truth joints
lies outside its mesh. Whether a predicted joint does is a check a user makes at a glance, so
the evaluation reports it (``outside_rate``) and the joint refinement of ``rig`` uses the
same field (:mod:`autoconnect_lite.pretrain.refine`).

Meshes from the wild are rarely watertight (open cuffs, separate eyes and buttons, the zoo's
``varied`` pieces), so an exact inside test is not available. The field is read from dense
area-uniform surface samples ``p_i`` (:func:`sample_surface`, which also gives RigFormer its
point clouds) with outward normals ``n_i``:

    d(x) = |x - p_1| * sign( mean_{i <= k} (x - p_i) . n_i ),

the distance to the nearest sample, signed by the mean side of the ``k`` nearest samples'
tangent planes (negative inside). With ``k > 1`` one badly oriented face cannot flip it.

A game character is often several pieces that intersect: a torso with a belt, plates and a
head pushed into it. Inside the torso but near a plate's outer face, the nearest samples are
the plate's and they vote "outside". The solid such a mesh models is the union of its closed
pieces, and the signed distance of a union is the least of its parts', so the field also
reads each *closed* piece ``s`` (a connected piece every edge of which joins two faces, of
positive volume) on its own samples, and takes

    d(x) = min( d_all(x), min_{s : x in box(s)} d_s(x) ),

``d_s`` voted by the ``k`` nearest samples of piece ``s`` alone and counted only inside the
piece's bounding box. Open pieces (sheets, capes, cuffs) keep only the vote of all the
samples, where they cannot claim the space behind them. A mesh of one closed surface (every
zoo character of the base shape) reads exactly as without this (:meth:`SurfaceField.from_mesh`
with ``solids=False`` skips it).

Explained in lesson 02.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from scipy.spatial import cKDTree

#: Surface samples of a field: dense enough that a sample lies within a fraction of a
#: limb's radius of every surface point of a normalized character.
SURFACE_SAMPLES = 30_000
#: Nearest samples whose tangent planes vote on the sign.
SIGN_NEIGHBOURS = 8


def sample_surface(mesh, n: int, rng: np.random.Generator, weights: np.ndarray | None = None):
    """Area-uniform random points on a triangle mesh, with face normals.

    Parameters
    ----------
    mesh : trimesh.Trimesh
    n : int
        Number of points.
    rng : numpy Generator
    weights : (V, J) array, optional
        Per-vertex skinning weights to interpolate (barycentric) at the points.

    Returns
    -------
    points : (n, 3) float64
    normals : (n, 3) float64, unit
    point_weights : (n, J) float64 or None
    """
    points, normals, face, bary = _sample_faces(mesh, n, rng)
    point_weights = None
    if weights is not None:
        faces = np.asarray(mesh.faces)
        point_weights = np.einsum("nk,nkj->nj", bary, np.asarray(weights)[faces[face]])
    return points, normals, point_weights


def _sample_faces(mesh, n: int, rng: np.random.Generator):
    """:func:`sample_surface`'s points and normals, with each one's face (n,) and
    barycentric coordinates (n, 3)."""
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    tri = vertices[faces]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(cross, axis=1)
    if not area.sum() > 0:
        raise ValueError("cannot sample points on a mesh with zero surface area")
    face = rng.choice(len(faces), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    bary = np.stack([1 - u - v, u, v], axis=1)  # (n, 3)
    points = np.einsum("nk,nkd->nd", bary, tri[face])
    normals = cross[face] / np.maximum(area[face], 1e-12)[:, None]
    return points, normals, face, bary


def closed_pieces(mesh) -> np.ndarray:
    """Which connected piece of ``mesh`` each face belongs to, ``-1`` for open pieces.

    Vertices at the same position are merged first (a glTF splits them along UV seams), so
    a piece is what a modeller would call one. A piece is closed when every one of its edges
    joins exactly two faces and its signed volume is positive (faces wound outward).

    Returns
    -------
    (F,) int array
        ``0 … P-1`` for the ``P`` closed pieces, ``-1`` for the faces of open ones.
    """
    welded = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    welded.merge_vertices()  # re-indexes the faces, keeping their order
    label = trimesh.graph.connected_component_labels(
        welded.face_adjacency, node_count=len(welded.faces)
    )
    faces_on_edge = np.bincount(welded.edges_unique_inverse)[welded.edges_unique_inverse]
    open_piece = np.zeros(label.max() + 1, bool)
    open_piece[label[welded.edges_face[faces_on_edge != 2]]] = True
    tri = welded.triangles
    volume = np.bincount(
        label, np.einsum("fd,fd->f", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    )
    closed = ~open_piece & (volume > 0)
    renumber = np.full(len(closed), -1)
    renumber[closed] = np.arange(closed.sum())
    return renumber[label]


@dataclass
class SurfaceField:
    """Signed distance to a surface, from samples with normals.

    Attributes
    ----------
    points : (S, 3) float64 array
        Surface samples.
    normals : (S, 3) float64 array
        Their unit outward normals.
    k : int
        Samples whose planes vote on the sign.
    piece : (S,) int array, optional
        The closed piece each sample lies on (:func:`closed_pieces`), ``-1`` on open pieces;
        with two pieces or more the field is the union of the closed ones' (module
        docstring). ``None``: one surface.
    """

    points: np.ndarray
    normals: np.ndarray
    k: int = SIGN_NEIGHBOURS
    piece: np.ndarray | None = None
    _solids: list = field(default_factory=list, init=False, repr=False)

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=np.float64)
        self.normals = np.asarray(self.normals, dtype=np.float64)
        if self.points.ndim != 2 or self.points.shape[1] != 3 or len(self.points) == 0:
            raise ValueError(f"surface samples must be (S, 3), got {self.points.shape}")
        if self.normals.shape != self.points.shape:
            raise ValueError(
                f"normals {self.normals.shape} must match the samples {self.points.shape}"
            )
        if not (np.isfinite(self.points).all() and np.isfinite(self.normals).all()):
            raise ValueError("surface samples and normals must be finite (found NaN or inf)")
        self.k = max(1, min(int(self.k), len(self.points)))
        self._tree = cKDTree(self.points)
        self._solids = []
        if self.piece is None:
            return
        self.piece = np.asarray(self.piece).reshape(-1)
        if self.piece.shape != (len(self.points),):
            raise ValueError(
                f"piece must give one id per sample ({len(self.points)}), got {self.piece.shape}"
            )
        ids = np.unique(self.piece)
        if len(ids) < 2:  # one surface, closed or open: the vote of all the samples
            return
        for s in ids[ids >= 0]:
            on = self.piece == s
            if on.sum() < self.k:  # too small to hold a joint, or to vote
                continue
            self._solids.append((cKDTree(self.points[on]), self.normals[on]))

    @classmethod
    def from_mesh(
        cls,
        mesh,
        samples: int = SURFACE_SAMPLES,
        seed: int = 0,
        k: int = SIGN_NEIGHBOURS,
        solids: bool = True,
    ) -> SurfaceField:
        """The field of a trimesh mesh, from ``samples`` area-uniform points (seeded).

        ``solids``: read the mesh as the union of its closed pieces (module docstring);
        ``False`` reads it as one surface. The samples are the same either way."""
        if len(np.asarray(mesh.faces)) == 0:
            raise ValueError("the mesh has no faces to read a surface from")
        points, normals, face, _ = _sample_faces(mesh, samples, np.random.default_rng(seed))
        piece = closed_pieces(mesh)[face] if solids else None
        return cls(points, normals, k, piece)

    def signed_distance(self, x: np.ndarray) -> np.ndarray:
        """(Q, 3) query points -> (Q,) signed distances (negative inside)."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"query points must be (Q, 3), got {x.shape}")
        if not np.isfinite(x).all():
            raise ValueError("query points must be finite (found NaN or inf)")
        if len(x) == 0:
            return np.zeros(0)
        d = _vote(self._tree, self.normals, self.k, x)
        for tree, normals in self._solids:  # the union: the least of the closed pieces'
            box = ((x >= tree.mins) & (x <= tree.maxes)).all(axis=1)
            if box.any():
                d[box] = np.minimum(d[box], _vote(tree, normals, self.k, x[box]))
        return d

    def outside(self, x: np.ndarray) -> np.ndarray:
        """(Q, 3) points -> (Q,) bool: which lie outside the surface."""
        return self.signed_distance(x) > 0


def _vote(tree: cKDTree, normals: np.ndarray, k: int, x: np.ndarray) -> np.ndarray:
    """Distance from each of ``x`` (Q, 3) to the nearest sample of ``tree`` (its ``data``,
    (S, 3), with ``normals`` (S, 3)), signed by the mean side of its ``k`` nearest samples'
    tangent planes: (Q,)."""
    dist, idx = tree.query(x, k=k)
    dist, idx = np.asarray(dist).reshape(len(x), -1), np.asarray(idx).reshape(len(x), -1)
    side = np.einsum("qkd,qkd->qk", x[:, None] - tree.data[idx], normals[idx])
    return np.where(side.mean(axis=1) > 0, 1.0, -1.0) * dist[:, 0]


def outside_rate(joints: np.ndarray, field: SurfaceField) -> float:
    """Share of ``(J, 3)`` joints that lie outside the surface of ``field`` (NaN for none)."""
    joints = np.asarray(joints, dtype=np.float64).reshape(-1, 3)
    if len(joints) == 0:
        return float("nan")
    return float(field.outside(joints).mean())
