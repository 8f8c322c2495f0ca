"""The paper's Tables 1-4 in miniature: the shipped checkpoints on zoo test characters,
side by side with the paper's own figures.

Each comparison is a :class:`ComparisonTable`: one row per (method, source), where the
source is ``live`` (computed now, on the first ``count`` test characters), ``shipped`` (the
evaluation JSON stored beside a checkpoint, a larger test set) or the paper (typed in from
the .tex, :data:`PAPER_TABLES`). Every figure comes from the library's own evaluation
(:func:`autoconnect_lite.pretrain.sample.evaluate_refinements_on_zoo`,
:func:`autoconnect_lite.skinning.evaluation.evaluate_zoo`,
:func:`autoconnect_lite.tokenizer.baselines.sequence_lengths`); this module only gathers
them. Values are in normalized units (fractions, not percent), as in
:class:`autoconnect_lite.scoring.reports.Report`; tables print percent where the paper does.

The paper's tables (numbered as LaTeX numbers the .tex source; labels in brackets):

- Table 1 [tab:skel quant comp]: rigging, Articulation-XL2.0 and ModelsResource;
- Table 2 [tab:skin quant comp]: skinning with and without the geodesic-aware bone
  probability module (Articulation-XL2.0); appendix Table 5 [tab:ap skin quant comp]: the
  same on ModelsResource;
- Table 3 [tab:ab tokenize strategy]: average tokens per skeleton;
- Table 4 [tab:ab dpo]: with and without DPO (Articulation-XL2.0); appendix Table 6
  [tab:ap ab dpo]: the same on ModelsResource.

The paper's absolute numbers come from models trained for days on tens of thousands of
artist rigs; the course's come from minutes of CPU training on the procedural zoo. Compare
directions and ratios, not absolute values.

Explained in lesson 07.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..model import dpo_reference, load_checkpoint
from ..model.rigformer import DecoderInput
from ..paths import checkpoint_dir
from ..pretrain.sample import CHOOSERS, SamplingOptions, evaluate_refinements_on_zoo
from ..runs import read_json
from ..scoring.registry import (
    LOWER_IS_BETTER,
    PERCENT_KEYS,
    RIG_TABLE_KEYS,
    SKIN_TABLE_KEYS,
    TOKEN_TABLE_KEYS,
    format_value,
    metric_label,
)
from ..scoring.reports import (
    PairedChange,
    Report,
    paired_change,
    paired_values,
)
from ..skinning import load_skinning_model
from ..skinning.evaluation import evaluate_zoo_models
from ..tokenizer.baselines import PAPER_TABLE3, length_table, sequence_lengths
from ..zoo import TEST_SEED_START, character_specs, make_character

# ---------------------------------------------------------------------- the paper's figures


@dataclass(frozen=True)
class PaperTable:
    """One table of the paper, typed in from ``shared/paper/auto_connect_neurips2025.tex``.

    Attributes
    ----------
    number : str
        As LaTeX numbers it (``"Table 1"``).
    label : str
        Its ``\\label`` in the .tex.
    dataset : str
        ``"Art-XL2.0"`` (Articulation-XL2.0) or ``"MR"`` (ModelsResource).
    rows : mapping of str to mapping of str to float
        Method (the paper's name) to metric (the keys of :mod:`autoconnect_lite.scoring.reports`)
        to value, normalized units: the paper's percentages divided by 100.
    """

    number: str
    label: str
    dataset: str
    rows: Mapping[str, Mapping[str, float]]

    @property
    def citation(self) -> str:
        """``"paper Table 1, Art-XL2.0"`` (the source column of a comparison)."""
        return f"paper {self.number}, {self.dataset}"


_RIG = ("cd_j2j", "cd_j2b", "cd_b2b", "iou", "precision", "recall")  # Tables 1, 4, 6
_SKIN = ("precision", "recall", "avg_l1", "avg_dist")  # Tables 2, 5


def _percent(keys: Sequence[str], *values: float) -> dict[str, float]:
    """A paper row as printed (percent for the keys of ``PERCENT_KEYS``) in normalized units."""
    return {k: (v / 100 if k in PERCENT_KEYS else v) for k, v in zip(keys, values, strict=True)}


#: The paper's figures; key -> :class:`PaperTable`.
PAPER_TABLES: dict[str, PaperTable] = {
    "rigging": PaperTable(
        "Table 1",
        "tab:skel quant comp",
        "Art-XL2.0",
        {
            "RigNet": _percent(_RIG, 7.587, 6.347, 6.366, 21.055, 21.015, 33.135),
            "Magic-hier": _percent(_RIG, 3.435, 2.757, 2.393, 76.364, 78.121, 77.567),
            "UniRig": _percent(_RIG, 3.232, 2.540, 2.124, 75.571, 77.334, 77.323),
            "Magic-spatial": _percent(_RIG, 3.041, 2.479, 2.099, 78.675, 80.026, 80.085),
            "Ours": _percent(_RIG, 2.572, 2.030, 1.683, 82.806, 85.254, 82.918),
        },
    ),
    "rigging_mr": PaperTable(
        "Table 1",
        "tab:skel quant comp",
        "MR",
        {
            "RigNet": _percent(_RIG, 6.375, 5.115, 5.245, 31.034, 24.034, 50.002),
            "Magic-hier*": _percent(_RIG, 4.119, 3.155, 2.780, 63.382, 57.889, 73.680),
            "UniRig*": _percent(_RIG, 3.797, 2.888, 2.437, 62.832, 56.230, 76.419),
            "Magic-spatial*": _percent(_RIG, 3.920, 3.138, 2.712, 63.831, 57.735, 75.667),
            "Ours*": _percent(_RIG, 3.735, 2.816, 2.362, 66.488, 62.655, 75.059),
            "Ours": _percent(_RIG, 3.203, 2.436, 2.046, 73.108, 73.965, 76.795),
        },
    ),
    "skinning": PaperTable(
        "Table 2",
        "tab:skin quant comp",
        "Art-XL2.0",
        {
            "RigNet": _percent(_SKIN, 87.47, 56.04, 0.52, 0.0090),
            "RigNet*": _percent(_SKIN, 87.67, 59.98, 0.44, 0.0079),
            "NeuroSkinning": _percent(_SKIN, 87.05, 55.51, 0.52, 0.0089),
            "NeuroSkinning*": _percent(_SKIN, 88.00, 61.31, 0.45, 0.0080),
            "HeterSkinNet": _percent(_SKIN, 88.16, 60.18, 0.43, 0.0079),
            "HeterSkinNet*": _percent(_SKIN, 89.38, 61.13, 0.42, 0.0075),
        },
    ),
    "skinning_mr": PaperTable(
        "Table 5",
        "tab:ap skin quant comp",
        "MR",
        {
            "RigNet": _percent(_SKIN, 86.03, 79.03, 0.36, 0.0058),
            "RigNet*": _percent(_SKIN, 87.85, 80.11, 0.33, 0.0049),
            "NeuroSkinning": _percent(_SKIN, 86.24, 78.31, 0.36, 0.0057),
            "NeuroSkinning*": _percent(_SKIN, 88.03, 79.27, 0.33, 0.0049),
            "HeterSkinNet": _percent(_SKIN, 87.31, 78.99, 0.34, 0.0052),
            "HeterSkinNet*": _percent(_SKIN, 89.09, 79.45, 0.28, 0.0045),
        },
    ),
    "tokens": PaperTable(
        "Table 3",
        "tab:ab tokenize strategy",
        "Art-XL2.0",
        {
            "MagicArticulate": {"mean_tokens": PAPER_TABLE3["MagicArticulate"]},
            "UniRig": {"mean_tokens": PAPER_TABLE3["UniRig"]},
            "Ours": {"mean_tokens": PAPER_TABLE3["Auto-Connect"]},
        },
    ),
    "dpo": PaperTable(
        "Table 4",
        "tab:ab dpo",
        "Art-XL2.0",
        {
            "w/o DPO": _percent(_RIG, 2.695, 2.109, 1.750, 82.183, 84.234, 82.734),
            "Ours": _percent(_RIG, 2.572, 2.030, 1.683, 82.806, 85.254, 82.918),
        },
    ),
    "dpo_mr": PaperTable(
        "Table 6",
        "tab:ap ab dpo",
        "MR",
        {
            "w/o DPO": _percent(_RIG, 3.426, 2.576, 2.164, 72.213, 73.700, 72.822),
            "Ours": _percent(_RIG, 3.203, 2.436, 2.046, 73.108, 73.965, 76.795),
        },
    ),
}

# ---------------------------------------------------------------------- comparison tables


@dataclass(frozen=True)
class ComparisonRow:
    """One row: a method's figures from one source (normalized units, NaN = not given)."""

    method: str
    source: str
    values: dict[str, float]


@dataclass
class ComparisonTable:
    """Methods and sources side by side, one column per metric.

    Parameters
    ----------
    title : str
    keys : sequence of str
        The metric columns, in order.

    Examples
    --------
    >>> t = ComparisonTable("demo", ("cd_j2j",))
    >>> t.add("Ours", "live", {"cd_j2j": 0.05, "other": 1.0})
    >>> t.value("Ours", "live", "cd_j2j")
    0.05
    """

    title: str
    keys: tuple[str, ...]
    rows: list[ComparisonRow] = field(default_factory=list)

    def __post_init__(self):
        self.keys = tuple(self.keys)

    def add(self, method: str, source: str, values: Mapping[str, float | None]) -> None:
        """Add a row; keys outside :attr:`keys` are ignored, missing or None ones are NaN."""
        if any(r.method == method and r.source == source for r in self.rows):
            raise ValueError(f"table {self.title!r} already has a row ({method!r}, {source!r})")
        out = {}
        for k in self.keys:
            v = values.get(k)
            try:
                out[k] = math.nan if v is None else float(v)
            except (TypeError, ValueError):
                raise ValueError(f"{method} ({source}): {k} must be a number, got {v!r}") from None
        self.rows.append(ComparisonRow(method, source, out))

    def row(self, method: str, source: str) -> ComparisonRow:
        """The row of ``method`` from ``source`` (KeyError naming what exists when absent)."""
        for r in self.rows:
            if r.method == method and r.source == source:
                return r
        have = [(r.method, r.source) for r in self.rows]
        raise KeyError(f"no row ({method!r}, {source!r}) in {self.title!r}; rows: {have}")

    def value(self, method: str, source: str, key: str) -> float:
        """One figure, normalized units."""
        return self.row(method, source).values[key]

    def markdown(self) -> str:
        """The table in Markdown (percent where the paper prints percent; – = not given)."""
        head = ["method", "source"] + [metric_label(k) for k in self.keys]
        lines = [
            f"**{self.title}**",
            "",
            "| " + " | ".join(head) + " |",
            "|" + "---|" * 2 + "---:|" * len(self.keys),
        ]
        for r in self.rows:
            cells = [r.method, r.source] + [
                format_value(k, r.values[k], missing="–") for k in self.keys
            ]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def text(self) -> str:
        """The table as aligned plain text."""
        head = ["method", "source"] + [metric_label(k) for k in self.keys]
        body = [
            [r.method, r.source] + [format_value(k, r.values[k], missing="–") for k in self.keys]
            for r in self.rows
        ]
        widths = [max(len(row[i]) for row in [head] + body) for i in range(len(head))]

        def line(cells):
            return "  ".join(
                c.ljust(w) if i < 2 else c.rjust(w)
                for i, (c, w) in enumerate(zip(cells, widths, strict=True))
            )

        return "\n".join([self.title, line(head)] + [line(b) for b in body])

    def _repr_markdown_(self) -> str:
        return self.markdown()

    def __str__(self) -> str:
        return self.text()


# ---------------------------------------------------------------------- shipped files


def check_test_seeds(seed_start: int, count: int) -> None:
    """ValueError unless ``count >= 1`` characters from ``seed_start`` all lie in the test split."""
    if int(count) < 1:
        raise ValueError(f"count must be at least 1 character, got {count}")
    if int(seed_start) < TEST_SEED_START:
        raise ValueError(
            f"the paper tables are measured on the test split (zoo seeds >= {TEST_SEED_START:,}); "
            f"got seed_start {seed_start}"
        )


def shipped_checkpoints(names: Iterable[str]) -> tuple[dict[str, Path], list[str]]:
    """The shipped checkpoint folders among ``names``, and the names that are not shipped.

    Returns
    -------
    present : dict of str to Path
        Name to folder (``data_samples/checkpoints/<name>``), in the order of ``names``.
    missing : list of str
    """
    present, missing = {}, []
    for name in names:
        try:
            present[name] = checkpoint_dir(name)
        except FileNotFoundError:
            missing.append(name)
    return present, missing


def stored_evaluation(directory, filename: str = "eval_test.json") -> dict[str, float] | None:
    """The flat evaluation JSON stored beside a checkpoint, or None when it has none.

    Parameters
    ----------
    directory : path
        A checkpoint folder.
    filename : str
        ``eval_test.json`` for RigFormers, ``evaluation.json`` for skinning checkpoints.

    Returns
    -------
    dict or None
        Metric to value (normalized units; null becomes NaN).
    """
    path = Path(directory) / filename
    if not path.is_file():
        return None
    data = read_json(path, "metrics file")
    if not isinstance(data, dict):
        raise ValueError(
            f"{path} must hold one flat JSON object of metrics, got {type(data).__name__}"
        )
    out = {}
    for k, v in data.items():
        if v is None:
            out[k] = math.nan
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[k] = float(v)
    return out


def _count_source(kind: str, count: float | None) -> str:
    return kind if count is None or math.isnan(count) else f"{kind}, {int(count)} test chars"


# ---------------------------------------------------------------------- Table 3: tokens


def token_lengths(
    count: int, seed_start: int = TEST_SEED_START, progress: bool = False
) -> dict[str, np.ndarray]:
    """Tokens per ground-truth skeleton of test characters under every scheme.

    Parameters
    ----------
    count : int
        Characters ``(FAMILIES[i % F], seed_start + i)``, as every evaluation enumerates them.
    seed_start : int
        At least :data:`~autoconnect_lite.zoo.TEST_SEED_START`.
    progress : bool

    Returns
    -------
    dict of str to (count,) int arrays
        :func:`~autoconnect_lite.tokenizer.baselines.sequence_lengths`: ``"Auto-Connect"``,
        ``"Magic-hier"``, ``"Magic-spatial"``, ``"Chain (UniRig)"``.
    """
    check_test_seeds(seed_start, count)
    specs = character_specs(count, seed_start)
    skeletons = [
        make_character(f, s).skeleton
        for f, s in tqdm(specs, desc="ground truth", disable=not progress)
    ]
    return sequence_lengths(skeletons)


#: Our tokenization schemes and the paper's name for them in Table 3. Magic-hier and
#: Magic-spatial write the same number of tokens (6 per bone), so both map to one row.
PAPER_TOKEN_NAMES = {
    "Auto-Connect": "Ours",
    "Magic-hier": "MagicArticulate",
    "Magic-spatial": "MagicArticulate",
    "Chain (UniRig)": "UniRig",
}


def tokenization_table(lengths: Mapping[str, np.ndarray]) -> ComparisonTable:
    """Table 3 in miniature: mean tokens per skeleton, live and in the paper.

    Parameters
    ----------
    lengths : dict of str to (N,) arrays
        :func:`token_lengths`.

    Returns
    -------
    ComparisonTable
        Per scheme, the live row (``mean_tokens``, ``ratio_to_magic`` = mean / mean of
        Magic-hier, ``min_tokens``, ``max_tokens``) followed by the paper's row.
    """
    if "Magic-hier" not in lengths:
        raise ValueError(
            f"lengths need a 'Magic-hier' entry to compare with, got {sorted(lengths)}"
        )
    n = len(next(iter(lengths.values())))
    paper = PAPER_TABLES["tokens"]
    paper_magic = paper.rows["MagicArticulate"]["mean_tokens"]
    table = ComparisonTable("Table 3 in miniature: tokens per skeleton", TOKEN_TABLE_KEYS)
    for name, mean, ratio in length_table(lengths):
        v = np.asarray(lengths[name])
        table.add(
            name,
            f"live, {n} test chars",
            {
                "mean_tokens": mean,
                "ratio_to_magic": ratio,
                "min_tokens": v.min(),
                "max_tokens": v.max(),
            },
        )
        paper_name = PAPER_TOKEN_NAMES.get(name)
        if paper_name is not None:
            tokens = paper.rows[paper_name]["mean_tokens"]
            table.add(
                name,
                f"{paper.citation} ({paper_name})",
                {"mean_tokens": tokens, "ratio_to_magic": tokens / paper_magic},
            )
    return table


# ---------------------------------------------------------------------- Tables 1 and 4: rigs


@dataclass
class RigEvaluation:
    """A RigFormer checkpoint evaluated live on test characters.

    Attributes
    ----------
    label : str
    directory : Path
    constrained : bool
        Grammar-constrained decoding (Auto-Connect checkpoints) or not (baselines).
    report : Report
        One row per character (id ``family/seed``).
    extra : dict
        ``mean_tokens``, ``seconds_per_character``, ``not_a_tree_rate``.
    predictions : list of Prediction
    """

    label: str
    directory: Path
    constrained: bool
    report: Report
    extra: dict
    predictions: list

    @property
    def summary(self) -> dict[str, float]:
        """The flat means that ``evaluate-rig`` writes (``valid_rate``, ``count`` included)."""
        return self.report.summary(self.extra)


#: How candidates after the greedy one are drawn when a comparison decodes several.
CANDIDATE_SAMPLING = SamplingOptions(temperature=0.5, top_p=0.95)


def evaluate_rig_checkpoints(
    checkpoints: Mapping[str, Path],
    count: int,
    seed_start: int = TEST_SEED_START,
    progress: bool = False,
    device="cpu",
    characters: dict | None = None,
    refine: Sequence[str] = ("none",),
    test_only: bool = True,
    candidates: int = 1,
    sampling: SamplingOptions | None = None,
    chooser: str | Mapping[str, str] = "likelihood",
    decoder_input: DecoderInput | None = None,
) -> dict[str, RigEvaluation]:
    """Decode the same zoo characters with each RigFormer checkpoint and score them, as
    ``evaluate-rig`` does: the one way the library scores rigging checkpoints.

    Greedy decoding by default; grammar-constrained for Auto-Connect checkpoints,
    unconstrained for the baselines (no grammar exists for them). With ``candidates > 1``
    each character gets the greedy skeleton and ``candidates - 1`` sampled as ``sampling``
    says, and the ``chooser`` keeps one, as ``rig`` does.

    Parameters
    ----------
    checkpoints : mapping of str to path
        Label to checkpoint folder.
    count, seed_start : int
        Characters ``(FAMILIES[i % F], seed_start + i)``.
    progress : bool
    device : str or torch.device
        Where the models run (:func:`autoconnect_lite.runs.devices.resolve_device`).
    characters : dict, optional
        Zoo knobs of the characters: ``shape``, ``pose`` and ``families``, as
        :func:`~autoconnect_lite.pretrain.sample.evaluate_refinements_on_zoo` takes them
        (default: base shape, rest pose, every family).
    refine : sequence of str
        Joint refinements (:data:`~autoconnect_lite.pretrain.refine.REFINEMENTS`); each
        checkpoint decodes once and is scored under each, labelled ``label`` for ``"none"``
        and ``label+snap`` for the snap, so one comparison shows what each stage buys.
    test_only : bool
        Refuse characters outside the test split (the paper's tables); ``False`` for a
        comparison on validation characters.
    candidates : int
        Skeletons per character (1: greedy only).
    sampling : SamplingOptions, optional
        How candidates 1 ... N-1 are drawn (default :data:`CANDIDATE_SAMPLING`).
    chooser : str or mapping of str to str
        One of :data:`~autoconnect_lite.pretrain.sample.CHOOSERS` for every checkpoint, or
        per label; ``implicit_reward`` needs DPO checkpoints (their reference is read from
        their config).
    decoder_input : callable, optional
        The decoder's input embedding every loaded model runs with, in place of
        :func:`autoconnect_lite.model.decoder_input` (:attr:`~autoconnect_lite.model.RigFormer.decoder_input`;
        lesson 07 decodes its Table 1 with the student's).

    Returns
    -------
    dict of str to RigEvaluation
        Checkpoint by checkpoint and refinement by refinement, in the order given.
    """
    if test_only:
        check_test_seeds(seed_start, count)
    if not refine or len(set(refine)) < len(refine):
        raise ValueError(f"refine must name each refinement once, got {list(refine)}")
    choosers = dict.fromkeys(checkpoints, chooser) if isinstance(chooser, str) else chooser
    for label in checkpoints:
        if choosers.get(label) not in CHOOSERS:
            raise ValueError(
                f"{label}: chooser must be one of {CHOOSERS}, got {choosers.get(label)!r}"
            )
        if choosers[label] != "likelihood" and candidates < 2:
            raise ValueError(
                f"the {choosers[label]} chooser chooses among candidates: give candidates > 1"
            )
    sampling = sampling or CANDIDATE_SAMPLING
    out = {}
    for label, directory in checkpoints.items():
        model = load_checkpoint(directory, device=device)
        if decoder_input is not None:
            model.decoder_input = decoder_input
        reference = None
        if choosers[label] == "implicit_reward":
            reference = load_checkpoint(dpo_reference(directory), device=device)
        constrained = model.config.has_grammar
        options = SamplingOptions(constrained=constrained)
        if candidates > 1:
            options = dataclasses.replace(sampling, constrained=constrained)
        stages = evaluate_refinements_on_zoo(
            model,
            seed_start,
            count,
            tuple(refine),
            options,
            progress=progress,
            candidates=candidates,
            reference=reference,
            medial=choosers[label] == "medial",
            **(characters or {}),
        )
        for stage, (report, extra, preds) in stages.items():
            name = label if stage == "none" else f"{label}+{stage}"
            report.title = f"{name} on zoo seeds {seed_start}..{seed_start + count - 1}"
            out[name] = RigEvaluation(name, Path(directory), constrained, report, extra, preds)
    return out


def rig_table(
    title: str,
    results: Mapping[str, RigEvaluation],
    paper: Mapping[str, Sequence[tuple[str, str]]] | None = None,
) -> ComparisonTable:
    """Tables 1 and 4 in miniature: live figures, the shipped test evaluation, the paper.

    Parameters
    ----------
    title : str
    results : mapping of str to RigEvaluation
        :func:`evaluate_rig_checkpoints`.
    paper : mapping of str to list of (str, str), optional
        Our label to the paper rows that stand beside it: (key of :data:`PAPER_TABLES`, the
        paper's method name) pairs.

    Returns
    -------
    ComparisonTable
        Per method: ``live``, then ``shipped`` (its ``eval_test.json`` when the checkpoint
        has one), then the paper's row(s).
    """
    table = ComparisonTable(title, RIG_TABLE_KEYS)
    for label, res in results.items():
        live = res.summary
        table.add(label, _count_source("live", live["count"]), live)
        stored = stored_evaluation(res.directory)
        if stored is not None:
            table.add(label, _count_source("shipped eval_test.json", stored.get("count")), stored)
        for key, method in _paper_rows(paper, label):
            pt = PAPER_TABLES[key]
            table.add(label, f"{pt.citation} ({method})", pt.rows[method])
    return table


def _paper_rows(paper, label) -> list[tuple[str, str]]:
    """The (table key, method) pairs that ``paper`` lists for ``label``, checked."""
    entries = list((paper or {}).get(label, ()))
    for key, method in entries:
        if key not in PAPER_TABLES or method not in PAPER_TABLES[key].rows:
            raise KeyError(f"the paper has no row {method!r} in {key!r}")
    return entries


def paired_changes(
    results: Mapping[str, RigEvaluation],
    baseline: str,
    keys: Sequence[str] = ("total", "cd_j2j"),
    n: int = 10000,
    seed: int = 0,
) -> list[PairedChange]:
    """Paired bootstrap (:func:`~autoconnect_lite.scoring.reports.paired_change`) of every
    other result against ``baseline``, for each metric of ``keys`` (95 % intervals)."""
    if baseline not in results:
        raise KeyError(f"no result {baseline!r} among {list(results)}")
    base = results[baseline].report
    out = []
    for label, res in results.items():
        if label == baseline:
            continue
        for key in keys:
            entry = paired_change(base, res.report, n=n, seed=seed, key=key)
            a, b = paired_values(base, res.report, key)
            count = int((~(np.isnan(a) | np.isnan(b))).sum())
            out.append(PairedChange.from_entry(baseline, label, key, entry, count))
    return out


def stored_ablation(directory, filename: str = "ablation.json") -> dict | None:
    """The ``compare-rigs`` JSON stored beside a checkpoint (e.g. the DPO ablation over 256
    test characters, :func:`autoconnect_lite.paper.ablation.compare_checkpoints`), or None.

    Returns
    -------
    dict or None
        With ``characters`` (``seed_start``, ``count``), ``baseline`` (a checkpoint folder
        name), ``summaries`` (name -> mean metrics) and ``changes`` (name -> metric ->
        ``mean_change``, ``low``, ``high``).
    """
    path = Path(directory) / filename
    if not path.is_file():
        return None
    data = read_json(path, "compare-rigs result")
    try:
        count = int(data["characters"]["count"])
        baseline = str(data["baseline"])
        summaries, changes = dict(data["summaries"]), dict(data["changes"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path} is not a compare-rigs result: {exc!r}") from None
    if baseline not in summaries:
        raise ValueError(f"{path}: the baseline {baseline!r} has no summary")
    return {
        "characters": {**data["characters"], "count": count},
        "baseline": baseline,
        "summaries": summaries,
        "changes": changes,
    }


def add_ablation_rows(
    table: ComparisonTable,
    ablation: Mapping,
    labels: Mapping[str, str],
    filename: str = "ablation.json",
) -> None:
    """Add a ``shipped <filename>`` row for every checkpoint of a stored ablation.

    Parameters
    ----------
    table : ComparisonTable
    ablation : dict
        :func:`stored_ablation`.
    labels : mapping of str to str
        Checkpoint folder name (as the ablation names them) to the table's label; names
        not listed are skipped.
    """
    source = f"shipped {filename}, {ablation['characters']['count']} test chars"
    for name, summary in ablation["summaries"].items():
        if name in labels:
            table.add(labels[name], source, summary)


def label_of(labels: Mapping[str, str], name: str) -> str:
    """What the lessons call a ``compare-rigs`` entry: its label in ``labels``, else the label
    of the checkpoint it refines (``NAME+STAGE`` reads ``NAME``'s), else its own name.

    Examples
    --------
    >>> label_of({"rigformer": "shipped"}, "rigformer+learned")
    'shipped'
    >>> label_of({"rigformer+snap": "snapped"}, "rigformer+snap")
    'snapped'
    """
    if name in labels:
        return labels[name]
    return labels.get(name.split("+")[0], name)


def ablation_changes(
    ablation: Mapping, labels: Mapping[str, str], keys: Sequence[str] = ("total", "cd_j2j")
) -> list[PairedChange]:
    """The stored paired bootstrap intervals of a :func:`stored_ablation`, as
    :class:`~autoconnect_lite.scoring.reports.PairedChange` (``count`` = the characters it
    evaluated)."""
    base = label_of(labels, ablation["baseline"])
    count = ablation["characters"]["count"]
    out = []
    for name, changes in ablation["changes"].items():
        for key in keys:
            if key not in changes:
                raise KeyError(f"the stored ablation has no interval for {key!r} of {name!r}")
            out.append(
                PairedChange.from_entry(base, label_of(labels, name), key, changes[key], count)
            )
    return out


# ---------------------------------------------------------------------- Table 2: skinning


@dataclass
class SkinEvaluation:
    """A skinning checkpoint evaluated live: ``summary`` (the flat means of
    ``evaluate-skin``) and ``rows`` (one :class:`~autoconnect_lite.skinning.evaluation.SkinRow`
    per character)."""

    label: str
    directory: Path
    summary: dict
    rows: list


def evaluate_skinning_checkpoints(
    checkpoints: Mapping[str, Path],
    count: int,
    seed_start: int = TEST_SEED_START,
    progress: bool = False,
    device="cpu",
    pose: str = "rest",
    detail: str = "base",
    test_only: bool = True,
) -> dict[str, SkinEvaluation]:
    """Evaluate skinning checkpoints on the same zoo characters, as ``evaluate-skin`` does
    (:func:`autoconnect_lite.skinning.evaluation.evaluate_zoo_models`: the features of each
    character computed once): the one way the library scores skinning checkpoints.

    Parameters
    ----------
    checkpoints : mapping of str to path
        Label to checkpoint folder.
    count, seed_start : int
    progress : bool
    device : str or torch.device
    pose, detail : str
        The zoo setting of the characters (``contact`` + ``dense`` is the hard split).
    test_only : bool
        Refuse characters outside the test split (the paper's tables).
    """
    if test_only:
        check_test_seeds(seed_start, count)
    models = {
        label: load_skinning_model(directory, device=device)
        for label, directory in checkpoints.items()
    }
    results = evaluate_zoo_models(
        models, seed_start, count, progress=progress, pose=pose, detail=detail
    )
    return {
        label: SkinEvaluation(label, Path(checkpoints[label]), summary, rows)
        for label, (summary, rows) in results.items()
    }


def skinning_table(
    title: str,
    results: Mapping[str, SkinEvaluation],
    paper: Mapping[str, Sequence[tuple[str, str]]] | None = None,
) -> ComparisonTable:
    """Table 2 in miniature: live figures, the shipped ``evaluation.json``, the paper.

    Parameters
    ----------
    title : str
    results : mapping of str to SkinEvaluation
    paper : mapping of str to list of (str, str), optional
        Our label to the paper rows that stand beside it (as in :func:`rig_table`).
    """
    table = ComparisonTable(title, SKIN_TABLE_KEYS)
    for label, res in results.items():
        table.add(label, _count_source("live", res.summary["count"]), res.summary)
        stored = stored_evaluation(res.directory, "evaluation.json")
        if stored is not None:
            table.add(label, _count_source("shipped evaluation.json", stored.get("count")), stored)
        for key, method in _paper_rows(paper, label):
            pt = PAPER_TABLES[key]
            table.add(label, f"{pt.citation} ({method})", pt.rows[method])
    return table


__all__ = [
    "LOWER_IS_BETTER",
    "PAPER_TABLES",
    "PAPER_TOKEN_NAMES",
    "RIG_TABLE_KEYS",
    "SKIN_TABLE_KEYS",
    "TOKEN_TABLE_KEYS",
    "ComparisonRow",
    "ComparisonTable",
    "PairedChange",
    "PaperTable",
    "RigEvaluation",
    "SkinEvaluation",
    "ablation_changes",
    "add_ablation_rows",
    "check_test_seeds",
    "evaluate_rig_checkpoints",
    "evaluate_skinning_checkpoints",
    "label_of",
    "paired_changes",
    "rig_table",
    "shipped_checkpoints",
    "skinning_table",
    "stored_ablation",
    "stored_evaluation",
    "token_lengths",
    "tokenization_table",
]
