"""Predicted weights against artists' weights: the real rigs (``evaluate-skin --real-rigs``).

For every rigged glTF file: load it (:func:`autoconnect_lite.io.load_character`: the
skinned mesh and the artist's deforming joints), move it into the normalized frame, let
every :class:`WeightMethod` predict weights for the artist's own skeleton, and score them
against the artist's weights with the DESIGN §7 metrics (:func:`~.metrics.skinning_metrics`:
precision, recall, avg L1, avg dist over 10 random poses). The methods are skinning
checkpoints (:func:`checkpoint_method`, through :func:`~.predict.predict_weights`, as
``rig`` and ``skin`` use them), the inverse-distance heuristic
(:func:`inverse_distance_method`), bone heat (:func:`bone_heat_method`,
:mod:`.bone_heat`) and Blender's own Automatic Weights (:func:`blender_method`, which has
Blender skin the file again: :mod:`.blender_baseline`).

Explained in lesson 05.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from tqdm.auto import tqdm

from ..io import load_character
from ..paths import REAL_RIGS
from ..scoring.registry import SKIN_KEYS, is_better
from ..scoring.reports import (
    Report,
    paired_bootstrap,
    paired_change,
    paired_values,
)
from ..skeleton import Skeleton
from .blender_baseline import blender_automatic_weights, blender_weights_of_mesh
from .bone_heat import BoneHeatConfig, bone_heat_weights
from .metrics import skinning_metrics
from .model import SkinningModel
from .predict import (
    INVERSE_DISTANCE_K,
    INVERSE_DISTANCE_POWER,
    inverse_distance_weights,
    predict_weights,
)

#: How tables and JSON name the bone heat method and Blender's Automatic Weights.
BONE_HEAT, BLENDER = "bone heat", "blender automatic weights"


@dataclass(frozen=True)
class WeightMethod:
    """A way to skin a mesh for a skeleton.

    Attributes
    ----------
    name : str
        How tables and JSON name it.
    predict : callable
        ``predict(mesh, skeleton, path) -> (V, J) weights`` for a normalized mesh (V
        vertices) and skeleton (J joints) loaded from the file ``path`` (``None`` for a
        zoo character; read again only by Blender's method); rows non-negative, summing
        to 1.
    """

    name: str
    predict: Callable[[trimesh.Trimesh, Skeleton, Path | None], np.ndarray]


def checkpoint_method(model: SkinningModel, name: str) -> WeightMethod:
    """A skinning model's weights (:func:`~.predict.predict_weights`)."""
    return WeightMethod(name, lambda mesh, skeleton, _: predict_weights(model, mesh, skeleton))


def inverse_distance_method(
    k: int = INVERSE_DISTANCE_K, power: float = INVERSE_DISTANCE_POWER
) -> WeightMethod:
    """Inverse distance to the ``k`` nearest handles (:func:`~.predict.inverse_distance_weights`)."""
    return WeightMethod(
        f"inverse distance (k={k}, power {power:g})",
        lambda mesh, skeleton, _: inverse_distance_weights(mesh.vertices, skeleton, k, power),
    )


def bone_heat_method(config: BoneHeatConfig | None = None) -> WeightMethod:
    """Bone heat on the normalized mesh (:func:`~.bone_heat.bone_heat_weights`)."""
    return WeightMethod(
        BONE_HEAT, lambda mesh, skeleton, _: bone_heat_weights(mesh, skeleton, config)
    )


def blender_method() -> WeightMethod:
    """Blender's Automatic Weights (:mod:`.blender_baseline`), in a Blender subprocess.

    For a file, Blender skins the file again (the normalized mesh passed must be the loaded
    file's, in its vertex order); without one (``path`` ``None``, a zoo character), the
    mesh and skeleton are saved to a temporary ``.glb`` first. Raises
    ``BlenderUnavailable`` without ``.venv-blender``.
    """

    def predict(mesh: trimesh.Trimesh, skeleton: Skeleton, path: Path | None) -> np.ndarray:
        if path is None:
            return blender_weights_of_mesh(mesh, skeleton)
        character = load_character(path)
        if character.n_vertices != len(mesh.vertices):
            raise ValueError(
                f"{path} has {character.n_vertices} vertices, the mesh {len(mesh.vertices)}"
            )
        return blender_automatic_weights(path, character).weights

    return WeightMethod(BLENDER, predict)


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
            weights = method.predict(artist.mesh, artist.skeleton, Path(path))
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


def real_rig_table(
    reports: Mapping[str, Report],
    rigs,
    sources: Mapping[str, str | None],
    resamples: int = 10_000,
    confidence: float = 0.95,
) -> dict:
    """The real-rig table (``evaluate-skin --real-rigs --json``) of :func:`score_real_rigs`.

    Parameters
    ----------
    reports : mapping of str to Report
        Method name -> its rows over the same rigs.
    rigs : list
        The files, as the table names them.
    sources : mapping of str to str or None
        Method name -> its checkpoint folder (``None`` for a baseline).
    resamples : int
        Bootstrap resamples of the rigs (:func:`~autoconnect_lite.scoring.reports.paired_bootstrap`).
    confidence : float

    Returns
    -------
    dict
        ``rigs``, ``resamples``, ``confidence`` and ``methods``: per method its
        ``checkpoint``, ``mean`` (the four DESIGN §7 figures), ``interval`` (per figure the
        bootstrap interval of its mean over the rigs), ``rigs`` (per rig its figures) and,
        when Blender's weights are among the reports, ``change_vs_blender``: per figure
        the paired change of the mean (``mean_change``, ``low``, ``high``), the same as a
        fraction of Blender's mean (``relative_*``) and ``rigs_better``, the rigs where
        the method does better than Blender's weights.
    """
    blender = reports.get(BLENDER)
    methods = {}
    for name, report in reports.items():
        entry: dict[str, Any] = {
            "checkpoint": sources[name],
            "mean": report.means(),
            "interval": {},
        }
        for key in SKIN_KEYS:
            values = report.column(key)
            # the bootstrap interval of a mean is that of its change from 0
            _, low, high = paired_bootstrap(
                np.zeros_like(values), values, n=resamples, confidence=confidence
            )
            entry["interval"][key] = [low, high]
        if blender is not None and name != BLENDER:
            entry["change_vs_blender"] = {}
            for key in SKIN_KEYS:
                a, b = paired_values(blender, report, key)
                change = paired_change(a, b, n=resamples, confidence=confidence, relative=True)
                change["rigs_better"] = sum(is_better(key, float(d)) for d in b - a)
                entry["change_vs_blender"][key] = change
        entry["rigs"] = {row.id: row.values for row in report.rows}
        methods[name] = entry
    return {"rigs": rigs, "resamples": resamples, "confidence": confidence, "methods": methods}


__all__ = [
    "BLENDER",
    "BONE_HEAT",
    "REAL_RIGS",
    "WeightMethod",
    "blender_method",
    "bone_heat_method",
    "checkpoint_method",
    "inverse_distance_method",
    "real_rig_table",
    "rig_id",
    "score_real_rigs",
]
