"""Predicted weights against artists' weights: the real rigs (``evaluate-skin --real-rigs``).

For every rigged glTF file: load it (:func:`autoconnect_lite.io.load_character`: the
skinned mesh and the artist's deforming joints), move it into the normalized frame, let
every :class:`WeightMethod` predict weights for the artist's own skeleton, and score them
against the artist's weights with the DESIGN §7 metrics (:func:`~.metrics.skinning_metrics`:
precision, recall, avg L1, avg dist over 10 random poses). The methods are skinning
checkpoints (:func:`checkpoint_method`, through :func:`~.predict.predict_weights`, as
``rig`` and ``skin`` use them) and the inverse-distance heuristic
(:func:`inverse_distance_method`).

Explained in lesson 05.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from tqdm.auto import tqdm

from ..io import load_character
from ..scoring.reports import Report
from ..skeleton import Skeleton
from .metrics import skinning_metrics
from .model import SkinningModel
from .predict import (
    INVERSE_DISTANCE_K,
    INVERSE_DISTANCE_POWER,
    inverse_distance_weights,
    predict_weights,
)

#: The real rigs of ``shared/real_rigs`` that are scored, relative to that folder.
#: ``SimpleSkin.gltf`` (10 vertices, 2 joints, the glTF tutorial's strip) is left out.
REAL_RIGS = (
    "CesiumMan.glb",
    "RiggedFigure/RiggedFigure.gltf",
    "Fox.glb",
    "KayKit_Knight.glb",
    "RiggedSimple.glb",
)


@dataclass(frozen=True)
class WeightMethod:
    """A way to skin a mesh for a skeleton.

    Attributes
    ----------
    name : str
        How tables and JSON name it.
    predict : callable
        ``predict(mesh, skeleton) -> (V, J) weights`` for a normalized mesh (V vertices)
        and skeleton (J joints); rows non-negative, summing to 1.
    """

    name: str
    predict: Callable[[trimesh.Trimesh, Skeleton], np.ndarray]


def checkpoint_method(model: SkinningModel, name: str) -> WeightMethod:
    """A skinning model's weights (:func:`~.predict.predict_weights`)."""
    return WeightMethod(name, lambda mesh, skeleton: predict_weights(model, mesh, skeleton))


def inverse_distance_method(
    k: int = INVERSE_DISTANCE_K, power: float = INVERSE_DISTANCE_POWER
) -> WeightMethod:
    """Inverse distance to the ``k`` nearest handles (:func:`~.predict.inverse_distance_weights`)."""
    return WeightMethod(
        f"inverse distance (k={k}, power {power:g})",
        lambda mesh, skeleton: inverse_distance_weights(mesh.vertices, skeleton, k, power),
    )


def rig_id(path: Path) -> str:
    """A rig's name in tables: the file's stem (``KayKit_Knight``)."""
    return Path(path).stem


def score_real_rigs(
    paths: Sequence[Path],
    methods: Sequence[WeightMethod],
    n_poses: int = 10,
    seed: int = 0,
    progress: bool = True,
) -> dict[str, Report]:
    """Score each method's weights against the artists' weights of rigged glTF files.

    Parameters
    ----------
    paths : sequence of Path
        Skinned ``.glb``/``.gltf`` files (their weights are the reference).
    methods : sequence of WeightMethod
        Distinct names.
    n_poses, seed : int
        The random poses of ``avg_dist`` (the same for every method on one rig).
    progress : bool

    Returns
    -------
    dict of str to Report
        Method name -> a report with one row per file (id :func:`rig_id`) holding
        ``precision``, ``recall``, ``avg_l1`` and ``avg_dist``, in normalized units.

    Raises
    ------
    CharacterFileError
        For a file that cannot be loaded as a skinned character.
    ValueError
        Without files or methods, or for repeated method names or rig ids.
    """
    if not paths:
        raise ValueError("no rigged files to score")
    if not methods:
        raise ValueError("no weight methods to score")
    names = [m.name for m in methods]
    if len(set(names)) != len(names):
        raise ValueError(f"weight methods need distinct names, got {names}")
    reports = {m.name: Report(f"skinning vs the artists' weights: {m.name}") for m in methods}
    for path in tqdm(list(paths), desc="real rigs", disable=not progress):
        artist, _ = load_character(path).normalized()
        for method in methods:
            weights = method.predict(artist.mesh, artist.skeleton)
            metrics = skinning_metrics(
                weights,
                artist.weights,
                artist.vertices,
                artist.skeleton,
                n_poses=n_poses,
                seed=seed,
            )
            reports[method.name].add(rig_id(path), metrics.as_dict())
    return reports


__all__ = [
    "REAL_RIGS",
    "WeightMethod",
    "checkpoint_method",
    "inverse_distance_method",
    "rig_id",
    "score_real_rigs",
]
