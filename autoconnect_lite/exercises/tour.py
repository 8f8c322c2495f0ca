"""Checks of lesson 00's exercises: the levels of a tree, and the skinning matrices of a pose.

- :func:`check_levels`: ``my_levels(parents)`` against :attr:`Skeleton.levels`;
- :func:`check_skinning_matrices`: ``my_skinning_matrices(skeleton, rotations)`` against
  :func:`autoconnect_lite.lbs.skinning_matrices` (DESIGN §7).

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..lbs import random_rotations, skinning_matrices
from .cases import random_tree, renumbered_zoo_skeletons, small_skeletons
from .checking import Case, CheckResult, Exercise, as_array, compare_arrays, run_cases, short


def check_levels(my_levels) -> CheckResult:
    """Check ``my_levels(parents) -> (J,) ints`` (the root at level 0, a child one level
    below its parent) on small trees, every zoo family and random trees, all renumbered so
    that children often come before their parents."""
    rng = np.random.default_rng(0)
    skeletons = small_skeletons()
    skeletons += [
        (f"a {family} ({sk.n_joints} joints, renumbered)", sk)
        for family, sk in renumbered_zoo_skeletons(rng)
    ]
    skeletons += [(f"a random tree of {n} joints", random_tree(rng, n)) for n in (2, 9, 40)]
    cases = [
        Case(f"{what}, root {sk.root}", (sk.parents.copy(),), sk.levels) for what, sk in skeletons
    ]

    def compare(got, expected, case):
        return compare_arrays(got, expected, what="joint")

    return run_cases(
        "Exercise 00.1 (levels from the parents array)",
        my_levels,
        cases,
        compare,
        f"my_levels matches Skeleton.levels on {len(cases)} trees (one joint, chains, stars, "
        "every zoo family, random trees; children numbered before their parents).",
    )


def check_skinning_matrices(my_skinning_matrices) -> CheckResult:
    """Check ``my_skinning_matrices(skeleton, rotations) -> (J, 4, 4)`` against
    :func:`~autoconnect_lite.lbs.skinning_matrices`: the rest pose, one turned joint, and
    random poses of small trees, zoo skeletons and random trees (renumbered)."""
    rng = np.random.default_rng(1)
    cases = []
    family, biped = renumbered_zoo_skeletons(rng, ["biped"])[0]
    identity = np.tile(np.eye(3), (biped.n_joints, 1, 1))
    cases.append(
        Case(
            f"the rest pose of a {family} (every R_j = I)",
            (biped, identity),
            skinning_matrices(biped, identity),
        )
    )
    for what, sk in small_skeletons():
        pose = random_rotations(sk.n_joints, rng)
        cases.append(Case(f"{what}, a random pose", (sk, pose), skinning_matrices(sk, pose)))
    for what, sk in [
        (f"a {f} (renumbered)", s)
        for f, s in renumbered_zoo_skeletons(rng, ["quadruped", "bird", "octopus"])
    ] + [("a random tree of 30 joints", random_tree(rng, 30))]:
        pose = random_rotations(sk.n_joints, rng)
        cases.append(Case(f"{what}, a random pose", (sk, pose), skinning_matrices(sk, pose)))

    def compare(got, expected, case):
        problem = compare_arrays(got, expected, atol=1e-8, what="joint, row, column")
        if problem is None:
            return None
        sk = case.args[0]
        a = as_array(got)
        if a.shape == expected.shape:
            j = int(np.argwhere(~np.isclose(a, expected, atol=1e-8).all(axis=(1, 2)))[0, 0])
            to_joint = np.tile(np.eye(4), (sk.n_joints, 1, 1))
            to_joint[:, :3, 3] = sk.joints
            if np.allclose(a, expected @ to_joint, atol=1e-8):
                problem += "; these are the world transforms G_j: M_j = G_j T(-p_j)"
            else:
                problem += (
                    f"; joint {j} (parent {sk.parents[j]}): expected M_{j} = "
                    f"{short(expected[j])}, got {short(a[j])}"
                )
        return problem

    return run_cases(
        "Exercise 00.2 (skinning matrices of a pose)",
        my_skinning_matrices,
        cases,
        compare,
        f"my_skinning_matrices matches lbs.skinning_matrices on {len(cases)} poses (the rest "
        "pose, one joint, chains numbered backwards, zoo skeletons, random trees).",
    )


EXERCISES = (
    Exercise("00", "my_levels", "levels from the parents array", check_levels),
    Exercise("00", "my_skinning_matrices", "skinning matrices of a pose", check_skinning_matrices),
)
