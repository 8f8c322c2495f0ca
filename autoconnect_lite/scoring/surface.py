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

Explained in lesson 02.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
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
    point_weights = None
    if weights is not None:
        point_weights = np.einsum("nk,nkj->nj", bary, np.asarray(weights)[faces[face]])
    return points, normals, point_weights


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
    """

    points: np.ndarray
    normals: np.ndarray
    k: int = SIGN_NEIGHBOURS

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

    @classmethod
    def from_mesh(
        cls, mesh, samples: int = SURFACE_SAMPLES, seed: int = 0, k: int = SIGN_NEIGHBOURS
    ) -> SurfaceField:
        """The field of a trimesh mesh, from ``samples`` area-uniform points (seeded)."""
        if len(np.asarray(mesh.faces)) == 0:
            raise ValueError("the mesh has no faces to read a surface from")
        points, normals, _ = sample_surface(mesh, samples, np.random.default_rng(seed))
        return cls(points, normals, k)

    def signed_distance(self, x: np.ndarray) -> np.ndarray:
        """(Q, 3) query points -> (Q,) signed distances (negative inside)."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"query points must be (Q, 3), got {x.shape}")
        if not np.isfinite(x).all():
            raise ValueError("query points must be finite (found NaN or inf)")
        if len(x) == 0:
            return np.zeros(0)
        dist, idx = self._tree.query(x, k=self.k)
        dist, idx = np.asarray(dist).reshape(len(x), -1), np.asarray(idx).reshape(len(x), -1)
        side = np.einsum("qkd,qkd->qk", x[:, None] - self.points[idx], self.normals[idx])
        sign = np.where(side.mean(axis=1) > 0, 1.0, -1.0)
        return sign * dist[:, 0]

    def outside(self, x: np.ndarray) -> np.ndarray:
        """(Q, 3) points -> (Q,) bool: which lie outside the surface."""
        return self.signed_distance(x) > 0


def outside_rate(joints: np.ndarray, field: SurfaceField) -> float:
    """Share of ``(J, 3)`` joints that lie outside the surface of ``field`` (NaN for none)."""
    joints = np.asarray(joints, dtype=np.float64).reshape(-1, 3)
    if len(joints) == 0:
        return float("nan")
    return float(field.outside(joints).mean())
