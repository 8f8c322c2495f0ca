"""Skin weights for any mesh and skeleton: a skinning model, or inverse distance.

- :func:`predict_weights`: a :class:`~.model.SkinningModel`'s weights for a normalized
  mesh and skeleton (what ``rig`` and ``skin`` write). Vertices at one position are
  welded first: glTF meshes split them on purpose along UV and normal seams (the Fox of
  ``../shared/real_rigs`` stores each of its 576 triangles with three vertices of its own,
  1,728 vertices at 290 positions), and the features need one connected surface (vertex
  normals, Laplacian smoothing). Welded vertices get one row of weights, so a seam does
  not open when the mesh bends. :func:`welded_features` is that first step on its own.
- :func:`inverse_distance_weights`: the classic heuristic the learned weights are measured
  against on the real rigs: the ``k`` Euclidean-nearest handles (DESIGN §7) of every vertex,
  weighted by distance to the power ``-power``.

Explained in lesson 05 (and lesson 06, where ``rig`` uses :func:`predict_weights`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh

from ..character import Character
from ..skeleton import Skeleton
from .features import SkinFeatures, compute_features
from .geodesic import euclidean_distances
from .model import top_k_joints
from .weld import weld

#: A function like :func:`~.geodesic.solid_distances`: ``(solid, pitch, start) -> (K, N)``.
PathLengths = Callable[[np.ndarray, float, np.ndarray], np.ndarray]
#: Handles of the inverse-distance baseline, and the power of the distance.
INVERSE_DISTANCE_K, INVERSE_DISTANCE_POWER = 6, 4.0
#: Distances below this (normalized units) count as this, so a vertex on a bone gets a
#: finite weight.
MIN_DISTANCE = 1e-9


def welded_features(
    mesh: trimesh.Trimesh,
    skeleton: Skeleton,
    resolution: int,
    heat: bool = False,
    path_lengths: PathLengths | None = None,
) -> tuple[SkinFeatures, np.ndarray]:
    """The skinning features of a normalized mesh and skeleton, on the mesh welded.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, normalized frame.
    skeleton : Skeleton
        J joints, normalized frame.
    resolution : int
        Voxel grid of the geodesic distances (:func:`~.features.compute_features`).
    heat : bool
        Also the bone-heat weights (:attr:`~.features.SkinFeatures.heat`).
    path_lengths : callable, optional
        The volumetric distance's paths inside the solid, in place of
        :func:`~.geodesic.solid_distances`.

    Returns
    -------
    features : SkinFeatures
        U <= V vertices, one per position (:func:`weld`).
    index : (V,) int64 array
        Vertex ``v`` of ``mesh`` is vertex ``index[v]`` of the features.
    """
    welded, index = weld(mesh)
    # compute_features reads only the mesh and the skeleton of a Character: the uniform
    # weights are there to make a valid Character, never to be used.
    n_j = skeleton.n_joints
    unskinned = Character(welded, skeleton, np.full((len(welded.vertices), n_j), 1.0 / n_j))
    return compute_features(unskinned, resolution, heat, path_lengths), index


def predict_weights(
    skinning_model,
    mesh: trimesh.Trimesh,
    skeleton: Skeleton,
    path_lengths: PathLengths | None = None,
) -> np.ndarray:
    """Skin weights of a normalized mesh for a normalized skeleton.

    Parameters
    ----------
    skinning_model : SkinningModel
    mesh : trimesh.Trimesh
        V vertices, normalized frame. Vertices at one position are welded for the
        prediction (:func:`weld`) and get the same weights.
    skeleton : Skeleton
        J joints, normalized frame.
    path_lengths : callable, optional
        ``path_lengths(solid, pitch, start)``, the volumetric distance's shortest paths
        inside the solid, in place of :func:`~.geodesic.solid_distances` (lesson 06 skins its
        creature with the student's).

    Returns
    -------
    (V, J) float64 array: non-negative rows summing to 1 (DESIGN §7), in ``mesh``'s
    vertex order. A model with a heat prior gets the mesh's bone heat computed too.

    Explained in lesson 06.
    """
    cfg = skinning_model.config
    features, index = welded_features(mesh, skeleton, cfg.resolution, cfg.heat_prior, path_lengths)
    weights, _ = skinning_model.predict(features)
    return np.asarray(weights, dtype=np.float64)[index]


def inverse_distance_weights(
    vertices,
    skeleton: Skeleton,
    k: int = INVERSE_DISTANCE_K,
    power: float = INVERSE_DISTANCE_POWER,
) -> np.ndarray:
    """Weights by inverse distance to each vertex's ``k`` nearest handles.

    ``w_vj ∝ max(d_vj, MIN_DISTANCE) ** -power`` over the ``k`` joints whose handles
    (DESIGN §7: the bones to a joint's children, a leaf's own point) are nearest to vertex
    ``v`` in straight line; 0 for the other joints.

    Parameters
    ----------
    vertices : (V, 3) array of float
    skeleton : Skeleton
        J joints, in the frame of ``vertices``.
    k : int
        Handles per vertex (``min(k, J)`` when the skeleton has fewer joints).
    power : float
        Exponent of the distance (> 0; larger is closer to rigid binding to the nearest).

    Returns
    -------
    (V, J) float64 array: non-negative rows summing to 1.

    Examples
    --------
    >>> sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2]], [-1, 0, 1])
    >>> w = inverse_distance_weights([[0, 0, 0.5], [1.0, 0, 0.5]], sk, k=2, power=2)
    >>> w.round(3).tolist()  # on the first bone; 1 from it and 1.118 from the second
    [[1.0, 0.0, 0.0], [0.556, 0.444, 0.0]]
    """
    if int(k) != k or k < 1:
        raise ValueError(f"k must be a whole number >= 1, got {k}")
    if not (np.isfinite(power) and power > 0):
        raise ValueError(f"power must be > 0, got {power}")
    d = euclidean_distances(vertices, skeleton)  # (V, J)
    nearest = top_k_joints(d, int(k), largest=False)  # (V, k)
    inv = np.maximum(np.take_along_axis(d, nearest, axis=1), MIN_DISTANCE) ** -float(power)
    weights = np.zeros_like(d)
    np.put_along_axis(weights, nearest, inv / inv.sum(axis=1, keepdims=True), axis=1)
    return weights
