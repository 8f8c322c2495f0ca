"""Rounds of DPO: sample from the current policy, re-pair, train again (iterated DPO, a
variant beyond the paper's single round).

One round of :func:`~autoconnect_lite.dpo.post_train.post_train` learns from candidates the
pre-trained model wrote. Once it has learned them, its own samples differ: the pairs that
would teach it more are pairs of *its* candidates. :func:`post_train_rounds` runs ``rounds``
rounds; round ``r > 1`` samples its preference data from the policy round ``r - 1`` saved
and takes that policy, frozen, as its reference (so ``beta`` ties each round to where it
started, not to the pre-trained model). Each round's checkpoint is kept in ``round_<r>/``
beside the final one.

Explained in lesson 04.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

from ..paths import shown_path
from ..runs import RUN_SUMMARY, dataclass_from_dict, write_json
from .post_train import DPOConfig, post_train
from .preferences import PreferenceConfig, PreferenceSet, cached_preference_set

#: What a preference set records beside its :class:`PreferenceConfig` (which weights sampled it).
RECORDED_KEYS = ("checkpoint_weights",)


def read_recipe(directory) -> tuple[PreferenceConfig, DPOConfig]:
    """The recipe a DPO checkpoint was trained with, read back from the files
    :func:`post_train_rounds` writes beside it (``preference_stats.json``, ``dpo_config.json``),
    so a shipped run can be rerun as it was (lesson 04's full run).

    Parameters
    ----------
    directory : path-like
        A DPO checkpoint folder.

    Returns
    -------
    (PreferenceConfig, DPOConfig)

    Raises
    ------
    FileNotFoundError
        Naming the file that is missing.
    ValueError
        For a key that is neither a field nor a recorded value (named in one line).
    """
    folder = Path(directory)
    files = [folder / "preference_stats.json", folder / "dpo_config.json"]
    for path in files:
        if not path.is_file():
            raise FileNotFoundError(f"{path} not found: {folder} is not a DPO checkpoint folder")
    prefs = json.loads(files[0].read_text())["config"]
    prefs = {k: v for k, v in prefs.items() if k not in RECORDED_KEYS}
    recipe = json.loads(files[1].read_text())
    if "betas" in recipe:
        recipe["betas"] = tuple(recipe["betas"])
    return (
        dataclass_from_dict(PreferenceConfig, prefs, "PreferenceConfig"),
        dataclass_from_dict(DPOConfig, recipe, "DPOConfig"),
    )


def post_train_rounds(
    init,
    prefs_config: PreferenceConfig,
    config: DPOConfig,
    out,
    rounds: int = 1,
    val_every: int = 100,
    val_count: int = 16,
    progress: bool = True,
    device="cpu",
    first: tuple[PreferenceSet, list[Path]] | None = None,
) -> dict:
    """``rounds`` rounds of sampling, pairing and DPO from the checkpoint ``init``.

    Parameters
    ----------
    init : path-like
        The pre-trained checkpoint folder (round 1's sampler and reference).
    prefs_config : PreferenceConfig
        How every round's preference data is sampled and paired (each round samples new
        candidates from its own starting policy, with the same seeds).
    config : DPOConfig
        Every round's recipe (its step count is per round).
    out : path-like
        The final checkpoint folder; round ``r`` is also kept in ``out/round_<r>``.
    rounds : int
        1 is plain :func:`~autoconnect_lite.dpo.post_train.post_train`.
    val_every, val_count : int
        Steps between validations inside each round, and the validation characters.
    progress : bool
    device : str or torch.device
    first : (PreferenceSet, Path), optional
        Round 1's preference data and its cache files, when the caller already has them
        (:func:`~autoconnect_lite.dpo.preferences.cached_preference_set` of ``init`` and
        ``prefs_config``); read from the cache otherwise.

    Returns
    -------
    dict: the last round's summary, with ``rounds`` (every round's summary and the
    statistics of its preference data) added; also ``out/summary.json``.
    """
    if rounds < 1:
        raise ValueError(f"rounds must be >= 1, got {rounds}")
    out = Path(out)
    start, history = Path(init), []
    for r in range(1, rounds + 1):
        if r == 1 and first is not None:
            prefs, caches = first
        else:
            prefs, caches = cached_preference_set(
                start, prefs_config, progress=progress, device=device
            )
        folder = out if rounds == 1 else out / f"round_{r}"
        summary = post_train(
            start,
            prefs,
            config,
            folder,
            val_every=val_every,
            val_count=val_count,
            progress=progress,
            device=device,
        )
        write_json(folder / "preference_stats.json", {**prefs.stats(), "config": prefs.config})
        history.append(
            {
                "round": r,
                "init": shown_path(start),
                "preferences": [p.name for p in caches],
                **summary,
            }
        )
        start = folder
    if rounds > 1:  # the last round is the result
        for item in start.iterdir():
            shutil.copy2(item, out / item.name)
    summary = {
        **history[-1],
        "rounds": history,
        "preference_config": dataclasses.asdict(prefs_config),
    }
    write_json(out / RUN_SUMMARY, summary)
    return summary
