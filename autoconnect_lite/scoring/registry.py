"""Every metric the library reports, once: its name, label, unit, direction and format.

A :class:`Metric` says how one number is shown and which way is better. Reports
(:mod:`.reports`), the paper's tables (:mod:`autoconnect_lite.paper.tables`), the shipped
results (:mod:`autoconnect_lite.paper.shipped`) and the commands read it from
:data:`METRICS`, and their column sets are the named tuples below, so a new metric is one
entry here (and a tuple, if a table shows it).

Values are always stored in normalized units and fractions (DESIGN §4–§7); the unit says
only how a value is printed: ``"percent"`` is shown times 100, ``"points"`` are reward
parts.

Explained in lesson 03.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: How values of a unit are printed (format spec, and the factor applied first).
UNITS = {
    "percent": (".3f", 100.0),  # stored as a fraction, shown as the paper shows it
    "points": (".3f", 1.0),  # reward parts (DESIGN §5)
    "count": (".2f", 1.0),  # edit operations
    "fraction": (".3f", 1.0),  # in [0, 1], shown as it is
    "length": (".4g", 1.0),  # normalized units (DESIGN §1)
    "tokens": (".1f", 1.0),  # sequence lengths
    "ratio": (".3f", 1.0),  # one count over another
}


@dataclass(frozen=True)
class Metric:
    """One reported number.

    Attributes
    ----------
    name : str
        The key in reports, JSON summaries and tables (DESIGN §4–§7 names).
    label : str
        Column heading.
    unit : str
        One of :data:`UNITS`: how the value is printed.
    lower_is_better : bool or None
        The direction of improvement; None where neither is (a count ratio, best at 1).
    spec : str
        Format spec, the unit's unless given (e.g. ``".4f"``).
    """

    name: str
    label: str
    unit: str
    lower_is_better: bool | None
    spec: str = ""

    def __post_init__(self):
        if self.unit not in UNITS:
            raise ValueError(f"metric {self.name!r}: unknown unit {self.unit!r}, not in {UNITS}")

    @property
    def scale(self) -> float:
        """The factor a stored value is multiplied by when printed (100 for percent)."""
        return UNITS[self.unit][1]

    def format(self, value: float | None, missing: str = "n/a") -> str:
        """``value`` as tables print it; ``missing`` for None or NaN.

        Examples
        --------
        >>> METRICS["cd_j2j"].format(0.0123)
        '1.230'
        >>> METRICS["tree_edit_distance"].format(float("nan"))
        'n/a'
        """
        if value is None or math.isnan(value):
            return missing
        return format(self.scale * value, self.spec or UNITS[self.unit][0])


_ALL = (
    # DESIGN §4: skeleton metrics
    Metric("cd_j2j", "CD-J2J%", "percent", True),
    Metric("cd_j2b", "CD-J2B%", "percent", True),
    Metric("cd_b2b", "CD-B2B%", "percent", True),
    Metric("iou", "IoU%", "percent", False),
    Metric("precision", "Prec%", "percent", False),  # joint matching, and skinning (DESIGN §7)
    Metric("recall", "Rec%", "percent", False),
    Metric("tree_edit_distance", "TED", "count", True),
    Metric("hierarchical_jaccard", "HJS", "fraction", False),
    Metric("outside_rate", "outside%", "percent", True),
    Metric("joint_ratio", "joints/true", "ratio", None, ".4g"),
    # DESIGN §5: reward parts
    Metric("r_cd", "R_CD", "points", False),
    Metric("r_ted", "R_TED", "points", False),
    Metric("r_hjs", "R_HJS", "points", False),
    Metric("total", "Reward", "points", False),
    # DESIGN §7: skinning
    Metric("avg_l1", "avgL1", "length", True),
    Metric("avg_dist", "avgDist", "length", True),
    Metric("binding_error", "bindErr", "fraction", True, ".4f"),
    # decoding and sequences
    Metric("valid", "valid", "fraction", False, ".4g"),
    Metric("valid_rate", "valid", "fraction", False),
    Metric("not_a_tree_rate", "not tree", "fraction", True),
    Metric("mean_tokens", "tokens", "tokens", None),
    Metric("min_tokens", "min", "tokens", None),
    Metric("max_tokens", "max", "tokens", None),
    Metric("ratio_to_magic", "÷Magic", "ratio", None),
)
#: Every reported metric by name.
METRICS: dict[str, Metric] = {m.name: m for m in _ALL}

#: Rig metrics in table order (DESIGN §4–§5).
RIG_KEYS = (
    "cd_j2j",
    "cd_j2b",
    "cd_b2b",
    "iou",
    "precision",
    "recall",
    "tree_edit_distance",
    "hierarchical_jaccard",
    "r_cd",
    "r_ted",
    "r_hjs",
    "total",
)
#: The skinning metrics of DESIGN §7 (the keys of ``evaluate-skin --json`` and of
#: :class:`~autoconnect_lite.skinning.SkinningMetrics`).
SKIN_KEYS = ("precision", "recall", "avg_l1", "avg_dist")
#: DESIGN §7's skinning metrics and the course's binding error (the skinning tables).
SKIN_TABLE_KEYS = (*SKIN_KEYS, "binding_error")
#: Columns of the rigging comparison tables (Tables 1 and 4 plus what the course adds).
RIG_TABLE_KEYS = (*RIG_KEYS[:8], "total", "valid_rate", "not_a_tree_rate", "mean_tokens")
#: Columns of the tokenization table (Table 3).
TOKEN_TABLE_KEYS = ("mean_tokens", "ratio_to_magic", "min_tokens", "max_tokens")
#: Columns of the per-family table of ``evaluate-rig``.
FAMILY_KEYS = ("cd_j2j", "cd_j2b", "cd_b2b", "r_ted", "total", "outside_rate", "joint_ratio")
#: Rig metrics whose change between checkpoints is reported with a bootstrap interval.
RIG_CHANGE_KEYS = (
    "total",
    "cd_j2j",
    "r_cd",
    "r_ted",
    "r_hjs",
    "tree_edit_distance",
    "iou",
    "outside_rate",
)
#: Skinning metrics whose change between checkpoints is reported.
SKIN_CHANGE_KEYS = ("avg_l1", "avg_dist", "precision", "recall", "binding_error")

#: Shown in percent in tables (as the paper reports them); stored as fractions.
PERCENT_KEYS = frozenset(k for k, m in METRICS.items() if m.unit == "percent")
#: Metrics where a smaller value is better.
LOWER_IS_BETTER = frozenset(k for k, m in METRICS.items() if m.lower_is_better)


def metric(name: str) -> Metric:
    """The registered metric ``name``; a one-line ``KeyError`` naming the known ones."""
    try:
        return METRICS[name]
    except KeyError:
        raise KeyError(f"unknown metric {name!r}; known: {', '.join(METRICS)}") from None


def metric_label(name: str) -> str:
    """The column heading of ``name`` (the name itself for an unregistered key)."""
    return METRICS[name].label if name in METRICS else name


def format_value(name: str, value: float | None, missing: str = "n/a") -> str:
    """A value as tables print it: percent, points or plain; ``missing`` for NaN.

    Unregistered keys print with 4 significant digits.

    Examples
    --------
    >>> format_value("total", 4.25), format_value("avg_l1", 0.123456), format_value("x", 2.0)
    ('4.250', '0.1235', '2')
    """
    if name in METRICS:
        return METRICS[name].format(value, missing)
    if value is None or math.isnan(value):
        return missing
    return f"{value:.4g}"


def is_better(name: str, change: float) -> bool:
    """Whether a change of ``change`` in ``name``'s mean is an improvement (by its
    direction); a ``ValueError`` for a metric with no direction."""
    m = metric(name)
    if m.lower_is_better is None:
        raise ValueError(f"metric {name!r} has no better direction")
    return change < 0 if m.lower_is_better else change > 0


__all__ = [
    "FAMILY_KEYS",
    "LOWER_IS_BETTER",
    "METRICS",
    "PERCENT_KEYS",
    "RIG_CHANGE_KEYS",
    "RIG_KEYS",
    "RIG_TABLE_KEYS",
    "SKIN_CHANGE_KEYS",
    "SKIN_KEYS",
    "SKIN_TABLE_KEYS",
    "TOKEN_TABLE_KEYS",
    "UNITS",
    "Metric",
    "format_value",
    "is_better",
    "metric",
    "metric_label",
]
