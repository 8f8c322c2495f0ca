"""The implicit-surface mesher: a smooth union of primitives, meshed by marching cubes.

The body is the zero level set of the smooth minimum of the primitives' signed distances,

    f(x) = -k log sum_i exp(-d_i(x) / k),

which is below every ``d_i`` and blends touching parts with fillets of size about ``k``
(two surfaces closer than about ``1.4 k`` merge). ``f`` is sampled on a regular grid whose
longest side has ``resolution`` cells; each primitive only adds ``exp(-d_i / k)`` inside its
own bounding box grown by ``cutoff * k`` (outside it the term is below ``exp(-cutoff)``),
which keeps the cost proportional to the volume the body occupies. Marching cubes
(:func:`skimage.measure.marching_cubes`) extracts the surface; only the largest connected
piece is kept, so the result is one closed surface.

Explained in lesson 00.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from skimage.measure import marching_cubes


@dataclass(frozen=True)
class MesherConfig:
    """Settings of :func:`mesh_primitives`.

    Attributes
    ----------
    resolution : int
        Grid cells along the longest side of the body's bounding box.
    blend : float
        Smooth-union size ``k`` in grid cells.
    min_radius : float
        Primitives thinner than this many cells are thickened to it, so that no limb is
        thinner than the grid can resolve (which would break it into pieces).
    cutoff : float
        Each primitive contributes within ``cutoff * k`` of its bounding box.
    """

    resolution: int = 64
    blend: float = 0.6
    min_radius: float = 1.3
    cutoff: float = 7.0


def mesh_primitives(primitives, config: MesherConfig = MesherConfig()):
    """Mesh the smooth union of primitives into one watertight triangle surface.

    Parameters
    ----------
    primitives : sequence of Capsule or Ellipsoid
        P primitives, in any frame.
    config : MesherConfig

    Returns
    -------
    mesh : trimesh.Trimesh
        A single closed component, faces oriented outward.
    primitives : list of Capsule or Ellipsoid
        The primitives as meshed (thin ones thickened to ``config.min_radius`` cells).
    """
    if not primitives:
        raise ValueError("cannot mesh a body without primitives")
    boxes = np.stack([p.bounds() for p in primitives])
    extent = float((boxes[:, 1].max(axis=0) - boxes[:, 0].min(axis=0)).max())
    voxel = extent / config.resolution
    prims = [p.with_min_radius(config.min_radius * voxel) for p in primitives]
    boxes = np.stack([p.bounds() for p in prims])
    k = config.blend * voxel
    pad = 3 * voxel
    origin = boxes[:, 0].min(axis=0) - pad
    shape = np.ceil((boxes[:, 1].max(axis=0) + pad - origin) / voxel).astype(int) + 1
    axes = [(origin[i] + voxel * np.arange(shape[i])).astype(np.float32) for i in range(3)]

    acc = np.zeros(tuple(shape), dtype=np.float32)
    grow = config.cutoff * k
    for prim, box in zip(prims, boxes):
        lo = np.maximum(np.floor((box[0] - grow - origin) / voxel).astype(int), 0)
        hi = np.minimum(np.ceil((box[1] + grow - origin) / voxel).astype(int) + 1, shape)
        x = axes[0][lo[0] : hi[0], None, None]
        y = axes[1][None, lo[1] : hi[1], None]
        z = axes[2][None, None, lo[2] : hi[2]]
        d = prim.sdf(x, y, z).astype(np.float32)
        acc[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] += np.exp(
            np.clip(-d / np.float32(k), -60.0, 60.0)
        )
    field = -k * np.log(np.maximum(acc, np.float32(1e-30)))
    verts, faces, _, _ = marching_cubes(field, level=0.0, spacing=(voxel, voxel, voxel))
    verts = verts.astype(np.float64) + origin
    faces = _largest_component(faces.astype(np.int64), len(verts))
    used, faces = np.unique(faces, return_inverse=True)
    mesh = trimesh.Trimesh(verts[used], faces.reshape(-1, 3), process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh, prims


def _largest_component(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """The faces of the largest vertex-connected piece of a triangle soup."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]]])
    graph = coo_matrix(
        (np.ones(len(edges), dtype=np.int8), (edges[:, 0], edges[:, 1])),
        shape=(n_vertices, n_vertices),
    )
    n, labels = connected_components(graph, directed=False)
    if n == 1:
        return faces
    face_label = labels[faces[:, 0]]
    counts = np.bincount(face_label, minlength=n)
    return faces[face_label == np.argmax(counts)]
