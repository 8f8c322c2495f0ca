"""Checks of lesson 03's exercises: the joint-to-bone Chamfer distance, the 5-point reward
and the preference-pair rule (DESIGN §4–§6).

- :func:`check_cd_j2b`: ``my_cd_j2b(pred, gt)`` against :func:`autoconnect_lite.metrics.cd_j2b`;
- :func:`check_reward`: ``my_reward(pred, gt)`` against the total of
  :func:`autoconnect_lite.reward.topology_reward` (:func:`library_reward`, also what the
  lesson's later cells rank candidates by until ``my_reward`` is written);
- :func:`check_preference_pairs`: ``my_preference_pairs(rewards, threshold, margin)``
  against :func:`autoconnect_lite.dpo.pairs.preference_pairs`.

Explained in lesson 03.
"""

from __future__ import annotations

import numpy as np

from ..dpo.pairs import preference_pairs
from ..scoring.metrics import cd_j2b
from ..scoring.perturb import Perturbation
from ..scoring.reward import topology_reward
from ..skeleton import Skeleton
from .cases import random_tree, star, zoo_skeleton
from .checking import Case, CheckResult, Exercise, compare_numbers, run_cases, short


def _prediction_pairs() -> list[tuple[str, Skeleton | None, Skeleton]]:
    """(what, prediction, ground truth): the lesson's biped and its typical mistakes."""
    gt = zoo_skeleton("biped", 7)
    rng = np.random.default_rng(0)
    single = Skeleton([[0.0, 0.0, 0.0]], [-1])
    return [
        ("the ground truth against itself", gt, gt),
        ("every joint jittered by 1 cm", Perturbation(jitter=0.01, seed=1).apply(gt), gt),
        (
            "jittered by 12 cm (Chamfer distances beyond 10 %)",
            Perturbation(jitter=0.12, seed=2).apply(gt),
            gt,
        ),
        (
            "the left hand hung from the chest",
            Perturbation(reattach=("hand_l", "spine_2")).apply(gt),
            gt,
        ),
        (
            "the left arm dropped, 3 spurious joints",
            Perturbation(drop="arm_l_1", spurious=3, seed=3).apply(gt),
            gt,
        ),
        ("a one-joint prediction", single, gt),
        ("a one-joint ground truth", gt, single),
        ("a star against a random tree", star(6), random_tree(rng, 12)),
        ("two random trees", random_tree(rng, 20), random_tree(rng, 15)),
    ]


def check_cd_j2b(my_cd_j2b) -> CheckResult:
    """Check ``my_cd_j2b(pred, gt) -> float`` on the lesson's biped, its mistakes, one-joint
    skeletons (no bones: sampled by their joints) and random trees."""
    cases = [Case(what, (p, g), cd_j2b(p, g)) for what, p, g in _prediction_pairs()]

    def compare(got, expected, case):
        problem = compare_numbers(got, expected)
        if problem is not None and np.isclose(float(got), 2 * expected):
            problem += " (twice the answer: CD-J2B is the mean of the two directions)"
        return problem

    return run_cases(
        "Exercise 03.2 (CD-J2B)",
        my_cd_j2b,
        cases,
        compare,
        f"my_cd_j2b equals metrics.cd_j2b on {len(cases)} pairs of skeletons (identical, "
        "jittered, rewired, one joint, random trees).",
    )


def library_reward(pred: Skeleton | None, gt: Skeleton) -> float:
    """The library's reward with the exercise's signature: ``topology_reward(pred,
    gt).total``, what lesson 03's later cells rank candidates by while ``my_reward`` is
    the stub."""
    return topology_reward(pred, gt).total


def check_reward(my_reward) -> CheckResult:
    """Check ``my_reward(pred, gt) -> float`` (the total, 0 … 5; 0 for ``pred=None``)."""
    pairs = _prediction_pairs()
    pairs.insert(1, ("a prediction that failed to decode (None)", None, pairs[0][2]))
    cases = [Case(what, (p, g), topology_reward(p, g)) for what, p, g in pairs]

    def compare(got, expected, case):
        problem = compare_numbers(got, expected.total)
        if problem is None:
            return None
        return (
            f"{problem}; the parts are r_cd {expected.r_cd:.4f} (CD-J2J {expected.cd_j2j:.4f}, "
            f"CD-J2B {expected.cd_j2b:.4f}, CD-B2B {expected.cd_b2b:.4f}), r_ted "
            f"{expected.r_ted:.4f} (TED {expected.tree_edit_distance:g}), r_hjs "
            f"{expected.r_hjs:.4f}"
        )

    return run_cases(
        "Exercise 03.1 (the 5-point reward)",
        my_reward,
        cases,
        compare,
        f"my_reward equals topology_reward(...).total on {len(cases)} predictions (perfect, "
        "failed, jittered beyond 10 %, rewired, one joint, random trees).",
    )


def check_preference_pairs(my_preference_pairs) -> CheckResult:
    """Check ``my_preference_pairs(rewards, threshold, margin) -> list of (better, worse)``
    on the lessons' examples, the boundaries of the rule and random candidate sets."""
    rng = np.random.default_rng(2)
    inputs = [
        ("the lesson's [4.6, 3.9, 2.1, 4.5]", [4.6, 3.9, 2.1, 4.5], 3.0, 0.5),
        ("[3.2, 4.1, 2.5, 3.4]", [3.2, 4.1, 2.5, 3.4], 3.0, 0.5),
        ("one reward exactly at the threshold: [3.0, 2.0]", [3.0, 2.0], 3.0, 0.5),
        ("a gap exactly at the margin: [4.0, 3.5]", [4.0, 3.5], 3.0, 0.5),
        ("both below the threshold: [2.9, 1.0]", [2.9, 1.0], 3.0, 0.5),
        ("equal rewards: [4.0, 4.0, 4.0]", [4.0, 4.0, 4.0], 3.0, 0.5),
        ("one candidate: [4.2]", [4.2], 3.0, 0.5),
        ("no candidates: []", [], 3.0, 0.5),
        ("threshold 2, margin 0: [2.5, 2.5, 1.0, 2.25]", [2.5, 2.5, 1.0, 2.25], 2.0, 0.0),
    ]
    for k in range(4):
        rewards = np.round(rng.uniform(0, 5, size=6), 2).tolist()
        inputs.append((f"random rewards #{k + 1}: {rewards}", rewards, 3.0, 0.5))
    cases = [Case(what, (r, t, m), preference_pairs(r, t, m)) for what, r, t, m in inputs]

    def compare(got, expected, case):
        got = [tuple(int(i) for i in pair) for pair in got]
        if got == expected:
            return None
        missing = [p for p in expected if p not in got]
        extra = [p for p in got if p not in expected]
        if not missing and not extra:
            return f"the right pairs in another order: expected {expected}, got {got}"
        return f"expected {short(expected)}, got {short(got)}; missing {missing}, not pairs {extra}"

    return run_cases(
        "Exercise 03.3 (the preference-pair rule)",
        my_preference_pairs,
        cases,
        compare,
        f"my_preference_pairs gives dpo.preference_pairs on {len(cases)} candidate sets "
        "(rewards at the threshold, gaps at the margin, ties, one or no candidate, random).",
    )


EXERCISES = (
    Exercise("03", "my_reward", "the 5-point reward", check_reward),
    Exercise("03", "my_cd_j2b", "CD-J2B", check_cd_j2b),
    Exercise("03", "my_preference_pairs", "the preference-pair rule", check_preference_pairs),
)
