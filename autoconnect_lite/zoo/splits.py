"""Training / validation / test split of zoo seeds (DESIGN §9).

Zoo seeds below :data:`VAL_SEED_START` are for training, seeds from it up to
:data:`TEST_SEED_START` for validation (losses, model selection), and seeds from
:data:`TEST_SEED_START` up are the test split, on which nothing is ever trained or tuned. Dataset builders of
training recipes call :func:`check_training_seeds` before they generate anything.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

#: The first seed of the validation split.
VAL_SEED_START = 900_000
#: The first seed of the test split.
TEST_SEED_START = 1_000_000


def check_seed(seed) -> int:
    """``seed`` as an int; ``ValueError`` unless it is a non-negative integer."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"a zoo seed must be a non-negative integer, got {seed!r}")
    if seed < 0:
        raise ValueError(f"a zoo seed must be a non-negative integer, got {seed}")
    return int(seed)


def check_training_seeds(seeds: Iterable[int]) -> list[int]:
    """Refuse test-split seeds in a training or tuning recipe.

    Parameters
    ----------
    seeds : iterable of int
        The zoo seeds a training recipe is about to use.

    Returns
    -------
    list of int
        The seeds, checked.

    Raises
    ------
    ValueError
        When a seed is negative, not an integer, or ``>= TEST_SEED_START`` (naming it).
    """
    out = [check_seed(s) for s in seeds]
    bad = [s for s in out if s >= TEST_SEED_START]
    if bad:
        raise ValueError(
            f"zoo seed {bad[0]} is in the test split (seeds >= {TEST_SEED_START:,}); "
            f"training and tuning may only use seeds below it ({len(bad)} such seed(s))"
        )
    return out
