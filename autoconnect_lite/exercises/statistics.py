"""Checks of lesson 07's exercises: RigFormer's level-embedded decoder input (the one the
lesson's Table 1 is decoded with), the paired bootstrap interval of a change of means, and
the verdict it supports.

- :func:`check_decoder_input`: ``my_decoder_input(token_table, position_table, level_table,
  tokens, level_ids, start)`` against :func:`autoconnect_lite.model.decoder_input` (the
  student's is what ``evaluate_rig_checkpoints(..., decoder_input=)`` runs the models with);
- :func:`check_paired_bootstrap`: ``my_paired_bootstrap(a, b, n, seed, confidence)`` against
  :func:`autoconnect_lite.scoring.reports.paired_bootstrap`;
- :func:`check_verdict`: ``my_verdict(key, mean_diff, lo, hi)`` against
  :meth:`autoconnect_lite.scoring.reports.PairedChange.verdict`.

Explained in lesson 07.
"""

from __future__ import annotations

import numpy as np
import torch

from ..model import decoder_input, load_checkpoint
from ..paths import checkpoint_dir
from ..scoring.reports import PairedChange, paired_bootstrap
from ..tokenizer import make_tokenizer
from .cases import zoo_character
from .checking import (
    Case,
    CheckResult,
    Exercise,
    as_array,
    compare_arrays,
    compare_named,
    run_cases,
)


def check_decoder_input(my_decoder_input) -> CheckResult:
    """Check ``my_decoder_input(token_table, position_table, level_table, tokens, level_ids,
    start) -> (B, T, d)`` on small tables (from position 0, a later start, one cached step,
    levels beyond the table, no level table) and on the shipped ``rigformer``'s own tables
    with a zoo skeleton's tokens."""
    gen = torch.Generator().manual_seed(0)

    def tables(vocab, length, levels, d):
        token, position = (
            torch.randn(vocab, d, generator=gen),
            torch.randn(length, d, generator=gen),
        )
        return token, position, None if levels == 0 else torch.randn(levels, d, generator=gen)

    small = tables(12, 40, 6, 8)
    model = load_checkpoint(checkpoint_dir("rigformer")).eval()
    tokenizer = make_tokenizer(model.config.tokenizer, model.config.bits)
    real = tokenizer.encode(zoo_character("quadruped", 4).skeleton)
    real = real[: model.config.max_len]
    with torch.no_grad():
        shipped = (
            model.token_emb.weight.clone(),
            model.pos_emb.weight.clone(),
            None if model.level_emb is None else model.level_emb.weight.clone(),
        )

    def ids(rows):
        return torch.tensor(rows, dtype=torch.long)

    inputs = [
        (
            "one sequence of 5 tokens from position 0, levels 0 to 2",
            small,
            ids([[1, 4, 7, 2, 9]]),
            ids([[0, 0, 1, 1, 2]]),
            0,
        ),
        (
            "a batch of 2 sequences of 3 tokens starting at position 5",
            small,
            ids([[3, 3, 8], [0, 11, 5]]),
            ids([[1, 2, 2], [0, 0, 3]]),
            5,
        ),
        (
            "one new token at position 17 (a cached decoding step)",
            small,
            ids([[6]]),
            ids([[4]]),
            17,
        ),
        (
            "levels 6 to 9, beyond the table of 6 levels (they read its last row)",
            small,
            ids([[2, 5, 7, 1]]),
            ids([[5, 6, 8, 9]]),
            0,
        ),
        (
            "no level table (a model without the level embedding)",
            tables(12, 40, 0, 8),
            ids([[1, 4, 7]]),
            ids([[0, 1, 2]]),
            2,
        ),
        (
            f"the shipped rigformer's tables, a zoo quadruped's {len(real)} tokens",
            shipped,
            ids([real]),
            ids([tokenizer.level_ids(real)]),
            0,
        ),
    ]
    cases = []
    for what, (token, position, level), tokens, levels, start in inputs:
        args = (token, position, level, tokens, levels, start)
        cases.append(Case(what, args, decoder_input(*args).numpy()))
    return run_cases(
        "Exercise 07.1 (the level-embedded decoder input)",
        my_decoder_input,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, atol=1e-5, what="(row, t, d)"),
        f"my_decoder_input equals model.decoder_input on {len(cases)} inputs (from position 0, "
        "a later start, a cached step, levels beyond the table, no level table, the shipped "
        "rigformer's tables).",
    )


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
        "Exercise 07.2 (the paired bootstrap)",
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
        "Exercise 07.3 (the verdict of an interval)",
        my_verdict,
        cases,
        compare,
        f"my_verdict agrees with PairedChange.verdict on {len(cases)} intervals (both "
        "directions of the metrics, intervals touching 0).",
    )


EXERCISES = (
    Exercise("07", "my_decoder_input", "the level-embedded decoder input", check_decoder_input),
    Exercise("07", "my_paired_bootstrap", "the paired bootstrap", check_paired_bootstrap),
    Exercise("07", "my_verdict", "the verdict of an interval", check_verdict),
)
