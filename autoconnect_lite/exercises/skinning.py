"""Checks of lesson 05's exercises: the distance to a bone, the binding error of a top-k
joint selection, and the influence precision, recall and avg L1 (DESIGN §7).

- :func:`check_segment_distance`: ``my_segment_distance(x, a, b)`` against
  :func:`autoconnect_lite.skinning.geodesic.euclidean_distances` of a one-bone skeleton;
- :func:`check_top_k_binding_error`: ``my_top_k_binding_error(prob, weights, k)`` against
  :func:`~autoconnect_lite.skinning.evaluation.binding_error` of
  :func:`~autoconnect_lite.skinning.top_k_joints`;
- :func:`check_influence_scores`: ``my_influence_scores(pred, gt)`` against
  :func:`autoconnect_lite.skinning.skinning_metrics`.

Explained in lesson 05.
"""

from __future__ import annotations

import numpy as np

from ..skeleton import Skeleton
from ..skinning.evaluation import binding_error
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


def check_top_k_binding_error(my_top_k_binding_error) -> CheckResult:
    """Check ``my_top_k_binding_error(prob, weights, k) -> float`` on random
    probabilities, a k at least the number of joints, weights without influences, and a
    zoo character."""
    rng = np.random.default_rng(1)
    character = zoo_character("quadruped", 3)
    w_zoo = character.weights
    noisy = 0.6 * w_zoo + rng.uniform(0, 0.4, w_zoo.shape)  # a rough probability, no ties
    inputs = [
        ("a zoo quadruped, k 6, probabilities = its weights blurred by noise", noisy, w_zoo, 6),
        ("a zoo quadruped, k 2", noisy, w_zoo, 2),
        (
            "k = 6 of 4 joints (everything is selected)",
            rng.uniform(size=(30, 4)),
            _random_weights(rng, 30, 4),
            6,
        ),
        ("k = 1", rng.uniform(size=(40, 10)), _random_weights(rng, 40, 10), 1),
        (
            "no influence anywhere (all weights below 0.05)",
            rng.uniform(size=(20, 30)),
            np.full((20, 30), 1 / 30),
            3,
        ),
    ]
    for k in range(2):
        inputs.append(
            (
                f"random probabilities #{k + 1} (200 vertices, 25 joints, k 6)",
                rng.uniform(size=(200, 25)),
                _random_weights(rng, 200, 25),
                6,
            )
        )
    cases = [
        Case(what, (p, w, k), binding_error(top_k_joints(p, k), w)) for what, p, w, k in inputs
    ]

    def compare(got, expected, case):
        value = float(as_array(got))
        if np.isclose(value, expected, rtol=1e-9, atol=1e-12):
            return None
        gt = case.args[1] >= 0.05
        missed = round(expected * gt.sum())
        return (
            f"expected {expected:.6g} ({missed} of {int(gt.sum())} influences left out), "
            f"got {value:.6g}"
        )

    return run_cases(
        "Exercise 05.2 (the binding error of a top-k selection)",
        my_top_k_binding_error,
        cases,
        compare,
        f"my_top_k_binding_error equals binding_error(top_k_joints(prob, k), weights) on "
        f"{len(cases)} cases (a zoo character, k 1, k beyond the joints, no influences).",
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
    Exercise(
        "05",
        "my_top_k_binding_error",
        "the binding error of a top-k selection",
        check_top_k_binding_error,
    ),
    Exercise(
        "05", "my_influence_scores", "influence precision, recall, avg L1", check_influence_scores
    ),
)
