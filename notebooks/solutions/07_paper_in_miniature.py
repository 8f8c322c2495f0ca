"""Solutions of lesson 07's exercises (07_paper_in_miniature.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_decoder_input solutions/07_paper_in_miniature.py``.
"""

import numpy as np
import torch

from autoconnect_lite.paper.tables import LOWER_IS_BETTER


def my_decoder_input(token_table, position_table, level_table, tokens, level_ids, start=0):
    """E_token[tau_t] + E_position[start + t] + E_level[l_t], the levels clamped to the table."""
    positions = torch.arange(start, start + tokens.shape[1])
    x = token_table[tokens] + position_table[positions]  # (B, T, d) + (T, d)
    if level_table is not None:
        x = x + level_table[level_ids.clamp(max=len(level_table) - 1)]
    return x


def my_paired_bootstrap(a, b, n=10000, seed=0, confidence=0.95):
    """mean(b - a) and the percentile interval of the means of n resamples of the characters."""
    d = (b - a)[~(np.isnan(a) | np.isnan(b))]  # a character counts when both values exist
    rng = np.random.default_rng(seed)
    means = d[rng.integers(0, len(d), (n, len(d)))].mean(axis=1)  # one row per resample
    alpha = (1 - confidence) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return d.mean(), lo, hi


def my_verdict(key, mean_diff, lo, hi):
    """ "better"/"worse" when the interval excludes 0, by the metric's direction."""
    if not (lo > 0 or hi < 0):
        return "no clear change"
    improved = mean_diff < 0 if key in LOWER_IS_BETTER else mean_diff > 0
    return "better" if improved else "worse"
