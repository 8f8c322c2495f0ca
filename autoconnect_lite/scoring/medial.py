"""Points near a mesh's medial axis, and how closely a skeleton's bones follow them.

An artist's bones run down the middle of each limb. The middle is read from the surface
alone: from each of ``n`` area-uniform surface samples ``p_i`` with outward normal ``n_i`` a
ray goes inwards, and the midpoint between ``p_i`` and the first surface it meets,

    m_i = (p_i + q_i) / 2,    q_i = the first hit of the ray p_i - t n_i, t > 0,

lies near the medial axis (on it, for a tube). Rays that meet nothing (an open surface seen
from its back) give no point. A skeleton follows the middle when its bone samples ``S``
(:func:`autoconnect_lite.scoring.metrics.bone_samples`) and the medial points ``M`` are close
both ways,

    medial_distance = 1/2 [ mean_{s in S} min_{m in M} |s - m| + mean_{m in M} min_{s in S} |m - s| ],

the first term large for a bone that cuts a corner or leaves the body, the second for a limb
with no bone in it. ``rig --chooser medial`` keeps the candidate for which it is smallest
(:func:`autoconnect_lite.pretrain.sample.choose_candidate`). It is not ``rig``'s default:
measured against the likelihood in ``data_samples/checkpoints/rigformer/README.md``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..skeleton import Skeleton
from .metrics import bone_samples
from .surface import sample_surface

#: Surface samples whose inward rays give the medial points.
MEDIAL_SAMPLES = 3000
#: How far inside the surface a ray starts, so that it does not meet its own face (in the
#: mesh's units: a ten-thousandth of the normalized frame, where ``rig`` reads the points).
RAY_START = 1e-4


def medial_points(mesh, samples: int = MEDIAL_SAMPLES, seed: int = 0) -> np.ndarray:
    """Points near the medial axis of a mesh: midpoints of inward rays from surface samples.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The surface (any frame; the points are in it).
    samples : int
        Area-uniform surface samples, one ray each.
    seed : int
        Seeds the samples, so the points are repeatable.

    Returns
    -------
    (M, 3) float64 array
        One point per ray that met the surface again (M <= samples).

    Raises
    ------
    ValueError
        When no ray meets the surface again: the mesh encloses nothing (a single sheet).
    """
    if int(samples) != samples or samples < 1:
        raise ValueError(f"samples must be a whole number >= 1, got {samples}")
    points, normals, _ = sample_surface(mesh, int(samples), np.random.default_rng(seed))
    origins = points - RAY_START * normals
    hits, ray, _ = mesh.ray.intersects_location(origins, -normals, multiple_hits=False)
    if len(ray) == 0:
        raise ValueError(
            "no inward ray from the surface meets it again: the mesh encloses no volume to "
            "read a medial axis from"
        )
    return (origins[ray] + np.asarray(hits, dtype=np.float64)) / 2.0


def medial_distance(skeleton: Skeleton, medial: np.ndarray) -> float:
    """Symmetric mean distance between a skeleton's bone samples and medial points.

    Parameters
    ----------
    skeleton : Skeleton
        J joints, in the frame of ``medial``.
    medial : (M, 3) float array
        :func:`medial_points` of the mesh.

    Returns
    -------
    float
        ``1/2 [one_way(S, M) + one_way(M, S)]`` in the units of the frame (0 when every bone
        sample is a medial point and every medial point a bone sample).
    """
    medial = np.asarray(medial, dtype=np.float64)
    if medial.ndim != 2 or medial.shape[1] != 3 or len(medial) == 0:
        raise ValueError(f"medial points must be (M, 3) with M >= 1, got {medial.shape}")
    bones = bone_samples(skeleton)
    to_medial = np.asarray(cKDTree(medial).query(bones)[0]).mean()
    to_bones = np.asarray(cKDTree(bones).query(medial)[0]).mean()
    return float(0.5 * (to_medial + to_bones))
