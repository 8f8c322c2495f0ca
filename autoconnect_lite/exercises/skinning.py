"""Checks of lesson 05's exercises: the distance to a bone, the bone probability module's
top-k joint selection, and the influence precision, recall and avg L1 (DESIGN §7).

- :func:`check_segment_distance`: ``my_segment_distance(x, a, b)`` against
  :func:`autoconnect_lite.skinning.geodesic.euclidean_distances` of a one-bone skeleton;
- :func:`check_select_joints`: ``my_select_joints(prob, k)`` against
  :func:`~autoconnect_lite.skinning.top_k_joints`, the bone probability module's selection
  (the joints lesson 05 then skins with, the student's once written);
- :func:`check_influence_scores`: ``my_influence_scores(pred, gt)`` against
  :func:`autoconnect_lite.skinning.skinning_metrics`.

Explained in lesson 05.
"""

from __future__ import annotations

import numpy as np

from ..skeleton import Skeleton
from ..skinning.geodesic import euclidean_distances
from ..skinning.metrics import skinning_metrics
from ..skinning.model import top_k_joints
from .cases import chain, zoo_character
from .checking import (
    Case,
    CheckResult,
    Exercise,
    as_array,
    compare_arrays,
    compare_named,
    run_cases,
)


def check_segment_distance(my_segment_distance) -> CheckResult:
    """Check ``my_segment_distance(x, a, b) -> (N,)``: points beyond either end, on the
    segment, and a segment of length 0."""
    rng = np.random.default_rng(0)
    a, b = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    inputs = [
        (
            "points beside, above and below the bone from (0,0,0) to (0,0,1)",
            np.array([[1.0, 0, 0.5], [0, 0, 2.0], [0, 3.0, -1.0], [0.5, 0.5, 1.0]]),
            a,
            b,
        ),
        ("points on the bone", np.array([[0, 0, 0.0], [0, 0, 0.25], [0, 0, 1.0]]), a, b),
        ("a bone of length 0 (a == b)", rng.normal(size=(5, 3)), b, b.copy()),
    ]
    for k in range(3):
        inputs.append(
            (
                f"200 random points, random bone #{k + 1}",
                2 * rng.normal(size=(200, 3)),
                rng.normal(size=3),
                rng.normal(size=3),
            )
        )
    cases = [
        Case(what, (x, s, e), euclidean_distances(x, Skeleton([s, e], [-1, 0]))[:, 0])
        for what, x, s, e in inputs
    ]
    return run_cases(
        "Exercise 05.1 (the distance to a bone)",
        my_segment_distance,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, atol=1e-9, what="point"),
        f"my_segment_distance equals the library's handle distance on {len(cases)} sets of "
        "points (beyond both ends, on the bone, a bone of length 0, random).",
    )


def _random_weights(rng: np.random.Generator, n_vertices: int, n_joints: int) -> np.ndarray:
    """Rows of 1–4 random influences summing to 1."""
    w = np.zeros((n_vertices, n_joints))
    for v in range(n_vertices):
        joints = rng.choice(
            n_joints, size=int(rng.integers(1, min(4, n_joints) + 1)), replace=False
        )
        w[v, joints] = rng.dirichlet(np.ones(len(joints)))
    return w


def check_select_joints(my_select_joints) -> CheckResult:
    """Check ``my_select_joints(prob, k) -> (V, min(k, J))`` joint indices, most probable
    first, against :func:`~autoconnect_lite.skinning.top_k_joints` on a zoo character's
    blurred weights, k 1, k at least the number of joints, and random probabilities."""
    rng = np.random.default_rng(1)
    character = zoo_character("quadruped", 3)
    noisy = 0.6 * character.weights + rng.uniform(0, 0.4, character.weights.shape)  # no ties
    inputs = [
        ("a zoo quadruped, k 6, probabilities = its weights blurred by noise", noisy, 6),
        ("a zoo quadruped, k 2", noisy, 2),
        ("k = 6 of 4 joints (every joint is selected)", rng.uniform(size=(30, 4)), 6),
        ("k = 1 (the most probable joint alone)", rng.uniform(size=(40, 10)), 1),
        ("random probabilities (200 vertices, 25 joints, k 6)", rng.uniform(size=(200, 25)), 6),
    ]
    cases = [Case(what, (p, k), top_k_joints(p, k)) for what, p, k in inputs]

    def compare(got, expected, case):
        problem = compare_arrays(got, expected, what="(vertex, rank)")
        if problem is None or np.shape(got) != expected.shape:
            return problem
        got = as_array(got)
        same_sets = all(
            set(a) == set(b) for a, b in zip(got.tolist(), expected.tolist(), strict=False)
        )
        if same_sets:
            problem += " (the right joints in another order: most probable first)"
        return problem

    return run_cases(
        "Exercise 05.2 (the module's top-k selection)",
        my_select_joints,
        cases,
        compare,
        f"my_select_joints selects the joints top_k_joints selects, in its order, on "
        f"{len(cases)} probability matrices (a zoo character, k 1, k beyond the joints, random).",
    )


def check_influence_scores(my_influence_scores) -> CheckResult:
    """Check ``my_influence_scores(pred, gt) -> (precision, recall, avg_l1)`` on the
    lesson's two vertices, weights exactly at 0.05, a prediction with no influence and a
    zoo character."""
    rng = np.random.default_rng(2)
    character = zoo_character("biped", 7)
    w = character.weights
    rough = np.abs(w + rng.normal(0, 0.05, w.shape))
    rough /= rough.sum(axis=1, keepdims=True)
    inputs = [
        (
            "the lesson's two vertices",
            np.array([[0.90, 0.10, 0.00], [0.02, 0.48, 0.50]]),
            np.array([[1.00, 0.00, 0.00], [0.00, 0.60, 0.40]]),
        ),
        (
            "weights exactly 0.05 (an influence: >= 0.05)",
            np.array([[0.05, 0.95, 0.0], [0.0, 0.95, 0.05]]),
            np.array([[0.05, 0.90, 0.05], [0.0, 1.0, 0.0]]),
        ),
        (
            "a prediction with no influence (every weight 1/30): precision 1 by convention",
            np.full((5, 30), 1 / 30),
            _random_weights(rng, 5, 30),
        ),
        ("a zoo biped, its weights with noise", rough, w),
        ("random weights", _random_weights(rng, 100, 12), _random_weights(rng, 100, 12)),
    ]
    cases = []
    for what, pred, gt in inputs:
        n_joints = gt.shape[1]
        m = skinning_metrics(pred, gt, np.zeros((len(gt), 3)), chain(n_joints), n_poses=1)
        cases.append(Case(what, (pred, gt), np.array([m.precision, m.recall, m.avg_l1])))

    return run_cases(
        "Exercise 05.3 (influence precision, recall, avg L1)",
        my_influence_scores,
        cases,
        lambda got, expected, case: compare_named(got, expected, ("precision", "recall", "avg_l1")),
        f"my_influence_scores equals skinning_metrics on {len(cases)} weight matrices (the "
        "lesson's, weights exactly 0.05, no predicted influence, a zoo biped, random).",
    )


EXERCISES = (
    Exercise("05", "my_segment_distance", "the distance to a bone", check_segment_distance),
    Exercise("05", "my_select_joints", "the module's top-k selection", check_select_joints),
    Exercise(
        "05", "my_influence_scores", "influence precision, recall, avg L1", check_influence_scores
    ),
)
