"""Scoring a skinning model on zoo characters (the ``evaluate-skin`` command).

For each character: compute its features, predict its weights with the model's own
selection rule, and score them with :func:`~.metrics.skinning_metrics` (DESIGN §7) plus
:func:`binding_error`. A character counts as **near contact** when at least
``NEAR_CONTACT_SHARE`` of its vertices have a Euclidean-nearest handle that does not
influence them (``autoconnect_lite.zoo.near_contact_share``); the means over those alone
are reported with the prefix ``near_contact_``.

Explained in lesson 05.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from .. import zoo
from ..character import INFLUENCE_THRESHOLD, Character
from ..scoring.registry import SKIN_CHANGE_KEYS, SKIN_TABLE_KEYS
from ..scoring.reports import Report
from ..zoo import TEST_SEED_START, make_character
from ..zoo.knobs import knob_suffix
from .features import check_end_joints, compute_features, end_joints_suffix, with_end_joints
from .metrics import skinning_metrics
from .model import SkinningModel

#: Share of near-contact vertices from which a character counts as a near-contact one.
NEAR_CONTACT_SHARE = 0.02


def binding_error(selected: np.ndarray, gt: np.ndarray) -> float:
    """Share of ground-truth influences (weight >= 0.05) that the selection left out.

    Pooled over the (vertex, joint) entries of one mesh.

    Parameters
    ----------
    selected : (V, k) int array
        Joints selected for each vertex.
    gt : (V, J) array
        Ground-truth weights.

    Returns
    -------
    float
        0 when every influencing joint of every vertex was selected.
    """
    inf = np.asarray(gt) >= INFLUENCE_THRESHOLD
    total = int(inf.sum())
    if total == 0:
        return 0.0
    chosen = np.zeros_like(inf)
    np.put_along_axis(chosen, np.asarray(selected), True, axis=1)
    return float((inf & ~chosen).sum() / total)


@dataclass(frozen=True)
class SkinRow:
    """One character's figures: ``id`` (``family/seed``), ``metrics`` (SKIN_TABLE_KEYS), and
    ``near_contact_share``."""

    id: str
    metrics: dict
    near_contact_share: float

    @property
    def near_contact(self) -> bool:
        return self.near_contact_share >= NEAR_CONTACT_SHARE


def score_character(
    model: SkinningModel,
    character: Character,
    n_poses: int = 10,
    seed: int = 0,
    char_id: str = "",
    features=None,
) -> tuple[SkinRow, np.ndarray]:
    """Predict a character's weights and score them.

    ``features`` (the character's :func:`compute_features` at the model's resolution) may
    be passed when already computed, e.g. to score several models on one character.

    Returns
    -------
    row : SkinRow
    weights : (V, J) float64 predicted weights
    """
    if features is None:
        features = compute_features(character, model.config.resolution, model.config.heat_prior)
    f = features
    pred, sel = model.predict(f)
    m = skinning_metrics(
        pred, character.weights, character.vertices, character.skeleton, n_poses=n_poses, seed=seed
    ).as_dict()
    m["binding_error"] = binding_error(sel, character.weights)
    return SkinRow(char_id, m, float(zoo.near_contact_share(character))), pred


def evaluate_zoo_weights(
    predict,
    seed_start: int = TEST_SEED_START,
    count: int = 32,
    families=None,
    progress: bool = True,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
    end_joints: str = "keep",
) -> tuple[dict[str, float], list[SkinRow]]:
    """:func:`evaluate_zoo` of a weight function that is no model (a baseline).

    Parameters
    ----------
    predict : callable
        ``predict(mesh, skeleton) -> (V, J)`` weights of a normalized zoo character.
    seed_start, count, families, progress, pose, detail, shape, end_joints
        As in :func:`evaluate_zoo` (the same characters, the same row ids).

    Returns
    -------
    summary, rows
        As :func:`evaluate_zoo`; ``binding_error`` is NaN (no selection to bind).
    """
    check_end_joints(end_joints)
    knobs = knob_suffix(pose, detail, shape) + end_joints_suffix(end_joints)
    specs = zoo_test_characters(seed_start, count, families)
    rows, seconds = [], 0.0
    for fam, seed in tqdm(specs, desc="baseline" + knobs.replace("_", " "), disable=not progress):
        character = with_end_joints(make_character(fam, seed, pose, detail, shape), end_joints)
        t0 = time.perf_counter()
        weights = predict(character.mesh, character.skeleton)
        m = skinning_metrics(
            weights, character.weights, character.vertices, character.skeleton
        ).as_dict()
        seconds += time.perf_counter() - t0
        m["binding_error"] = float("nan")
        char_id = f"{fam}/{seed}" + knobs.replace("_", "/")
        rows.append(SkinRow(char_id, m, float(zoo.near_contact_share(character))))
    summary = skin_summary(rows)
    summary["seconds_per_character"] = seconds / len(specs)
    return summary, rows


#: The figures a baseline is compared on (it has no selection, so no binding error).
BASELINE_CHANGE_KEYS = tuple(k for k in SKIN_CHANGE_KEYS if k != "binding_error")


def compare_to_baselines(
    name: str,
    model: SkinningModel,
    baselines,
    seed_start: int = TEST_SEED_START,
    count: int = 64,
    pose: str = "rest",
    detail: str = "base",
    resamples: int = 10_000,
    progress: bool = True,
) -> dict:
    """Baselines against a checkpoint on the same zoo characters, paired.

    Parameters
    ----------
    name : str
        The checkpoint's label.
    model : SkinningModel
    baselines : mapping of str to callable
        Label -> ``predict(mesh, skeleton) -> (V, J)`` weights (:func:`evaluate_zoo_weights`).
    seed_start, count, pose, detail
        The characters, as in :func:`evaluate_zoo`.
    resamples : int
        Bootstrap resamples of the characters.
    progress : bool

    Returns
    -------
    dict with ``baseline`` (``name``), ``summaries`` (label -> :func:`evaluate_zoo` means)
    and ``changes`` (baseline label -> key of ``BASELINE_CHANGE_KEYS`` -> ``mean_change``,
    ``low``, ``high``, ``relative_change``, ``relative_low``, ``relative_high``: the change
    of the baseline's mean from the checkpoint's, 95 % paired intervals).
    """
    from ..scoring.reports import paired_change

    summary, rows = evaluate_zoo(
        model, seed_start, count, pose=pose, detail=detail, progress=progress
    )
    summaries = {name: summary}
    changes: dict[str, dict[str, dict[str, float]]] = {}
    for label, predict in baselines.items():
        summaries[label], other = evaluate_zoo_weights(
            predict, seed_start, count, pose=pose, detail=detail, progress=progress
        )
        changes[label] = {}
        for key in BASELINE_CHANGE_KEYS:
            a = [r.metrics[key] for r in rows]
            b = [r.metrics[key] for r in other]
            changes[label][key] = paired_change(a, b, n=resamples, relative=True)
    return {"baseline": name, "summaries": summaries, "changes": changes}


def zoo_test_characters(seed_start: int, count: int, families=None) -> list[tuple[str, int]]:
    """(family, seed) pairs: character ``i`` is ``FAMILIES[i % n]`` with seed ``seed_start + i``."""
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    if seed_start < 0:
        raise ValueError(f"zoo seeds are non-negative, got {seed_start}")
    return zoo.character_specs(count, seed_start, families or None)


def reports(rows: list[SkinRow]) -> tuple[Report, Report]:
    """The :class:`~autoconnect_lite.scoring.reports.Report` of all rows and of the near-contact
    rows alone."""
    everything, near = Report("skinning"), Report("skinning, near-contact characters")
    for r in rows:
        everything.add(r.id, r.metrics)
        if r.near_contact:
            near.add(r.id, r.metrics)
    return everything, near


def skin_summary(rows: list[SkinRow]) -> dict[str, float]:
    """Flat means: SKIN_TABLE_KEYS over all rows, ``near_contact_<key>`` over the near-contact
    rows (NaN when there are none), ``count`` and ``near_contact_count``."""
    everything, near = reports(rows)
    means = everything.means()
    out = {k: float(means[k]) for k in SKIN_TABLE_KEYS if k in means}
    out["count"] = len(everything)
    near_means = near.means() if len(near) else {}
    for k in SKIN_TABLE_KEYS:
        out[f"near_contact_{k}"] = near_means.get(k, float("nan"))
    out["near_contact_count"] = len(near)
    return out


def evaluate_zoo(
    model: SkinningModel,
    seed_start: int = TEST_SEED_START,
    count: int = 32,
    families=None,
    progress: bool = True,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
    end_joints: str = "keep",
) -> tuple[dict[str, float], list[SkinRow]]:
    """Mean skinning figures of a model over zoo characters.

    Parameters
    ----------
    model : SkinningModel
    seed_start, count : int
        Characters ``zoo_test_characters(seed_start, count)``; the test split starts at
        1,000,000.
    families : sequence of str, optional
    progress : bool
    pose, detail, shape : str
        The characters' knobs (``make_character(family, seed, pose, detail, shape)``); rows
        of other than the defaults are named ``family/seed`` plus
        :func:`~autoconnect_lite.zoo.knobs.knob_suffix` with ``/`` for ``_``.
    end_joints : str
        ``keep``, or ``drop``: each character skinned without its end joints, as artists
        export rigs (:meth:`~autoconnect_lite.character.Character.without_end_joints`; rows
        named with ``/noends``).

    Returns
    -------
    summary : dict
        :func:`skin_summary` plus ``seconds_per_character``.
    rows : list of SkinRow
    """
    return evaluate_zoo_models(
        {"model": model}, seed_start, count, families, progress, pose, detail, shape, end_joints
    )["model"]


def evaluate_zoo_models(
    models,
    seed_start: int = TEST_SEED_START,
    count: int = 32,
    families=None,
    progress: bool = True,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
    end_joints: str = "keep",
) -> dict[str, tuple[dict[str, float], list[SkinRow]]]:
    """:func:`evaluate_zoo` of several models on the same characters, each character's
    features computed once per resolution and shared by the models.

    Parameters
    ----------
    models : mapping of str to SkinningModel
    seed_start, count, families, progress, pose, detail, shape, end_joints
        As in :func:`evaluate_zoo`.

    Returns
    -------
    dict of label to (summary, rows), in the order of ``models``; ``seconds_per_character``
    counts each model's prediction and scoring plus the shared feature time.
    """
    rows: dict[str, list[SkinRow]] = {label: [] for label in models}
    seconds = dict.fromkeys(models, 0.0)
    check_end_joints(end_joints)
    knobs = knob_suffix(pose, detail, shape) + end_joints_suffix(end_joints)
    specs = zoo_test_characters(seed_start, count, families)
    for fam, seed in tqdm(
        specs, desc=f"evaluate-skin{knobs.replace('_', ' ')}", disable=not progress
    ):
        character = with_end_joints(make_character(fam, seed, pose, detail, shape), end_joints)
        char_id = f"{fam}/{seed}" + knobs.replace("_", "/")
        features = {}
        for label, model in models.items():
            t0 = time.perf_counter()
            res = model.config.resolution
            if res not in features:
                heat = any(m.config.heat_prior for m in models.values())
                features[res] = compute_features(character, res, heat)
            row, _ = score_character(model, character, char_id=char_id, features=features[res])
            rows[label].append(row)
            seconds[label] += time.perf_counter() - t0
    out = {}
    for label in models:
        summary = skin_summary(rows[label])
        summary["seconds_per_character"] = seconds[label] / len(specs)
        out[label] = (summary, rows[label])
    return out
