"""The claims scoreboard: the paper's four claims, what the paper reports for each, what a
lesson measured live and what the shipped checkpoints show, with its interval.

Each claim is one row. The paper's figure is the change the paper's own table reports
(:data:`~.tables.PAPER_TABLES`); the shipped figure is read from the JSON stored beside the
checkpoints by :mod:`.shipped`'s readers each time the board is drawn, so the board follows
the checkpoints when they are retrained; the live figures are what the lessons that fill the
row have just measured (per-character values through :func:`live_change`, a
:class:`~.tables.PairedChange`, or a number), passed in, one per lesson: a claim two lessons
fill (the reward of lesson 03 and the DPO of lesson 04) carries a live figure for each, and
each lesson says what its own live run compared (:attr:`Claim.lessons`).

    from autoconnect_lite.paper import scoreboard
    scoreboard.board()                   # every claim (lessons 00 and 07)
    scoreboard.row("04", live=change)    # the row lesson 04 fills, with its live figure
    scoreboard.row("01", live=scoreboard.live_change(magic_lengths, ours_lengths))

A missing or malformed shipped file stops the board with a one-line error naming the file.

Explained in lesson 00, which introduces the board; each lesson with a claim fills its row; lesson
07 shows the board.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np

from ..paths import CHECKPOINTS
from ..scoring.reports import PERCENT_KEYS, paired_bootstrap
from .shipped import (
    DPO_LABELS,
    TOKENIZATION_ABLATION,
    dpo_effect,
    shipped_comparison,
    skinning_split_comparison,
)
from .tables import LOWER_IS_BETTER, PAPER_TABLES, PairedChange, stored_ablation


@dataclass(frozen=True)
class Figure:
    """A change from a baseline to the method a claim is about.

    Attributes
    ----------
    before, after : float
        The baseline's and the method's value (normalized units; NaN when not given).
    change : float
        ``after - before``.
    lo, hi : float
        Its 95 % paired bootstrap interval (NaN when none is stored).
    count : int
        Characters (0 for the paper's figures, measured on its own test sets), or the
        ``unit`` counted.
    source : str
        Where it comes from: a shipped file (relative to ``data_samples/checkpoints``), the
        paper's table, or ``"live"``.
    unit : str
        What ``count`` counts (``"characters"``; a live figure over preference pairs counts
        ``"pairs"``).
    """

    before: float
    after: float
    change: float
    lo: float
    hi: float
    count: int
    source: str
    unit: str = "characters"

    @property
    def has_interval(self) -> bool:
        return not (math.isnan(self.lo) or math.isnan(self.hi))


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims and how the course scores it.

    Attributes
    ----------
    key : str
        ``"tokens"``, ``"tokenization"``, ``"dpo"`` or ``"skinning"``.
    statement : str
        The claim, in the paper's terms.
    lessons : mapping of str to str
        The lessons that fill this row (``"01"``), each with what its live run compares
        (method − baseline, in the claim's metric).
    metric : str
        The metric the row compares (a key of :mod:`autoconnect_lite.scoring.reports`, or
        ``"mean_tokens"``); lower is better for those in :data:`~.tables.LOWER_IS_BETTER`.
    paper : (str, str, str)
        The paper's table (a key of :data:`~.tables.PAPER_TABLES`), its row for the method
        and its row for the baseline.
    comparison : str
        Method against baseline, in the course's terms.
    shipped : callable
        Reads the shipped figure (a :class:`Figure`).
    """

    key: str
    statement: str
    lessons: Mapping[str, str]
    metric: str
    paper: tuple[str, str, str]
    comparison: str
    shipped: Callable[[], Figure]

    @property
    def lower_is_better(self) -> bool:
        return self.metric in LOWER_IS_BETTER or self.metric == "mean_tokens"

    def paper_figure(self) -> Figure:
        """The change the paper's table reports for this claim."""
        table, method, baseline = self.paper
        pt = PAPER_TABLES[table]
        after, before = pt.rows[method][self.metric], pt.rows[baseline][self.metric]
        nan = float("nan")
        return Figure(before, after, after - before, nan, nan, 0, f"{pt.citation}")


def _shipped_tokens() -> Figure:
    """Mean tokens per skeleton decoded by the two tokenization checkpoints (greedy, the
    same test characters): ``rigformer_magic_hier/ablation.json``'s summaries."""
    source = "rigformer_magic_hier/ablation.json"
    path = CHECKPOINTS / source
    stored = stored_ablation(path.parent, path.name)
    if stored is None:
        raise FileNotFoundError(f"{path} is missing (made by autoconnect-lite compare-rigs)")
    summaries = stored["summaries"]
    missing = [n for n in TOKENIZATION_ABLATION if "mean_tokens" not in summaries.get(n, {})]
    if missing:
        raise ValueError(f"{path} has no mean_tokens for {', '.join(missing)}")
    ours, magic = (float(summaries[n]["mean_tokens"]) for n in TOKENIZATION_ABLATION)
    nan = float("nan")
    return Figure(magic, ours, ours - magic, nan, nan, stored["characters"]["count"], source)


def _from_change(change: PairedChange, summaries: Mapping, source: str) -> Figure:
    before = float(summaries[change.baseline][change.key])
    after = float(summaries[change.method][change.key])
    return Figure(before, after, change.mean_diff, change.lo, change.hi, change.count, source)


def _shipped_tokenization() -> Figure:
    comparison = shipped_comparison(
        "rigformer_magic_hier/ablation.json", TOKENIZATION_ABLATION, ("cd_j2j",), "test characters"
    )
    ours = next(iter(TOKENIZATION_ABLATION.values()))  # the Auto-Connect side comes first
    change = comparison.change(ours, "cd_j2j")
    return _from_change(change, comparison.summaries, comparison.source)


def _shipped_dpo() -> Figure:
    effect = dpo_effect()
    change = effect.change(DPO_LABELS["rigformer_dpo"], "cd_j2j")
    return _from_change(change, effect.summaries, effect.source)


def _shipped_skinning() -> Figure:
    split = skinning_split_comparison("rest")
    c = split.changes["avg_l1"]
    before = float(split.summaries["k-nearest"]["avg_l1"])
    after = float(split.summaries["geodesic-aware"]["avg_l1"])
    count = int(split.characters["count"])
    return Figure(
        before,
        after,
        float(c["mean_change"]),
        float(c["low"]),
        float(c["high"]),
        count,
        split.source,
    )


#: The paper's four claims, in the order of the lessons that fill them.
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "tokens",
        "connectivity-preserving tokens write a skeleton in fewer tokens (Table 3)",
        {"01": "Auto-Connect − Magic-hier tokens of the lesson's zoo skeletons"},
        "mean_tokens",
        ("tokens", "Ours", "MagicArticulate"),
        "Auto-Connect − Magic-hier, tokens per skeleton (shipped: decoded ones)",
        _shipped_tokens,
    ),
    Claim(
        "tokenization",
        "the tokenization gives more accurate skeletons than MagicArticulate's (Table 1)",
        {
            "02": "`rigformer_shape` − `rigformer_magic_hier` (unconstrained), greedy, decoded live "
            "on the lesson's test characters"
        },
        "cd_j2j",
        ("rigging", "Ours", "Magic-hier"),
        "Auto-Connect − Magic-hier tokens, same model and recipe",
        _shipped_tokenization,
    ),
    Claim(
        "dpo",
        "reward-guided DPO with the topology-aware reward improves the skeletons (Table 4)",
        {
            "03": "chosen − rejected skeleton of the preference pairs the reward keeps (what "
            "DPO is taught to move towards)",
            "04": "`rigformer_dpo` − its start, decoded live on the lesson's test characters",
        },
        "cd_j2j",
        ("dpo", "Ours", "w/o DPO"),
        "`rigformer_dpo` − its pre-trained start, `rigformer`",
        _shipped_dpo,
    ),
    Claim(
        "skinning",
        "the geodesic-aware bone-probability module improves skinning (Table 2)",
        {"05": "geodesic-aware − k-nearest selection, both trained live, on validation characters"},
        "avg_l1",
        ("skinning", "RigNet*", "RigNet"),
        "geodesic-aware − k-nearest bone selection",
        _shipped_skinning,
    ),
)


