"""The shipped figures the lessons quote, read from the files beside the checkpoints.

A lesson never types a figure from a run: it prints what these readers return, so two
lessons that state the same figure read it from the same file and cannot disagree.

- :func:`training_summary`, :func:`training_log`, :func:`checkpoint_config`: a checkpoint's
  ``summary.json``, ``train_log.jsonl`` and ``config.json`` (RigFormer pre-training and DPO
  post-training alike);
- :func:`pretraining_budget`: the equal-budget statement of two pre-training runs (lessons
  02 and 07);
- :func:`validation_curve`: a pre-training run's validation loss and CD-J2J against the
  training examples it had seen (the scaling curves of lesson 02's appendix);
- :func:`step_times`: seconds and FLOPs per pre-training step of each width, from
  ``scaling/step_times.json`` (``bench training``), the compute axis of the width
  comparison in lesson 02's appendix;
- :func:`dpo_effect`: what DPO changed, from ``rigformer_dpo/ablation.json`` with its paired
  bootstrap intervals (lessons 04 and 07), a :class:`ShippedComparison` as are
- :func:`ablation_effect`: the equal-budget ablations of ``ablations/`` (augmentation, level
  embedding, sibling order, a held-out family; lesson 02's appendix and lesson 07);
- :func:`skinning_effect`: the geodesic-aware module against the k-nearest baseline, from
  the two skinning checkpoints' ``evaluation.json`` and ``training_log.json`` beside the
  paper's Table 2 (lessons 05 and 07);
- :func:`skinning_split_comparison`: the module against the k nearest handles, both
  retrained on the mix of zoo settings, on the hard split (contact poses, dense joints) and
  the rest split, with paired intervals (lesson 05's appendix and lesson 07);
- :func:`real_rig_skinning`: both checkpoints and the inverse-distance heuristic against the
  artists' weights of the real rigs, from ``skinning/real_rigs.json`` (lessons 05 and 07).

Explained in lessons 02, 04, 05 and 07 and in the appendices ``notebooks/appendix_*.ipynb``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..paths import CHECKPOINTS, checkpoint_dir
from ..runs import RUN_LOG, RUN_SUMMARY, read_json
from ..scoring.registry import PERCENT_KEYS, SKIN_TABLE_KEYS, format_value, is_better
from ..skinning.real_rigs import inverse_distance_method
from .tables import (
    PAPER_TABLES,
    PairedChange,
    ablation_changes,
    label_of,
    stored_ablation,
    stored_evaluation,
)

#: ``rigformer``'s shorter predecessor (5,400 steps over 2,000 characters): the
#: ``course`` preset's recipe, and the start of the course's first DPO runs, whose record
#: (logs and comparisons, no weights) is :data:`FIRST_DPO`.
SHORT_PRETRAINING = "rigformer_5400"
#: The record of the first DPO runs, relative to ``data_samples/checkpoints``.
FIRST_DPO = f"{SHORT_PRETRAINING}/dpo_first"
#: The checkpoint the shipped ``rigformer_dpo`` was post-trained from (and its DPO reference).
DPO_START = "rigformer"
#: The tokenization ablation's two checkpoints (same steps, data and batch) and their labels.
TOKENIZATION_ABLATION = {"rigformer_shape": "Auto-Connect", "rigformer_magic_hier": "Magic-hier"}
#: The DPO ablation's checkpoints and what the lessons call them.
DPO_LABELS = {DPO_START: "pre-trained", "rigformer_dpo": "DPO"}
#: The metrics whose change the DPO ablation reports (in ``ablation.json``), in this order.
DPO_KEYS = ("total", "cd_j2j", "iou", "r_cd", "r_ted", "r_hjs", "tree_edit_distance")
#: The two skinning checkpoints and what the lessons call them.
SKINNING_LABELS = {"skinning": "geodesic-aware (RigNet*)", "skinning_knn": "k-nearest (RigNet)"}
#: The coverage of every interval stored in the shipped ablations.
CONFIDENCE = 0.95


def checkpoint_config(name: str) -> dict:
    """The ``config.json`` of the shipped checkpoint ``name`` (``config`` and ``meta``)."""
    return read_json(checkpoint_dir(name) / "config.json", "checkpoint config")


def training_summary(name: str) -> dict:
    """The ``summary.json`` of the shipped checkpoint ``name``: steps, ``train_seconds``,
    ``batch_size``, ``parameters`` (RigFormer) or ``pairs`` (DPO), validation figures."""
    return read_json(checkpoint_dir(name) / RUN_SUMMARY, "training summary")


def training_log(name: str, kind: str | None = None) -> list[dict]:
    """The rows of the shipped checkpoint's ``train_log.jsonl``, optionally only one ``kind``
    (``"train"`` or ``"val"``)."""
    path = checkpoint_dir(name) / RUN_LOG
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing (expected a training log)")
    try:
        rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not a JSON-lines training log: {exc}") from None
    return [r for r in rows if kind is None or r.get("kind") == kind]


def pretraining_budget(names: Sequence[str]) -> str:
    """One sentence stating the budget of shipped pre-training runs from their
    ``summary.json``: steps, batch, training characters and minutes each run took.

    Raises
    ------
    ValueError
        When the runs did not have the same steps, batch size and training characters (the
        sentence says they did).
    """
    summaries = {name: training_summary(name) for name in names}
    budgets = {
        (s.get("steps"), s.get("batch_size"), s.get("train_characters")) for s in summaries.values()
    }
    if len(budgets) != 1:
        raise ValueError(f"the runs {list(names)} did not have one budget: {sorted(budgets)}")
    ((steps, batch, characters),) = budgets
    times = ", ".join(
        f"`{name}` {s['train_seconds'] / 60:.1f} min" for name, s in summaries.items()
    )
    return (
        f"the same budget: {steps:,} steps of batch {batch} on the same {characters:,} "
        f"augmented training characters (wall clock, from `summary.json`: {times})"
    )


@dataclass(frozen=True)
class ValidationCurve:
    """A shipped pre-training run's validation rows, against what it had seen.

    Attributes
    ----------
    name : str
        The checkpoint (``"rigformer"``, ``"ablations/baseline"``, ...).
    steps, examples : (R,) int arrays
        Optimizer steps at each validation, and training examples seen by then
        (steps x global batch).
    val_loss, val_cd_j2j : (R,) float arrays
        Validation loss, and CD-J2J of greedy decoding (normalized units).
    summary : dict
        The run's ``summary.json`` (``parameters``, ``train_characters``, ``batch_size``,
        ``zoo_shape``, ...).
    """

    name: str
    steps: np.ndarray
    examples: np.ndarray
    val_loss: np.ndarray
    val_cd_j2j: np.ndarray
    summary: dict


def validation_curve(name: str) -> ValidationCurve:
    """The validation rows of the shipped pre-training run ``name`` (``train_log.jsonl``)
    against the examples seen (``summary.json``'s ``batch_size``).

    Raises
    ------
    ValueError
        When the log has no validation row with both the loss and CD-J2J.
    """
    summary = training_summary(name)
    rows = [
        r
        for r in training_log(name, kind="val")
        if r.get("val_loss") is not None and r.get("val_cd_j2j") is not None
    ]
    if not rows:
        raise ValueError(f"the training log of {name!r} has no validation loss and CD-J2J rows")
    steps = np.array([r["step"] for r in rows], dtype=np.int64)
    return ValidationCurve(
        name,
        steps,
        steps * int(summary["batch_size"]),
        np.array([r["val_loss"] for r in rows], dtype=np.float64),
        np.array([r["val_cd_j2j"] for r in rows], dtype=np.float64),
        summary,
    )


def step_times(file: str = "scaling/step_times.json") -> dict[int, dict]:
    """The shipped ``bench training`` figures, keyed by width (``d_model``).

    Each value holds ``n_layers``, ``n_heads``, ``parameters``, ``seconds_per_step`` (one
    optimizer step of the file's ``batch_size`` on its ``threads``) and ``gflops_per_step``.

    Raises
    ------
    ValueError
        When the file lists no widths, or a width without its seconds per step.
    """
    stored = read_json(CHECKPOINTS / file, "bench training figures")
    rows = stored.get("widths") if isinstance(stored, dict) else None
    if not rows or any("d_model" not in r or "seconds_per_step" not in r for r in rows):
        raise ValueError(f"{file} lists no widths with their seconds per step")
    return {int(r["d_model"]): r for r in rows}


def _interval(change: PairedChange) -> str:
    scale, unit = (100, " % points") if change.key in PERCENT_KEYS else (1, "")
    return (
        f"{scale * change.mean_diff:+.3f}{unit} "
        f"[{scale * change.lo:+.3f}, {scale * change.hi:+.3f}]"
    )


@dataclass(frozen=True)
class ShippedComparison:
    """A paired comparison shipped beside checkpoints (``compare-rigs --json``).

    Attributes
    ----------
    source : str
        The file, relative to ``data_samples/checkpoints`` (``rigformer_dpo/ablation.json``).
    characters : str
        Which characters every checkpoint decoded, in words (``"test characters"``).
    count : int
        How many (the same ones, greedy, constrained where a grammar exists).
    baseline : str
        The label of the checkpoint every change is measured against.
    summaries : dict of str to dict
        Label to the mean metrics over those characters.
    changes : list of PairedChange
        Every other checkpoint against the baseline, for each key of ``keys``, with its
        95 % paired bootstrap interval.
    keys : tuple of str
        The metrics, in table order.
    decoding : str
        How each checkpoint decoded them, in words (:func:`decoding_of`).
    """

    source: str
    characters: str
    count: int
    baseline: str
    summaries: dict
    changes: list
    keys: tuple
    decoding: str = "decoded greedily by each checkpoint"

    def change(self, method: str, key: str) -> PairedChange:
        """The change of ``key`` for ``method`` (a label)."""
        for c in self.changes:
            if c.method == method and c.key == key:
                return c
        raise KeyError(f"no change of {key!r} for {method!r} in {self.source}")

    @property
    def methods(self) -> list[str]:
        """The labels compared with the baseline, in the file's order."""
        return list(dict.fromkeys(c.method for c in self.changes))

    @property
    def clear(self) -> list[PairedChange]:
        """The changes whose interval excludes 0."""
        return [c for c in self.changes if c.excludes_zero]

    def markdown(self) -> str:
        """The account the lessons print: every interval, which exclude 0, and how many
        would by chance alone."""
        lines = [
            (
                f"**What the shipped files show** (`{self.source}`: the same {self.count} "
                f"{self.characters} {self.decoding}; each change against "
                f"the {self.baseline} model with its {CONFIDENCE:.0%} paired bootstrap interval, "
                f"lesson 03 §9):"
            ),
            "",
            "| change | " + " | ".join(self.keys) + " |",
            "|---" * (len(self.keys) + 1) + "|",
        ]
        for method in self.methods:
            cells = []
            for key in self.keys:
                c = self.change(method, key)
                mark = f" **{c.verdict()}**" if c.excludes_zero else ""
                cells.append(_interval(c) + mark)
            lines.append(f"| {method} − {self.baseline} | " + " | ".join(cells) + " |")
        clear = self.clear
        n = len(self.changes)
        found = (
            "; ".join(f"{c.method}, {c.key} ({c.verdict()})" for c in clear) if clear else "none"
        )
        chance = (
            f"Read {n} intervals at once and, even if nothing changed, about "
            f"{n * (1 - CONFIDENCE):.1f} of them would exclude 0 by chance"
        )
        if len(clear) == n:
            verdict = (
                f"Every interval excludes 0 (each verdict is marked). {chance}: all {n} is a "
                f"consistent change, not a chance finding."
            )
        else:
            verdict = (
                f"Intervals that exclude 0: {found}. Everything else is within the noise of "
                f"{self.count} characters. {chance}; and they are not independent (`r_ted` is "
                f"the tree edit distance normalized, `total` adds `r_cd`, `r_ted` and "
                f"`r_hjs`). So a lone clear change is a lead to test on more characters, not "
                f"a result."
            )
        lines += ["", verdict]
        return "\n".join(lines)


def shipped_comparison(
    source: str, labels: Mapping[str, str], keys: Sequence[str], characters: str
) -> ShippedComparison:
    """Read a ``compare-rigs --json`` file shipped under ``data_samples/checkpoints``.

    Parameters
    ----------
    source : str
        Its path relative to ``data_samples/checkpoints``.
    labels : mapping of str to str
        Checkpoint folder name to the label lessons use (others keep their name).
    keys : sequence of str
        The metrics to read intervals of (each must be stored).
    characters : str
        Which characters, in words.
    """
    path = CHECKPOINTS / source
    folder, filename = path.parent, path.name
    ablation = stored_ablation(folder, filename)
    if ablation is None:
        raise FileNotFoundError(f"{path} is missing (made by autoconnect-lite compare-rigs)")
    summaries = {label_of(labels, k): v for k, v in ablation["summaries"].items()}
    changes = ablation_changes(ablation, labels, keys=keys)
    base = label_of(labels, ablation["baseline"])
    count = ablation["characters"]["count"]
    return ShippedComparison(
        source,
        characters,
        count,
        base,
        summaries,
        changes,
        tuple(keys),
        decoding_of(ablation["characters"]),
    )


def decoding_of(characters: Mapping) -> str:
    """How a ``compare-rigs --json`` file's checkpoints decoded its characters, in words, from
    its ``characters`` record (``candidates``, ``chooser``, ``temperature``, ``refine``).

    Examples
    --------
    >>> decoding_of({"count": 8})
    'decoded greedily by each checkpoint'
    >>> decoding_of({"candidates": 4, "chooser": ["likelihood"] * 2, "temperature": 0.5})
    'decoded by each checkpoint as 4 candidates (greedy, then 3 at temperature 0.5), one kept by likelihood'
    >>> decoding_of({"refine": ["learned"]})
    'decoded greedily by each checkpoint, joints refined (learned)'
    """
    n = int(characters.get("candidates", 1))
    if n > 1:
        chooser = characters.get("chooser", "likelihood")
        choosers = sorted(set([chooser] if isinstance(chooser, str) else chooser))
        text = (
            f"decoded by each checkpoint as {n} candidates (greedy, then {n - 1} at temperature "
            f"{characters.get('temperature', '?')}), one kept by {' or '.join(choosers)}"
        )
    else:
        text = "decoded greedily by each checkpoint"
    refine = [r for r in characters.get("refine", ["none"]) if r != "none"]
    if refine:
        text += f", joints refined ({', '.join(refine)})"
    return text


def dpo_effect() -> ShippedComparison:
    """The shipped DPO ablation (``rigformer_dpo/ablation.json``, made by
    ``autoconnect-lite compare-rigs``), with the lessons' labels."""
    return shipped_comparison(
        "rigformer_dpo/ablation.json", DPO_LABELS, DPO_KEYS, "test characters"
    )


#: What the lessons call the four columns of ``rigformer/refine_test_256.json``.
REFINE_LABELS = {
    "rigformer": "model's joints",
    "rigformer+snap": "snapped joints",
    "rigformer+center": "centred joints",
    "rigformer+learned": "learned offsets",
}


def refine_effect() -> ShippedComparison:
    """The refinements of decoded joints on the shipped ``rigformer`` (the snap into the
    mesh, the centring across each bone before it, and the learned refiner's offsets after
    the centring), over 256 test characters (``rigformer/refine_test_256.json``, made by
    ``autoconnect-lite compare-rigs --checkpoints data_samples/checkpoints/rigformer
    --refine none snap center learned --count 256``)."""
    return shipped_comparison(
        "rigformer/refine_test_256.json",
        REFINE_LABELS,
        ("cd_j2j", "iou", "r_ted", "total", "outside_rate"),
        "test characters",
    )


#: What the lessons call the runs of ``rigformer/shape_pathway_val128.json``.
SHAPE_PATHWAY_LABELS = {
    "rigformer": "shipped rigformer",
    "ft_control": "more training",
    "ft_local128": "more training, local shape tokens",
}


def shape_pathway_effect() -> ShippedComparison:
    """Local shape tokens at equal CPU time: the shipped ``rigformer`` continued for the same
    95 minutes with and without 128 local surface patches its decoder cross-attends to, on
    128 validation characters, the models' own joints (``rigformer/shape_pathway_val128.json``;
    the commands in ``data_samples/checkpoints/rigformer/README.md``)."""
    return shipped_comparison(
        "rigformer/shape_pathway_val128.json",
        SHAPE_PATHWAY_LABELS,
        ("cd_j2j", "total", "outside_rate"),
        "validation characters",
    )


#: What the lessons call the RigFormers trained with and without the pre-trained shape encoder.
SHAPE_ENCODER_LABELS = {
    "scratch_control": "from scratch",
    "scratch_shape": "from scratch, pre-trained shape encoder",
    "rigformer": "shipped rigformer",
    "rigformer_shape": "shipped recipe, pre-trained shape encoder",
}
#: Each shipped measurement of the shape encoder: its file and which characters it decoded.
#: ``equal_time``: two RigFormers from scratch for the same 50 minutes on the same batches;
#: ``recipe``: the shipped ``rigformer``'s whole recipe (8,000 steps over 12,000 characters)
#: run again on top of the encoder, ``rigformer_shape``, against ``rigformer``, the models'
#: own joints; ``recipe_refined``: the same two with the learned refinement ``rig`` applies.
SHAPE_ENCODER_RUNS = {
    "equal_time": ("shape_encoder/rigformer_on_top_val128.json", "validation characters"),
    "recipe": ("rigformer_shape/compare_test256.json", "test characters"),
    "recipe_refined": ("rigformer_shape/compare_test256_learned.json", "test characters"),
}


def shape_encoder_effect(run: str = "equal_time") -> ShippedComparison:
    """What the shape encoder pre-trained on occupancy (``train-shape``) buys a RigFormer
    trained on top of it, one of :data:`SHAPE_ENCODER_RUNS`: ``"equal_time"`` (two ``course``
    RigFormers from scratch for the same steps on the same batches, 128 validation
    characters), ``"recipe"`` (the shipped recipe run again on top of the encoder, against the
    shipped ``rigformer``, 256 test characters, the models' own joints) or
    ``"recipe_refined"`` (the same with the learned refinement). The commands are in the
    ``README.md`` beside each file."""
    if run not in SHAPE_ENCODER_RUNS:
        raise ValueError(f"unknown run {run!r}; choose one of {sorted(SHAPE_ENCODER_RUNS)}")
    source, characters = SHAPE_ENCODER_RUNS[run]
    return shipped_comparison(
        source,
        SHAPE_ENCODER_LABELS,
        ("cd_j2j", "r_ted", "total", "outside_rate"),
        characters,
    )


#: The equal-budget ablation checkpoints (``data_samples/checkpoints/ablations``) and what
#: the lessons call them.
ABLATION_LABELS = {
    "baseline": "baseline",
    "no_augment": "no augmentation",
    "no_level_embedding": "no level embedding",
    "unsorted_siblings": "unsorted siblings",
    "held_out_quadruped": "quadrupeds held out",
}
#: The metrics whose change the ablations report.
ABLATION_KEYS = ("total", "cd_j2j", "iou", "r_ted", "tree_edit_distance")
#: Each shipped ablation comparison: its file and which characters it decoded.
ABLATIONS = {
    "recipe": ("ablations/recipe.json", "test characters"),
    "pose_shift": ("ablations/pose_shift.json", "test characters posed into contact"),
    "held_out": ("ablations/held_out.json", "quadruped test characters"),
}


def ablation_effect(name: str) -> ShippedComparison:
    """One of the equal-budget ablations of :data:`ABLATIONS` (lesson 02's appendix, lesson 07):
    ``"recipe"`` (augmentation, level embedding, sibling order), ``"pose_shift"``
    (augmentation on characters posed unlike training) or ``"held_out"`` (a family never
    seen)."""
    if name not in ABLATIONS:
        raise ValueError(f"unknown ablation {name!r}; choose one of {sorted(ABLATIONS)}")
    source, characters = ABLATIONS[name]
    return shipped_comparison(source, ABLATION_LABELS, ABLATION_KEYS, characters)


def _direction(key: str, new: float, old: float) -> str:
    if new == old:
        return "equal"
    return "better" if is_better(key, new - old) else "worse"


@dataclass(frozen=True)
class SkinningEffect:
    """The two shipped skinning checkpoints side by side.

    Attributes
    ----------
    evaluations : dict of str to dict
        Lesson label (:data:`SKINNING_LABELS`) to its ``evaluation.json``.
    training : dict of str to dict
        Lesson label to its ``training_log.json``.
    """

    evaluations: dict
    training: dict

    @property
    def module(self) -> dict:
        return self.evaluations[SKINNING_LABELS["skinning"]]

    @property
    def baseline(self) -> dict:
        return self.evaluations[SKINNING_LABELS["skinning_knn"]]

    def directions(self) -> dict[str, str]:
        """Metric to ``"better"``, ``"worse"`` or ``"equal"``: the module against the
        baseline, in each metric's direction."""
        return {k: _direction(k, self.module[k], self.baseline[k]) for k in SKIN_TABLE_KEYS}

    def markdown(self) -> str:
        """The account lessons 05 and 07 both print, beside the paper's Table 2."""
        (steps,) = {t["steps"] for t in self.training.values()}
        (chars,) = {t["n_training_characters"] for t in self.training.values()}
        (count,) = {int(e["count"]) for e in self.evaluations.values()}
        paper = PAPER_TABLES["skinning"]
        geo, knn = paper.rows["RigNet*"], paper.rows["RigNet"]
        directions = self.directions()

        def fmt(key, value):  # the registry's format, with its unit
            return format_value(key, value) + (" %" if key in PERCENT_KEYS else "")

        lines = [
            (
                f"**What the shipped files show** (`evaluation.json` of each checkpoint, "
                f"{count} test characters; both trained on the same {chars} zoo characters for "
                f"{steps:,} steps, `training_log.json`), beside the paper's {paper.number} "
                f"(RigNet vs RigNet*, {paper.dataset}):"
            ),
            "",
            (
                "| metric | k-nearest | geodesic-aware | the module is | paper "
                f"{paper.number}: RigNet → RigNet* |"
            ),
            "|---|---|---|---|---|",
        ]
        for key in SKIN_TABLE_KEYS:
            paper_cell = (
                f"{fmt(key, knn[key])} → {fmt(key, geo[key])}" if key in geo else "not reported"
            )
            lines.append(
                f"| {key} | {fmt(key, self.baseline[key])} | {fmt(key, self.module[key])} | "
                f"{directions[key]} | {paper_cell} |"
            )
        held = 1 - self.baseline["binding_error"]
        lines += [
            "",
            (
                f"The k nearest handles already hold {held:.1%} of the true influences on these "
                f"characters (1 − the baseline's binding error); only the rest is there for a "
                f"better selection to win back. The paper reports all four of its metrics "
                f"better with the module."
            ),
        ]
        return "\n".join(lines)


def skinning_effect(labels: Mapping[str, str] = SKINNING_LABELS) -> SkinningEffect:
    """The shipped skinning checkpoints' ``evaluation.json`` and ``training_log.json``."""
    evaluations, training = {}, {}
    for name, label in labels.items():
        folder = checkpoint_dir(name)
        stored = stored_evaluation(folder, "evaluation.json")
        if stored is None:
            raise FileNotFoundError(f"{folder / 'evaluation.json'} is missing")
        evaluations[label] = stored
        training[label] = read_json(folder / "training_log.json", "skinning training log")
    return SkinningEffect(evaluations, training)


#: The methods of ``skinning/real_rigs.json`` (``evaluate-skin --real-rigs``), as that
#: command names them, and what the lessons call them.
REAL_RIG_SKINNING_LABELS = {
    "skinning (geodesic)": "geodesic-aware",
    "skinning_knn (knn)": "k-nearest",
    inverse_distance_method().name: "inverse distance",
}
#: Methods the newer tables hold beside those (the default ``skinning_heat``, bone heat and
#: Blender's Automatic Weights), read when a table has them.
REAL_RIG_SKINNING_EXTRA_LABELS = {
    "skinning_heat (geodesic)": "geodesic-aware, bone-heat prior (the default)",
    "bone heat": "bone heat",
    "blender automatic weights": "Blender's Automatic Weights",
}


@dataclass(frozen=True)
class RealRigSkinning:
    """Skinning methods scored against the artists' weights of the real rigs.

    Attributes
    ----------
    methods : dict of str to dict
        Lesson label (:data:`REAL_RIG_SKINNING_LABELS`) to ``{"mean": {metric: value},
        "rigs": {rig: {metric: value}}}``, as ``evaluate-skin --real-rigs`` writes them.
    """

    methods: dict

    def mean(self, label: str, key: str) -> float:
        """The mean of metric ``key`` over the rigs for the method ``label``."""
        return float(self.methods[label]["mean"][key])

    def best(self, key: str = "avg_l1") -> str:
        """The label with the lowest mean ``key`` (a lower-is-better metric)."""
        return min(self.methods, key=lambda label: self.mean(label, key))

    def markdown(self) -> str:
        """avg L1 per rig, then the means of the four metrics, one row per method."""
        rigs = list(next(iter(self.methods.values()))["rigs"])
        keys = ("precision", "recall", "avg_l1", "avg_dist")
        lines = [
            "| method | "
            + " | ".join(f"{r} L1" for r in rigs)
            + " | "
            + " | ".join(f"mean {k}" for k in keys)
            + " |",
            "|---" * (1 + len(rigs) + len(keys)) + "|",
        ]
        for label, m in self.methods.items():
            lines.append(
                f"| {label} | "
                + " | ".join(f"{m['rigs'][r]['avg_l1']:.3f}" for r in rigs)
                + " | "
                + " | ".join(f"{m['mean'][k]:.4f}" for k in keys)
                + " |"
            )
        return "\n".join(lines)


def real_rig_skinning(file: str = "real_rigs.json") -> RealRigSkinning:
    """The real-rig skinning table stored beside the ``skinning`` checkpoint.

    Parameters
    ----------
    file : str
        ``real_rigs.json`` (the shipped checkpoints) or ``real_rigs_before_end_joints.json``
        (the previous ones, trained with the zoo's end joints only).
    """
    stored = read_json(checkpoint_dir("skinning") / file, "real-rig skinning table")
    found = stored.get("methods", {})
    missing = sorted(set(REAL_RIG_SKINNING_LABELS) - set(found))
    if missing:
        raise ValueError(f"{file} has no figures for {missing}")
    labels = {**REAL_RIG_SKINNING_LABELS, **REAL_RIG_SKINNING_EXTRA_LABELS}
    return RealRigSkinning({label: found[name] for name, label in labels.items() if name in found})


#: The skinning networks retrained on the mix of zoo settings (``train-skin --mix``, not
#: shipped: their comparisons are, beside ``skinning/``) and what the lessons call them.
SKINNING_MIX_LABELS = {"mix_knn": "k-nearest", "mix_geodesic": "geodesic-aware"}
#: Each split of those comparisons (``compare-skin --json``) and its file.
SKINNING_MIX_SPLITS = {
    "hard": "skinning/mix_compare_hard.json",
    "rest": "skinning/mix_compare_rest.json",
}


@dataclass(frozen=True)
class SkinningSplitComparison:
    """The geodesic-aware module against the k nearest handles on one split of the zoo,
    paired over the same test characters (``compare-skin --json``).

    Attributes
    ----------
    source : str
        The file, relative to ``data_samples/checkpoints``.
    characters : dict
        ``seed_start``, ``count`` and, for the hard split, ``pose`` and ``detail``.
    summaries : dict of str to dict
        Lesson label (:data:`SKINNING_MIX_LABELS`) to its mean metrics.
    changes : dict of str to dict
        Metric to the module's change against the k nearest: ``mean_change``, ``low``,
        ``high`` (95 % paired bootstrap interval) and the same relative to the k-nearest
        mean (``relative_change``, ``relative_low``, ``relative_high``).
    """

    source: str
    characters: dict
    summaries: dict
    changes: dict

    def markdown(self) -> str:
        """One row per metric: both means, the change and the relative change, with
        intervals."""
        knn, geo = self.summaries["k-nearest"], self.summaries["geodesic-aware"]
        lines = [
            "| metric | k-nearest | geodesic-aware | change [95 % interval] | relative |",
            "|---|---:|---:|---:|---:|",
        ]
        for key in SKIN_TABLE_KEYS:
            c = self.changes[key]
            lines.append(
                f"| {key} | {knn[key]:.4f} | {geo[key]:.4f} | {c['mean_change']:+.4f} "
                f"[{c['low']:+.4f}, {c['high']:+.4f}] | {100 * c['relative_change']:+.1f} % "
                f"[{100 * c['relative_low']:+.1f}, {100 * c['relative_high']:+.1f}] |"
            )
        return "\n".join(lines)


def skinning_split_comparison(split: str) -> SkinningSplitComparison:
    """The shipped comparison of the mix-trained skinning networks on ``split``: ``"hard"``
    (test characters posed into contact with dense joints) or ``"rest"`` (the
    zoo's own characters)."""
    if split not in SKINNING_MIX_SPLITS:
        raise ValueError(f"unknown split {split!r}; choose one of {sorted(SKINNING_MIX_SPLITS)}")
    source = SKINNING_MIX_SPLITS[split]
    path = CHECKPOINTS / source
    stored = stored_ablation(path.parent, path.name)
    if stored is None:
        raise FileNotFoundError(f"{path} is missing (made by autoconnect-lite compare-skin)")
    if stored["baseline"] != "mix_knn" or set(stored["summaries"]) != set(SKINNING_MIX_LABELS):
        raise ValueError(f"{path} does not compare {' and '.join(SKINNING_MIX_LABELS)}")
    changes = stored["changes"]["mix_geodesic"]
    missing = [k for k in SKIN_TABLE_KEYS if k not in changes]
    if missing:
        raise ValueError(f"{path} has no interval for {', '.join(missing)}")
    summaries = {label: stored["summaries"][name] for name, label in SKINNING_MIX_LABELS.items()}
    return SkinningSplitComparison(source, stored["characters"], summaries, changes)


__all__ = [
    "ABLATIONS",
    "ABLATION_KEYS",
    "ABLATION_LABELS",
    "CONFIDENCE",
    "DPO_KEYS",
    "DPO_LABELS",
    "DPO_START",
    "FIRST_DPO",
    "REAL_RIG_SKINNING_EXTRA_LABELS",
    "REAL_RIG_SKINNING_LABELS",
    "REFINE_LABELS",
    "SHAPE_ENCODER_LABELS",
    "SHAPE_ENCODER_RUNS",
    "SHAPE_PATHWAY_LABELS",
    "SHORT_PRETRAINING",
    "SKINNING_LABELS",
    "SKINNING_MIX_LABELS",
    "SKINNING_MIX_SPLITS",
    "TOKENIZATION_ABLATION",
    "RealRigSkinning",
    "ShippedComparison",
    "SkinningEffect",
    "SkinningSplitComparison",
    "ValidationCurve",
    "ablation_effect",
    "checkpoint_config",
    "decoding_of",
    "dpo_effect",
    "pretraining_budget",
    "real_rig_skinning",
    "refine_effect",
    "shape_encoder_effect",
    "shape_pathway_effect",
    "shipped_comparison",
    "skinning_effect",
    "skinning_split_comparison",
    "step_times",
    "training_log",
    "training_summary",
    "validation_curve",
]
