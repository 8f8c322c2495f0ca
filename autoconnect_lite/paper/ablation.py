"""Ablations: several RigFormer checkpoints on the same test characters, compared with
paired bootstrap intervals: the paper's DPO ablation (Table 4, ``tab:ab dpo``) in miniature,
or any other pair of rigging models.

Explained in lessons 04 and 07.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..pretrain.sample import SamplingOptions
from ..scoring.registry import RIG_CHANGE_KEYS, SKIN_CHANGE_KEYS
from ..scoring.reports import paired_change
from ..zoo import TEST_SEED_START
from .tables import CANDIDATE_SAMPLING, evaluate_rig_checkpoints, evaluate_skinning_checkpoints


def compare_checkpoints(
    checkpoints,
    seed_start: int = TEST_SEED_START,
    count: int = 256,
    resamples: int = 10_000,
    progress: bool = True,
    device="cpu",
    shape: str = "base",
    pose: str = "rest",
    families=None,
    refine=("none",),
    candidates: int = 1,
    sampling: SamplingOptions | None = None,
    chooser: str | Sequence[str] = "likelihood",
) -> dict:
    """Summaries of each checkpoint and the paired bootstrap of each change vs the first.

    Each checkpoint decodes the same zoo characters (greedy; grammar-constrained when it
    writes Auto-Connect tokens) with :func:`~autoconnect_lite.pretrain.sample.evaluate_on_zoo`.

    Parameters
    ----------
    checkpoints : list of path-like
        Checkpoint folders with distinct names; the first is the baseline.
    seed_start, count : int
        The characters (default: 256 from the test split).
    resamples : int
        Bootstrap resamples.
    progress : bool
    device : str or torch.device
        Where the models run.
    shape, pose : str
        Zoo knobs of the characters (``pose="contact"``: the pose-shift test of lesson 07).
    families : sequence of str, optional
        Zoo families that take turns (default all; one alone tests a held-out family).
    refine : sequence of str
        Joint refinements each checkpoint is scored under (:func:`~.tables.evaluate_rig_checkpoints`);
        the baseline is the first checkpoint under the first refinement.
    candidates, sampling
        How each checkpoint decodes (:func:`~.tables.evaluate_rig_checkpoints`; default
        greedy).
    chooser : str or sequence of str
        How one of several candidates is kept: one chooser for every checkpoint, or one per
        checkpoint; a checkpoint chosen by ``implicit_reward`` is labelled ``NAME+implicit``
        and by ``medial`` ``NAME+medial``, so one folder may appear once per chooser.

    Returns
    -------
    dict with ``characters`` (count, seed_start, shape, pose, families, refine), ``summaries`` (name -> mean metrics) and
    ``changes`` (name -> key -> {"mean_change", "low", "high"}, 95 % intervals).
    """
    choosers = [chooser] * len(checkpoints) if isinstance(chooser, str) else list(chooser)
    if len(choosers) != len(checkpoints):
        raise ValueError(
            f"give one chooser, or one per checkpoint: {len(choosers)} for {len(checkpoints)}"
        )
    labels = [
        Path(p).name + {"implicit_reward": "+implicit", "medial": "+medial"}.get(c, "")
        for p, c in zip(checkpoints, choosers, strict=True)
    ]
    named = dict(zip(labels, checkpoints, strict=True))
    if len(named) < len(checkpoints):
        raise ValueError(
            f"two checkpoints share a folder name among {labels}; give folders distinct names"
        )
    knobs = {
        "shape": shape,
        "pose": pose,
        "families": None if families is None else tuple(families),
    }
    results = evaluate_rig_checkpoints(
        named,
        count,
        seed_start,
        progress,
        device,
        knobs,
        refine,
        test_only=False,
        candidates=candidates,
        sampling=sampling,
        chooser=dict(zip(labels, choosers, strict=True)),
    )
    reports = {name: r.report for name, r in results.items()}
    summaries = {name: r.summary for name, r in results.items()}
    base = next(iter(results))
    changes = {}
    for name, report in reports.items():
        if name == base:
            continue
        changes[name] = {}
        for key in RIG_CHANGE_KEYS:
            changes[name][key] = paired_change(reports[base], report, n=resamples, key=key)
    return {
        "characters": {
            "seed_start": seed_start,
            "count": count,
            **knobs,
            "families": None if families is None else list(families),
            "refine": list(refine),
            "candidates": candidates,
            "chooser": choosers if candidates > 1 else "greedy",
            **(
                {"temperature": (sampling or CANDIDATE_SAMPLING).temperature}
                if candidates > 1
                else {}
            ),
        },
        "baseline": base,
        "summaries": summaries,
        "changes": changes,
    }


def compare_skinning(
    checkpoints,
    seed_start: int = TEST_SEED_START,
    count: int = 64,
    pose: str = "rest",
    detail: str = "base",
    resamples: int = 10_000,
    progress: bool = True,
    device="cpu",
) -> dict:
    """Skinning checkpoints on the same zoo characters, each change against the first with
    a paired bootstrap interval (the paper's Table 2 comparison in miniature).

    Parameters
    ----------
    checkpoints : list of path-like
        Skinning checkpoint folders with distinct names; the first is the baseline.
    seed_start, count : int
        The characters (default: 64 from the test split).
    pose, detail : str
        Their zoo setting (``contact`` + ``dense`` is the hard split).
    resamples : int
    progress : bool
    device : str or torch.device

    Returns
    -------
    dict with ``characters``, ``baseline``, ``summaries`` (name -> :func:`evaluate_zoo`
    means) and ``changes`` (name -> key -> ``mean_change``, ``low``, ``high``, and
    ``relative_change``, ``relative_low``, ``relative_high``: the change of the mean as a
    fraction of the baseline's, 95 % intervals).
    """

    named = {Path(path).name: path for path in checkpoints}
    if len(named) < len(checkpoints) or len(named) < 2:
        raise ValueError(
            f"compare at least two skinning checkpoints with distinct folder names, got "
            f"{[Path(p).name for p in checkpoints]}"
        )
    results = evaluate_skinning_checkpoints(
        named, count, seed_start, progress, device, pose, detail, test_only=False
    )
    summaries = {name: r.summary for name, r in results.items()}
    values = {name: {row.id: row.metrics for row in r.rows} for name, r in results.items()}
    base = Path(checkpoints[0]).name
    ids = list(values[base])
    changes = {}
    for name in named:
        if name == base:
            continue
        changes[name] = {}
        for key in SKIN_CHANGE_KEYS:
            a = [values[base][i][key] for i in ids]
            b = [values[name][i][key] for i in ids]
            changes[name][key] = paired_change(a, b, n=resamples, relative=True)
    return {
        "characters": {"seed_start": seed_start, "count": count, "pose": pose, "detail": detail},
        "baseline": base,
        "summaries": summaries,
        "changes": changes,
    }