def claim(key_or_lesson: str) -> tuple[Claim, ...]:
    """The claims of a key (``"dpo"``) or of a lesson (``"04"``, ``"04_reward_guided_dpo"``).

    Raises
    ------
    KeyError
        When neither a claim nor a lesson that fills one has that name.
    """
    name = str(key_or_lesson)
    found = tuple(c for c in CLAIMS if name == c.key or name[:2] in c.lessons)
    if not found:
        keys = ", ".join(c.key for c in CLAIMS)
        lessons = ", ".join(sorted({lesson for c in CLAIMS for lesson in c.lessons}))
        raise KeyError(f"no claim {name!r}: the claims are {keys}; the lessons {lessons}")
    return found


def verdict(claim: Claim, figure: Figure) -> str:
    """Does ``figure`` go the paper's way? ``"as the paper"``, ``"the opposite"`` (its
    interval excludes 0 on the wrong side) or ``"no clear change"`` (its interval holds 0);
    a figure without an interval is judged by its sign alone."""
    if figure.has_interval and figure.lo <= 0 <= figure.hi:
        return "no clear change"
    if figure.change == 0:
        return "no change"
    better = figure.change < 0 if claim.lower_is_better else figure.change > 0
    return "as the paper" if better else "the opposite"


def _value(metric: str, x: float) -> str:
    if metric in PERCENT_KEYS:
        return f"{100 * x:.2f} %"
    return f"{x:.1f}" if metric == "mean_tokens" else f"{x:.4f}"


