"""Checks of lesson 04's exercises: the reward-weighted DPO loss from log-probabilities
(DESIGN §6), the term that trains the lesson's live post-training run, and its gradient with
respect to a pair's margin.

- :func:`check_dpo_loss`: ``my_dpo_loss(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad,
  beta)`` against :func:`autoconnect_lite.dpo.reward_weighted_dpo_loss`, in value and in its
  gradients with respect to the policy's log-probabilities (the student's loss is the DPO
  term of ``post_train(..., dpo_term=)``, so it must be differentiable torch);
- :func:`check_margin_gradient`: ``my_margin_gradient(margin, gap, beta)`` against
  autograd through the same loss.

Explained in lesson 04.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

from ..dpo.losses import reward_weighted_dpo_loss
from .checking import (
    Case,
    CheckResult,
    Exercise,
    compare_arrays,
    compare_numbers,
    run_cases,
    short,
)


def _value_and_gradients(loss, pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta):
    """``loss`` on copies of the policy's log-probabilities that require gradients: (its
    value, d/d pol_good, d/d pol_bad), or what ``loss`` returned when it is not a tensor
    with a gradient (None, a float ...), for the comparison to name."""
    good = pol_good.detach().clone().requires_grad_(True)
    bad = pol_bad.detach().clone().requires_grad_(True)
    out = loss(good, bad, ref_good, ref_bad, r_good, r_bad, beta)
    if not isinstance(out, torch.Tensor) or out.numel() != 1 or not out.requires_grad:
        return out
    grads = torch.autograd.grad(out.sum(), [good, bad], allow_unused=True)
    return tuple(
        [float(out)] + [np.zeros(len(pol_good)) if g is None else g.detach().numpy() for g in grads]
    )


def check_dpo_loss(my_dpo_loss) -> CheckResult:
    """Check ``my_dpo_loss(...) -> scalar tensor`` ((P,) float64 tensors in) on the lesson's
    two pairs, a policy equal to its reference, very confident pairs and random batches: its
    value, and its gradients with respect to ``pol_good`` and ``pol_bad`` (what training
    follows)."""
    rng = np.random.default_rng(0)
    lesson = (
        [-50.0, -80.0],
        [-60.0, -78.0],
        [-52.0, -80.0],
        [-58.0, -80.0],
        [4.2, 3.6],
        [2.0, 3.0],
    )
    inputs = [
        ("the lesson's two pairs, beta 0.3", lesson, 0.3),
        ("the same pairs, beta 1", lesson, 1.0),
        (
            "the policy equals the reference (every margin 0)",
            (
                [-40.0, -90.0, -61.0],
                [-45.0, -70.0, -66.0],
                [-40.0, -90.0, -61.0],
                [-45.0, -70.0, -66.0],
                [4.5, 3.9, 3.2],
                [1.0, 3.0, 2.0],
            ),
            0.3,
        ),
        (
            "one pair far on the wrong side (margin -3000: use a stable -log sigma)",
            ([-4000.0], [-1000.0], [-1000.0], [-1000.0], [4.0], [1.0]),
            0.3,
        ),
        (
            "one pair far on the right side (margin +3000)",
            ([-1000.0], [-4000.0], [-1000.0], [-1000.0], [4.0], [1.0]),
            0.3,
        ),
    ]
    for k in range(3):
        p = 8
        logps = [-rng.uniform(20, 200, p) for _ in range(4)]
        r_good = rng.uniform(3, 5, p)
        r_bad = r_good - rng.uniform(0.5, 3, p)
        inputs.append((f"a random batch #{k + 1} of {p} pairs", (*logps, r_good, r_bad), 0.3))
    cases = []
    for what, given, beta in inputs:
        tensors = tuple(torch.tensor(a, dtype=torch.float64) for a in given)
        cases.append(
            Case(
                what,
                (*tensors, beta),
                _value_and_gradients(reward_weighted_dpo_loss, *tensors, beta),
            )
        )

    @functools.wraps(my_dpo_loss)
    def with_gradients(*args):
        return _value_and_gradients(my_dpo_loss, *args)

    def compare(got, expected, case):
        if not isinstance(got, tuple):
            return (
                f"expected a scalar torch tensor that carries a gradient (torch operations on "
                f"the tensors given, such as torch.nn.functional.logsigmoid), got {short(got)}"
            )
        problem = compare_numbers(got[0], expected[0])
        if problem is not None:
            return f"the loss: {problem}"
        for name, g, e in zip(("pol_good", "pol_bad"), got[1:], expected[1:], strict=True):
            problem = compare_arrays(g, e, atol=1e-9, what="pair")
            if problem is not None:
                return f"the right loss, but its gradient with respect to {name}: {problem}"
        return None

    return run_cases(
        "Exercise 04.1 (the reward-weighted DPO loss)",
        with_gradients if callable(my_dpo_loss) else my_dpo_loss,
        cases,
        compare,
        f"my_dpo_loss equals dpo.reward_weighted_dpo_loss, value and gradients, on {len(cases)} "
        "batches (the lesson's pairs, another beta, policy = reference, margins of +-3000, "
        "random batches).",
    )


def _gradient(margin: np.ndarray, gap: np.ndarray, beta: float) -> np.ndarray:
    """d/dm of each pair's own term of the loss (autograd through the library's loss)."""
    m = torch.tensor(margin, dtype=torch.float64, requires_grad=True)
    zero = torch.zeros_like(m)
    loss = reward_weighted_dpo_loss(m, zero, zero, zero, torch.as_tensor(gap), zero, beta=beta)
    (loss * len(margin)).backward()  # the sum of the pairs' terms: each term's own gradient
    return m.grad.numpy()


def check_margin_gradient(my_margin_gradient) -> CheckResult:
    """Check ``my_margin_gradient(margin, gap, beta) -> (P,)``, the derivative of each
    pair's term ``-log sigma(beta m) * gap`` with respect to its margin ``m``."""
    rng = np.random.default_rng(1)
    inputs = [
        ("the lesson's margins [4, -2], gaps [2.2, 0.6]", [4.0, -2.0], [2.2, 0.6], 0.3),
        ("margin 0", [0.0], [1.5], 0.3),
        ("large margins on both sides", [-500.0, -60.0, 60.0, 500.0], [1.0, 2.0, 2.0, 1.0], 0.3),
        ("beta 1", [1.0, -1.0, 3.0], [0.6, 3.0, 1.2], 1.0),
        ("random margins and gaps", rng.normal(0, 10, 10), rng.uniform(0.5, 5, 10), 0.3),
    ]
    cases = []
    for what, given_margin, given_gap, beta in inputs:
        margin, gap = np.asarray(given_margin, np.float64), np.asarray(given_gap, np.float64)
        cases.append(Case(what, (margin, gap, beta), _gradient(margin, gap, beta)))
    return run_cases(
        "Exercise 04.2 (the gradient of a pair's loss)",
        my_margin_gradient,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, atol=1e-9, what="pair"),
        f"my_margin_gradient equals autograd through dpo.reward_weighted_dpo_loss on "
        f"{len(cases)} sets of pairs (margin 0, margins of +-500, beta 1, random).",
    )


EXERCISES = (
    Exercise("04", "my_dpo_loss", "the reward-weighted DPO loss", check_dpo_loss),
    Exercise("04", "my_margin_gradient", "the gradient of a pair's loss", check_margin_gradient),
)
