"""Evaluation reports: per-character metric rows, their means, a table and flat JSON.

A :class:`Report` holds one row of metrics per character (an id and a dict of floats). Its
summary is the mean of every metric over the set, written by :meth:`Report.to_json` as
ONE FLAT JSON object keyed as in DESIGN §4–§7 (``cd_j2j`` … ``total`` for rigs,
``precision``, ``recall``, ``avg_l1``, ``avg_dist`` for skinning) in normalized units, with
``count`` (and ``valid_rate`` when rows carry ``valid``) beside them. The printed table
shows percent where the paper does (Chamfer distances, IoU, precision, recall) and reward
parts as points, as the metric registry (:mod:`.registry`) says.

Failed predictions: :func:`skeleton_report_row` of ``None`` has reward parts 0 and raw
metrics NaN. A mean skips NaN values, so raw metrics are means over the predictions that
decoded, reward parts means over all, and ``valid_rate`` says how many decoded.

:func:`paired_bootstrap` gives a confidence interval for the change of a mean between two
reports over the same characters.

Explained in lesson 03; used by every later lesson and by ``evaluate-rig`` /
``evaluate-skin``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..runs import read_json, write_json
from ..skeleton import Skeleton
from .metrics import DEFAULT_TAU
from .registry import PERCENT_KEYS, RIG_KEYS, SKIN_KEYS, format_value, is_better, metric_label
from .reward import topology_reward


@dataclass(frozen=True)
class MetricRow:
    """The metrics of one character.

    Attributes
    ----------
    id : str
        Which character (e.g. ``"quadruped/1000003"``).
    values : dict of str to float
        Metric name to value, normalized units; NaN where a metric is undefined.
    """

    id: str
    values: dict[str, float] = field(default_factory=dict)


def _as_float(key: str, value) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"metric {key!r} must be a number, got {value!r}") from None
    if math.isinf(out):
        raise ValueError(f"metric {key!r} is infinite")
    return out


class Report:
    """Per-character metric rows and their means.

    Parameters
    ----------
    title : str
        Shown above the table.
    rows : iterable of MetricRow, optional

    Examples
    --------
    >>> rep = Report("demo")
    >>> rep.add("a", {"cd_j2j": 0.02, "total": 4.5})
    >>> rep.add("b", {"cd_j2j": 0.04, "total": 3.5})
    >>> rep.means()
    {'cd_j2j': 0.03, 'total': 4.0}
    """

    def __init__(self, title: str = "report", rows: Iterable[MetricRow] = ()):
        self.title = title
        self._rows: list[MetricRow] = []
        self._ids: set[str] = set()
        for row in rows:
            self.add(row.id, row.values)

    # ------------------------------------------------------------------ rows
    def add(self, id: str, values: Mapping[str, float]) -> None:
        """Append the row of character ``id``; ids are unique within a report."""
        id = str(id)
        if id in self._ids:
            raise ValueError(f"report {self.title!r} already has a row for {id!r}")
        self._rows.append(MetricRow(id, {str(k): _as_float(k, v) for k, v in values.items()}))
        self._ids.add(id)

    @property
    def rows(self) -> list[MetricRow]:
        """The rows, in the order they were added."""
        return list(self._rows)

    @property
    def ids(self) -> list[str]:
        """Character ids, in row order."""
        return [r.id for r in self._rows]

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def keys(self) -> list[str]:
        """Metric names present in any row: the known ones in table order, then the rest."""
        seen: dict[str, None] = {}
        for r in self._rows:
            seen.update(dict.fromkeys(r.values))
        order = [k for k in RIG_KEYS + SKIN_KEYS if k in seen]
        return list(dict.fromkeys(order + list(seen)))

    def column(self, key: str) -> np.ndarray:
        """(N,) values of ``key`` in row order; NaN where a row lacks it or it is undefined."""
        return np.asarray([r.values.get(key, math.nan) for r in self._rows], dtype=np.float64)

    # ------------------------------------------------------------------ summaries
    def means(self) -> dict[str, float]:
        """Mean of every metric over the rows where it is defined (NaN values skipped);
        NaN when it is defined nowhere."""
        out = {}
        for key in self.keys:
            col = self.column(key)
            col = col[~np.isnan(col)]
            out[key] = float(col.mean()) if len(col) else math.nan
        return out

    def summary(self, extra: Mapping[str, float | str] | None = None) -> dict[str, float | str]:
        """The flat summary that :meth:`to_json` writes: the means (``valid`` becomes
        ``valid_rate``), ``count``, and the ``extra`` entries (e.g. ``mean_tokens``,
        ``seconds_per_character``; numbers, or text for a setting such as ``refine``)."""
        out: dict[str, float | str] = {}
        for key, value in self.means().items():
            out["valid_rate" if key == "valid" else key] = value
        out["count"] = len(self)
        for key, setting in (extra or {}).items():  # a setting may be text (refine: snap)
            out[str(key)] = setting if isinstance(setting, str) else _as_float(key, setting)
        return out

    def to_json(
        self, path, extra: Mapping[str, float | str] | None = None
    ) -> dict[str, float | str]:
        """Write :meth:`summary` to ``path`` as one flat JSON object and return it.

        Values are in normalized units (not percent); an undefined mean is written as
        ``null``.
        """
        if len(self) == 0:
            raise ValueError(f"report {self.title!r} has no rows: nothing to summarize")
        summary = self.summary(extra)
        clean = {
            k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in summary.items()
        }
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, clean, allow_nan=False)
        return summary

    def rows_to_json(self, path, extra: Mapping | None = None) -> None:
        """Write every row (not just the means) to ``path``, for :meth:`from_rows_json`;
        ``extra`` entries (e.g. how the rows were made) go beside ``title`` and ``rows``."""
        rows = [
            {"id": r.id, **{k: (None if math.isnan(v) else v) for k, v in r.values.items()}}
            for r in self._rows
        ]
        data = {"title": self.title, "rows": rows, **(extra or {})}
        write_json(path, data, indent=None, allow_nan=False)

    @classmethod
    def from_rows_json(cls, path) -> Report:
        """Read a report written by :meth:`rows_to_json`."""
        path = Path(path)
        data = read_json(path, "report rows file")
        try:
            rows = data["rows"]
            title = str(data.get("title", path.stem))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"{path} is not a report rows file: {exc}") from None
        report = cls(title)
        for row in rows:
            if not isinstance(row, dict) or "id" not in row:
                raise ValueError(f"{path}: every row needs an 'id', got {row!r}")
            values = {k: (math.nan if v is None else v) for k, v in row.items() if k != "id"}
            report.add(row["id"], values)
        return report

    # ------------------------------------------------------------------ printing
    def table(self, per_character: bool = False, keys: Iterable[str] | None = None) -> str:
        """The report as a text table: one column per metric, the mean in the last row
        (and one row per character when ``per_character``)."""
        keys = list(keys) if keys is not None else self.keys
        means = self.means()
        id_width = max([len("mean")] + ([len(i) for i in self.ids] if per_character else []))
        widths = [max(len(metric_label(k)), 8) for k in keys]
        heads = [metric_label(k).rjust(w) for k, w in zip(keys, widths, strict=True)]
        header = "  ".join([" " * id_width] + heads)
        lines = [f"{self.title} ({len(self)} characters; % = percent, R_* = points)", header]

        def line(name, values):
            cells = [
                format_value(k, values.get(k, math.nan)).rjust(w)
                for k, w in zip(keys, widths, strict=True)
            ]
            return "  ".join([name.ljust(id_width)] + cells)

        if per_character:
            lines += [line(r.id, r.values) for r in self._rows]
            lines.append("-" * len(header))
        lines.append(line("mean", means))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def __repr__(self) -> str:
        return f"Report({self.title!r}, {len(self)} rows, keys={self.keys})"


def family_report(report: Report) -> Report:
    """One row per family: the means of a report's rows whose ids are ``family/seed``.

    Examples
    --------
    >>> rep = Report("demo")
    >>> rep.add("fish/1", {"cd_j2j": 0.02})
    >>> rep.add("fish/2", {"cd_j2j": 0.04})
    >>> rep.add("bird/3", {"cd_j2j": 0.01})
    >>> [(r.id, round(r.values["cd_j2j"], 3)) for r in family_report(rep).rows]
    [('fish', 0.03), ('bird', 0.01)]
    """
    groups: dict[str, Report] = {}
    for row in report.rows:
        family = row.id.split("/", 1)[0]
        groups.setdefault(family, Report(family)).add(row.id, row.values)
    out = Report(f"{report.title}, by family")
    for family, group in groups.items():
        out.add(family, group.means())
    return out


# ---------------------------------------------------------------------- rig rows
def skeleton_report_row(
    pred: Skeleton | None, gt: Skeleton, tau: float = DEFAULT_TAU
) -> dict[str, float]:
    """Every rig metric of one prediction: the keys of :data:`RIG_KEYS` plus ``valid``.

    Parameters
    ----------
    pred : Skeleton or None
        None for a prediction that failed to decode: reward parts 0, raw metrics NaN,
        ``valid`` 0.
    gt : Skeleton
    tau : float
        Joint matching threshold.

    Returns
    -------
    dict of str to float
        Normalized units.
    """
    return topology_reward(pred, gt, tau).as_dict()


def rig_report(
    items: Iterable[tuple[str, Skeleton | None, Skeleton]],
    title: str = "rig",
    tau: float = DEFAULT_TAU,
    progress: bool = False,
) -> Report:
    """A :class:`Report` of :func:`skeleton_report_row` for ``(id, pred, gt)`` items."""
    report = Report(title)
    for id, pred, gt in tqdm(list(items), desc=title, disable=not progress):
        report.add(id, skeleton_report_row(pred, gt, tau))
    return report


# ---------------------------------------------------------------------- paired bootstrap
def paired_values(a: Report, b: Report, key: str) -> tuple[np.ndarray, np.ndarray]:
    """The values of ``key`` in two reports over the same characters, aligned by id
    (in ``a``'s order). ValueError when the reports cover different characters."""
    if set(a.ids) != set(b.ids):
        only_a = sorted(set(a.ids) - set(b.ids))[:3]
        only_b = sorted(set(b.ids) - set(a.ids))[:3]
        raise ValueError(
            f"reports {a.title!r} and {b.title!r} cover different characters "
            f"(only in the first: {only_a}, only in the second: {only_b})"
        )
    col_b = dict(zip(b.ids, b.column(key), strict=True))
    return a.column(key), np.asarray([col_b[i] for i in a.ids], dtype=np.float64)


def paired_bootstrap(
    a, b, n: int = 10000, seed: int = 0, confidence: float = 0.95, key: str | None = None
) -> tuple[float, float, float]:
    """Change of a mean from ``a`` to ``b`` with a paired bootstrap confidence interval.

    Parameters
    ----------
    a, b : (N,) array_like of float, or Report
        Per-character values of one metric, the same characters in the same order; or two
        reports (then ``key`` names the metric and rows are aligned by id). Characters
        where either value is NaN (e.g. a failed decode's CD) are left out.
    n : int
        Bootstrap resamples of the characters.
    seed : int
        Seed of the resampling.
    confidence : float
        Coverage of the percentile interval (0.95 by default).
    key : str, optional
        The metric, when ``a`` and ``b`` are reports.

    Returns
    -------
    (mean_diff, lo, hi) : tuple of float
        ``mean(b - a)`` and the percentile interval of the resampled means.
    """
    if isinstance(a, Report) or isinstance(b, Report):
        if not (isinstance(a, Report) and isinstance(b, Report)) or key is None:
            raise ValueError("pass two reports and the key of the metric, or two arrays")
        a, b = paired_values(a, b, key)
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(
            f"paired values need two 1-D arrays of one length, got {a.shape}, {b.shape}"
        )
    if int(n) < 1:
        raise ValueError(f"n must be at least 1 resample, got {n}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    keep = ~(np.isnan(a) | np.isnan(b))
    d = (b - a)[keep]
    if len(d) == 0:
        raise ValueError("no character has both values defined: nothing to compare")
    rng = np.random.default_rng(seed)
    means = np.empty(int(n))
    chunk = max(1, 2_000_000 // len(d))
    for start in range(0, int(n), chunk):
        stop = min(int(n), start + chunk)
        means[start:stop] = d[rng.integers(0, len(d), (stop - start, len(d)))].mean(axis=1)
    alpha = (1 - confidence) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return float(d.mean()), float(lo), float(hi)


def paired_change(
    a,
    b,
    n: int = 10000,
    seed: int = 0,
    confidence: float = 0.95,
    key: str | None = None,
    relative: bool = False,
) -> dict[str, float]:
    """One paired change as every comparison stores it: ``mean_change``, ``low``, ``high``
    (:func:`paired_bootstrap`) and, with ``relative``, ``relative_change``,
    ``relative_low``, ``relative_high`` (:func:`paired_relative_change`).

    Parameters
    ----------
    a, b, n, seed, confidence, key
        As in :func:`paired_bootstrap` (two reports and ``key``, or two arrays).
    relative : bool
        Also the change as a fraction of ``a``'s mean.

    Returns
    -------
    dict of str to float

    Examples
    --------
    >>> paired_change([1.0, 2.0], [2.0, 3.0], n=100)
    {'mean_change': 1.0, 'low': 1.0, 'high': 1.0}
    """
    if isinstance(a, Report) and isinstance(b, Report) and key is not None:
        a, b = paired_values(a, b, key)
    diff, lo, hi = paired_bootstrap(a, b, n=n, seed=seed, confidence=confidence)
    out = {"mean_change": diff, "low": lo, "high": hi}
    if relative:
        rel, rlo, rhi = paired_relative_change(a, b, n=n, seed=seed, confidence=confidence)
        out.update(relative_change=rel, relative_low=rlo, relative_high=rhi)
    return out


@dataclass(frozen=True)
class PairedChange:
    """The change of one metric's mean from a baseline to another method, paired by character.

    Attributes
    ----------
    baseline, method, key : str
    mean_diff, lo, hi : float
        ``mean(method - baseline)`` and its paired bootstrap confidence interval.
    count : int
        Characters where both values are defined (for a stored comparison, the characters
        it evaluated).
    """

    baseline: str
    method: str
    key: str
    mean_diff: float
    lo: float
    hi: float
    count: int

    @classmethod
    def from_entry(
        cls, baseline: str, method: str, key: str, entry: Mapping, count: int
    ) -> PairedChange:
        """From the stored form of :func:`paired_change` (``mean_change``, ``low``, ``high``)."""
        return cls(
            baseline,
            method,
            key,
            float(entry["mean_change"]),
            float(entry["low"]),
            float(entry["high"]),
            int(count),
        )

    @property
    def excludes_zero(self) -> bool:
        """The interval lies entirely on one side of 0."""
        return self.lo > 0 or self.hi < 0

    def verdict(self) -> str:
        """``"better"`` or ``"worse"`` when the interval excludes 0 (by the metric's
        direction in the metric registry), else ``"no clear change"``."""
        if not self.excludes_zero:
            return "no clear change"
        return "better" if is_better(self.key, self.mean_diff) else "worse"

    def __str__(self) -> str:
        scale, unit = (100, " % points") if self.key in PERCENT_KEYS else (1, "")
        return (
            f"{self.method} - {self.baseline}, {self.key}: {scale * self.mean_diff:+.4f}{unit} "
            f"[{scale * self.lo:+.4f}, {scale * self.hi:+.4f}] over {self.count} characters: "
            f"{self.verdict()}"
        )


def paired_relative_change(
    a, b, n: int = 10000, seed: int = 0, confidence: float = 0.95
) -> tuple[float, float, float]:
    """Relative change of a mean from ``a`` to ``b``, ``mean(b) / mean(a) - 1``, with a
    paired bootstrap interval (the same characters resampled for both means).

    For claims such as "L1 at least 15 % lower": the interval's upper end below -0.15.

    Parameters
    ----------
    a, b : (N,) array_like of float
        Per-character values, the same characters in the same order (pairs with a NaN are
        left out); ``mean(a)`` must not be 0.
    n, seed, confidence
        As in :func:`paired_bootstrap`.

    Returns
    -------
    (relative_change, lo, hi) : tuple of float

    Examples
    --------
    >>> change, lo, hi = paired_relative_change([1.0, 2.0, 3.0], [0.5, 1.0, 1.5])
    >>> round(change, 6), round(lo, 6), round(hi, 6)
    (-0.5, -0.5, -0.5)
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(
            f"paired values need two 1-D arrays of one length, got {a.shape}, {b.shape}"
        )
    keep = ~(np.isnan(a) | np.isnan(b))
    a, b = a[keep], b[keep]
    if len(a) == 0 or a.mean() == 0:
        raise ValueError("a relative change needs characters with a baseline mean other than 0")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(a), (int(n), len(a)))
    ratios = b[idx].mean(axis=1) / a[idx].mean(axis=1) - 1
    alpha = (1 - confidence) / 2
    lo, hi = np.nanquantile(ratios, [alpha, 1 - alpha])
    return float(b.mean() / a.mean() - 1), float(lo), float(hi)