def _change(metric: str, figure: Figure) -> str:
    scale, unit, digits = (100, " pts", 2) if metric in PERCENT_KEYS else (1, "", 4)
    if metric == "mean_tokens":
        digits = 1
    text = f"{scale * figure.change:+.{digits}f}{unit}"
    if figure.has_interval:
        text += f" [{scale * figure.lo:+.{digits}f}, {scale * figure.hi:+.{digits}f}]"
    return text


def _cell(claim: Claim, figure: Figure, judge: bool = True) -> str:
    m = claim.metric
    where = f", {figure.count} {figure.unit}" if figure.count else ""
    judged = f"; {verdict(claim, figure)}" if judge else ""
    return (
        f"{_value(m, figure.before)} → {_value(m, figure.after)}: {_change(m, figure)} "
        f"({figure.source}{where}{judged})"
    )


def live_change(baseline, method, unit: str = "characters") -> Figure:
    """A live paired comparison: the means of two sets of per-item values measured now, the
    change and its 95 % paired bootstrap interval
    (:func:`~autoconnect_lite.scoring.reports.paired_bootstrap`).

    Parameters
    ----------
    baseline, method : (N,) array_like of float
        One value per character (or per ``unit``), the same items in the same order; items
        where either value is NaN (a failed decode's distance) are left out.
    unit : str
        What the items are (``"characters"``, ``"pairs"``).

    Returns
    -------
    Figure
        ``before``/``after`` the two means over the items kept, ``count`` those items,
        ``source`` ``"live"``.

    Raises
    ------
    ValueError
        When the two do not pair up (other lengths, not 1-D) or no item has both values.
    """
    a = np.asarray(baseline, dtype=np.float64)
    b = np.asarray(method, dtype=np.float64)
    change, lo, hi = paired_bootstrap(a, b)
    keep = ~(np.isnan(a) | np.isnan(b))
    before, after = float(a[keep].mean()), float(b[keep].mean())
    return Figure(before, after, change, lo, hi, int(keep.sum()), "live", unit)


def live_figure(live: Figure | PairedChange | float) -> Figure:
    """A lesson's live measurement as a :class:`Figure`: one from :func:`live_change`, a
    paired change (with its interval) or a bare change."""
    nan = float("nan")
    if isinstance(live, Figure):
        if live.source != "live":
            raise ValueError(f"a live figure must be measured live, got one from {live.source}")
        return live
    if isinstance(live, PairedChange):
        return Figure(nan, nan, live.mean_diff, live.lo, live.hi, live.count, "live")
    value = float(live)
    if not math.isfinite(value):
        raise ValueError(f"a live figure must be a finite number, got {live!r}")
    return Figure(nan, nan, value, nan, nan, 0, "live")


def _live_text(claim: Claim, lesson: str, figure: Figure) -> str:
    m = claim.metric
    where = f", {figure.count} {figure.unit}" if figure.count else ""
    means = (
        ""
        if math.isnan(figure.before)
        else f"{_value(m, figure.before)} → {_value(m, figure.after)}: "
    )
    return (
        f"{lesson}, {claim.lessons[lesson]}: {means}{_change(m, figure)} "
        f"(live{where}; {verdict(claim, figure)})"
    )


