"""The preference-pair rule of Auto-Connect §3.2 (DESIGN §6).

Of one input's candidate skeletons, every pair ``i < j`` is a preference pair
``(better, worse)`` unless both rewards are below ``threshold`` (both bad: nothing to learn)
or the rewards differ by no more than ``margin`` (too close to call).
:mod:`autoconnect_lite.dpo` re-exports :func:`preference_pairs`.

Explained in lesson 03 (the rule) and lesson 04 (its use in DPO).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def preference_pairs(
    rewards: Sequence[float], threshold: float = 3.0, margin: float = 0.5
) -> list[tuple[int, int]]:
    """Preference pairs among one input's candidates (DESIGN §6).

    Parameters
    ----------
    rewards : (N,) sequence of float
        Total rewards of the candidates (e.g. ``TopologyReward.total``), finite.
    threshold : float
        A pair is dropped when both rewards are ``< threshold`` (3 by default).
    margin : float
        A pair is dropped when ``|r_i - r_j| <= margin`` (0.5 by default), >= 0.

    Returns
    -------
    list of (int, int)
        ``(better, worse)`` candidate indices, for the kept pairs ``i < j`` in
        lexicographic order of ``(i, j)``.

    Examples
    --------
    >>> preference_pairs([4.6, 3.9, 2.1, 4.5])
    [(0, 1), (0, 2), (1, 2), (3, 1), (3, 2)]

    Explained in lesson 03.
    """
    r = np.asarray(rewards, dtype=np.float64)
    if r.ndim != 1:
        raise ValueError(f"rewards must be a 1-D sequence of numbers, got shape {r.shape}")
    bad = np.flatnonzero(~np.isfinite(r))
    if len(bad):
        raise ValueError(f"reward {bad[0]} is not finite ({r[bad[0]]!r})")
    threshold, margin = float(threshold), float(margin)
    if not math.isfinite(threshold):
        raise ValueError(f"threshold must be finite, got {threshold!r}")
    if not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
    pairs = []
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            if r[i] < threshold and r[j] < threshold:
                continue
            if abs(r[i] - r[j]) <= margin:
                continue
            pairs.append((i, j) if r[i] > r[j] else (j, i))
    return pairs
