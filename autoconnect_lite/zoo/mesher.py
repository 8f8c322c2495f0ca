"""The implicit-surface mesher: a smooth union of primitives, meshed by marching cubes.

The body is the zero level set of the primitives' signed distances ``d_1 … d_P`` folded
together with the polynomial smooth minimum

    smin(a, b) = min(a, b) - k h^2 / 4,    h = max(k - |a - b|, 0) / k,

which equals ``min`` wherever the two distances differ by more than ``k`` and rounds the
crease where two parts meet into a fillet of size about ``k``; two surfaces closer than
about ``k / 2`` merge. The capsules of one chain (one ``group``) are first joined by a
plain ``min``, so that a limb does not bulge at each of its joints; groups are folded in
the fixed order of their first primitive, so the field is deterministic. The field is
sampled on a regular grid whose longest side has ``resolution`` cells; each primitive is
only evaluated inside its own bounding box grown by ``k`` plus a margin, which keeps the
cost proportional to the volume the body occupies.
Marching cubes (:func:`skimage.measure.marching_cubes`) extracts the surface; only the
largest connected piece is kept, so the result is one closed surface.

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
    min_vertices, max_vertices : int
        A surface outside this range is meshed again at a finer or coarser grid.
    """

    resolution: int = 64
    blend: float = 1.5
    min_radius: float = 1.3
    min_vertices: int = 1500
    max_vertices: int = 16000


def mesh_primitives(primitives, config: MesherConfig = MesherConfig()):
    """Mesh the smooth union of primitives into one watertight surface of a bounded size.

    The surface is first meshed at ``config.resolution``; when it has fewer than
    ``config.min_vertices`` or more than ``config.max_vertices`` vertices, it is meshed
    again once at the resolution that should land in the middle of that range (vertex
    counts grow as the square of the resolution).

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
    mesh, prims = mesh_at_resolution(primitives, config.resolution, config)
    n = len(mesh.vertices)
    if n < config.min_vertices or n > config.max_vertices:
        target = np.sqrt(config.min_vertices * config.max_vertices)
        resolution = round(config.resolution * np.sqrt(target / n))
        mesh, prims = mesh_at_resolution(primitives, resolution, config)
    return mesh, prims


def mesh_at_resolution(primitives, resolution: int, config: MesherConfig = MesherConfig()):
    """Mesh the smooth union of primitives at a given grid resolution.

    Parameters
    ----------
    primitives : sequence of Capsule or Ellipsoid
        P primitives, in any frame.
    resolution : int
        Grid cells along the longest side of the primitives' bounding box.
    config : MesherConfig
        ``blend`` and ``min_radius`` (its ``resolution`` is not used).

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
    voxel = extent / resolution
    prims = [p.with_min_radius(config.min_radius * voxel) for p in primitives]
    boxes = np.stack([p.bounds() for p in prims])
    k = config.blend * voxel
    pad = 3 * voxel
    origin = boxes[:, 0].min(axis=0) - pad
    shape = np.ceil((boxes[:, 1].max(axis=0) + pad - origin) / voxel).astype(int) + 1
    axes = [(origin[i] + voxel * np.arange(shape[i])).astype(np.float32) for i in range(3)]

    far = np.float32(2 * extent)
    field = np.full(tuple(shape), far, dtype=np.float32)
    grow = k + 2 * voxel
    kk = np.float32(k)
    for members in _groups(prims):
        box = np.stack([boxes[members, 0].min(axis=0), boxes[members, 1].max(axis=0)])
        glo, ghi = _index_box(box, grow, origin, voxel, shape)
        d = np.full(tuple(ghi - glo), far, dtype=np.float32)
        for i in members:
            lo, hi = _index_box(boxes[i], grow, origin, voxel, shape)
            x = axes[0][lo[0] : hi[0], None, None]
            y = axes[1][None, lo[1] : hi[1], None]
            z = axes[2][None, None, lo[2] : hi[2]]
            a, b = lo - glo, hi - glo
            sub = d[a[0] : b[0], a[1] : b[1], a[2] : b[2]]
            np.minimum(sub, prims[i].sdf(x, y, z).astype(np.float32), out=sub)
        block = field[glo[0] : ghi[0], glo[1] : ghi[1], glo[2] : ghi[2]]
        h = np.maximum(kk - np.abs(block - d), 0) / kk
        block[...] = np.minimum(block, d) - kk * h * h * np.float32(0.25)
    verts, faces, _, _ = marching_cubes(field, level=0.0, spacing=(voxel, voxel, voxel))
    verts = verts.astype(np.float64) + origin
    faces = _largest_component(faces.astype(np.int64), len(verts))
    used, faces = np.unique(faces, return_inverse=True)
    mesh = trimesh.Trimesh(verts[used], faces.reshape(-1, 3), process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh, prims


def _groups(prims) -> list[list[int]]:
    """Indices of the primitives of each group, groups in order of first appearance."""
    order: dict[int, list[int]] = {}
    out = []
    for i, p in enumerate(prims):
        if p.group < 0:
            out.append([i])
        elif p.group in order:
            order[p.group].append(i)
        else:
            order[p.group] = [i]
            out.append(order[p.group])
    return out


def _index_box(box, grow, origin, voxel, shape):
    """Grid index range ``[lo, hi)`` covering ``box`` grown by ``grow``."""
    lo = np.maximum(np.floor((box[0] - grow - origin) / voxel).astype(int), 0)
    hi = np.minimum(np.ceil((box[1] + grow - origin) / voxel).astype(int) + 1, shape)
    return lo, hi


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