def _live_cell(claim: Claim, figures: Mapping[str, Figure]) -> str:
    if not figures:
        return "not measured here"
    return "<br>".join(_live_text(claim, lesson, figures[lesson]) for lesson in sorted(figures))


@dataclass(frozen=True)
class Board:
    """Rows of the scoreboard, drawn as a markdown table in a notebook.

    Attributes
    ----------
    claims : tuple of Claim
    paper, shipped : dict of str to Figure
        Claim key to the paper's and the shipped figure.
    live : dict of str to dict of str to Figure
        Claim key to the live figures measured, by lesson (``{"dpo": {"03": ...}}``).
    """

    claims: tuple[Claim, ...]
    paper: dict
    shipped: dict
    live: dict

    def markdown(self) -> str:
        lines = [
            (
                "| claim (paper) | lessons | compared | the paper | live, this run | "
                "shipped checkpoints [95 % interval] |"
            ),
            "|---|---|---|---|---|---|",
        ]
        for c in self.claims:
            lines.append(
                f"| {c.statement} | {', '.join(c.lessons)} | {c.comparison}, `{c.metric}` | "
                f"{_cell(c, self.paper[c.key], judge=False)} | "
                f"{_live_cell(c, self.live.get(c.key, {}))} | {_cell(c, self.shipped[c.key])} |"
            )
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        return self.markdown()

    def verdicts(self) -> dict[str, str]:
        """Claim key to the shipped figure's :func:`verdict`."""
        return {c.key: verdict(c, self.shipped[c.key]) for c in self.claims}


def _lesson_of(claims: tuple[Claim, ...], name: str) -> tuple[Claim, str]:
    """The claim and lesson a live figure keyed ``name`` (a lesson or a claim key) fills."""
    for c in claims:
        if name[:2] in c.lessons:
            return c, name[:2]
        if name == c.key:
            if len(c.lessons) != 1:
                raise ValueError(
                    f"claim {name!r} is filled by lessons {', '.join(c.lessons)}: "
                    "key its live figures by lesson"
                )
            return c, next(iter(c.lessons))
    raise KeyError(
        f"live figures for claims not on this board: {name!r} "
        f"(the board's claims: {', '.join(c.key for c in claims)})"
    )


#: What a lesson may pass as its live figure.
LiveFigure: TypeAlias = Figure | PairedChange | float


def _board(claims: tuple[Claim, ...], live: Mapping[str, LiveFigure]) -> Board:
    by_claim: dict[str, dict[str, Figure]] = {}
    for name, value in live.items():
        c, lesson = _lesson_of(claims, str(name))
        if lesson in by_claim.get(c.key, {}):
            raise ValueError(f"two live figures for lesson {lesson} of claim {c.key!r}")
        by_claim.setdefault(c.key, {})[lesson] = live_figure(value)
    return Board(
        claims,
        {c.key: c.paper_figure() for c in claims},
        {c.key: c.shipped() for c in claims},
        by_claim,
    )


def board(live: Mapping[str, LiveFigure] | None = None) -> Board:
    """Every claim: the paper, the shipped checkpoints and any live figures given.

    Parameters
    ----------
    live : mapping of str to Figure, PairedChange or float, optional
        A lesson (``"03"``), or the key of a claim one lesson fills (``"tokens"``), to a
        change measured now (in the claim's metric, method − baseline).
    """
    return _board(CLAIMS, dict(live or {}))


def row(lesson: str, live: LiveFigure | None = None) -> Board:
    """The row a lesson fills (``"04"``; or a claim's key), with its live figure.

    Parameters
    ----------
    lesson : str
        A lesson number (``"01"``, or the notebook's stem) or a claim key.
    live : Figure, PairedChange or float, optional
        The change the lesson measured, in the claim's metric (method − baseline):
        :func:`live_change` of its per-character values, a paired change or a bare number.
    """
    claims = claim(lesson)
    return _board(claims, {} if live is None else {lesson: live})


__all__ = [
    "CLAIMS",
    "Board",
    "Claim",
    "Figure",
    "board",
    "claim",
    "live_change",
    "live_figure",
    "row",
    "verdict",
]
