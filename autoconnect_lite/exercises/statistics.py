"""Checks of lesson 07's exercises: the paired bootstrap interval of a change of means, and
the verdict it supports.

- :func:`check_paired_bootstrap`: ``my_paired_bootstrap(a, b, n, seed, confidence)`` against
  :func:`autoconnect_lite.scoring.reports.paired_bootstrap`;
- :func:`check_verdict`: ``my_verdict(key, mean_diff, lo, hi)`` against
  :meth:`autoconnect_lite.scoring.reports.PairedChange.verdict`.

Explained in lesson 07.
"""

from __future__ import annotations

import numpy as np

from ..scoring.reports import PairedChange, paired_bootstrap
from .checking import Case, CheckResult, Exercise, as_array, compare_named, run_cases


def check_paired_bootstrap(my_paired_bootstrap) -> CheckResult:
    """Check ``my_paired_bootstrap(a, b, n, seed, confidence) -> (mean_diff, lo, hi)`` on
    per-character values of two methods: correlated, with NaNs, constant differences, one
    character, another confidence."""
    rng = np.random.default_rng(0)
    base = rng.uniform(2, 5, 32)
    with_nan_a, with_nan_b = base.copy(), base + rng.normal(0.1, 0.2, 32)
    with_nan_a[[3, 17]] = np.nan
    with_nan_b[[17, 25]] = np.nan
    inputs = [
        (
            "32 characters, b = a + a small noisy gain (strongly paired)",
            base,
            base + rng.normal(0.05, 0.1, 32),
            2000,
            0,
            0.95,
        ),
        (
            "NaN for characters 3 and 17 in a, 17 and 25 in b (left out)",
            with_nan_a,
            with_nan_b,
            2000,
            1,
            0.95,
        ),
        ("every difference 0.25 (the interval is a point)", base, base + 0.25, 1000, 2, 0.95),
        ("one character", base[:1], base[:1] + 1.0, 500, 3, 0.95),
        ("90 % confidence", base, base + rng.normal(0, 0.3, 32), 2000, 4, 0.90),
        (
            "256 characters, independent values",
            rng.uniform(0, 5, 256),
            rng.uniform(0, 5, 256),
            3000,
            5,
            0.95,
        ),
    ]
    cases = [
        Case(what, (a, b, n, seed, c), paired_bootstrap(a, b, n=n, seed=seed, confidence=c))
        for what, a, b, n, seed, c in inputs
    ]

    def compare(got, expected, case):
        problem = compare_named(got, expected, ("mean_diff", "lo", "hi"))
        if problem is None:
            return None
        values = [float(as_array(v)) for v in got]
        if len(values) != 3:
            return problem
        width, yours = expected[2] - expected[1], values[2] - values[1]
        if yours > 1.5 * width > 0:
            problem += (
                " (much wider than the paired interval: resample the differences "
                "b - a, one index per character for both methods)"
            )
        elif np.isclose(values[0], expected[0]) and abs(yours - width) < 0.3 * width:
            problem += (
                " (close: draw every resample from rng = np.random.default_rng(seed) with "
                "rng.integers(0, N, (n, N)) to draw the same ones)"
            )
        return problem

    return run_cases(
        "Exercise 07.1 (the paired bootstrap)",
        my_paired_bootstrap,
        cases,
        compare,
        f"my_paired_bootstrap equals scoring.reports.paired_bootstrap on {len(cases)} "
        "comparisons (paired gains, NaNs, constant differences, one character, 90 %).",
    )


def check_verdict(my_verdict) -> CheckResult:
    """Check ``my_verdict(key, mean_diff, lo, hi) -> str``: ``"better"``, ``"worse"`` or
    ``"no clear change"``, for metrics where higher or lower is better."""
    inputs = [
        ("total", 0.12, 0.03, 0.21),
        ("total", -0.12, -0.21, -0.03),
        ("total", 0.05, -0.02, 0.12),
        ("cd_j2j", -0.004, -0.006, -0.002),
        ("cd_j2j", 0.004, 0.002, 0.006),
        ("tree_edit_distance", -1.1, -1.6, -0.5),
        ("iou", -0.02, -0.03, -0.01),
        ("avg_l1", 0.01, -0.01, 0.03),
        ("total", 0.1, 0.0, 0.2),
        ("cd_b2b", -0.001, -0.002, 0.0),
        ("recall", 0.0, 0.0, 0.0),
    ]
    cases = [
        Case(
            f"{key}: mean change {d:+g}, interval [{lo:+g}, {hi:+g}]",
            (key, d, lo, hi),
            PairedChange("baseline", "method", key, d, lo, hi, 100).verdict(),
        )
        for key, d, lo, hi in inputs
    ]

    def compare(got, expected, case):
        return None if got == expected else f"expected {expected!r}, got {got!r}"

    return run_cases(
        "Exercise 07.2 (the verdict of an interval)",
        my_verdict,
        cases,
        compare,
        f"my_verdict agrees with PairedChange.verdict on {len(cases)} intervals (both "
        "directions of the metrics, intervals touching 0).",
    )


EXERCISES = (
    Exercise("07", "my_paired_bootstrap", "the paired bootstrap", check_paired_bootstrap),
    Exercise("07", "my_verdict", "the verdict of an interval", check_verdict),
)
