"""Checks of lesson 02's exercises: the masked next-token loss, the learning-rate schedule
and top-p (nucleus) filtering.

- :func:`check_next_token_loss`: ``my_next_token_loss(logits, tokens, mask)`` against
  :func:`autoconnect_lite.model.next_token_loss`;
- :func:`check_learning_rate`: ``my_learning_rate(step, lr, min_lr, warmup, total)``
  against :func:`autoconnect_lite.runs.warmup_cosine`;
- :func:`check_nucleus`: ``my_nucleus(probs, top_p)`` against
  :func:`autoconnect_lite.pretrain.sample.nucleus_mask`, what the sampler keeps.

Explained in lesson 02.
"""

from __future__ import annotations

import numpy as np
import torch

from ..model import RigFormerConfig, next_token_loss
from ..pretrain.sample import nucleus_mask
from ..runs import warmup_cosine
from ..tokenizer import AutoConnectTokenizer
from .cases import random_tree, renumbered_zoo_skeletons
from .checking import Case, CheckResult, Exercise, compare_arrays, compare_numbers, run_cases


def check_learning_rate(my_learning_rate) -> CheckResult:
    """Check ``my_learning_rate(step, lr, min_lr, warmup, total) -> float`` at every step
    of the course recipe and past its end, and of schedules without warm-up or without
    decay."""
    course = RigFormerConfig.preset("course")
    schedules = [
        ("the course recipe", course.lr, course.min_lr, course.warmup_steps, course.max_steps),
        ("no warm-up", 1e-3, 1e-5, 0, 200),
        ("warm-up to the last step", 3e-3, 0.0, 50, 50),
        ("a short run", 3e-3, 3e-4, 10, 60),
    ]
    cases = []
    for what, lr, min_lr, warmup, total in schedules:
        for step in range(total + 50):
            args = (step, lr, min_lr, warmup, total)
            where = (
                f"{what}: step {step} (lr {lr}, min_lr {min_lr}, warmup {warmup}, total {total})"
            )
            cases.append(Case(where, args, warmup_cosine(*args)))
    return run_cases(
        "Exercise 02.2 (the learning-rate schedule)",
        my_learning_rate,
        cases,
        lambda got, expected, case: compare_numbers(got, expected),
        f"my_learning_rate equals the library's schedule at all {len(cases)} steps of "
        f"{len(schedules)} schedules (the course recipe, no warm-up, warm-up only, past the end).",
    )


def _nucleus(probs: np.ndarray, top_p: float) -> np.ndarray:
    keep = nucleus_mask(torch.from_numpy(probs), top_p).numpy()
    kept = np.where(keep, probs, 0.0)
    return kept / kept.sum()


def check_nucleus(my_nucleus) -> CheckResult:
    """Check ``my_nucleus(probs, top_p) -> (V,) probabilities`` (the kept tokens
    renormalized, zero elsewhere) on random distributions and on edge cases."""
    rng = np.random.default_rng(0)

    def softmax(z):
        e = np.exp(z - z.max())
        return e / e.sum()

    inputs = [
        (
            "a mass that reaches top_p exactly: [0.125, 0.5, 0.125, 0.25], top_p 0.75",
            np.array([0.125, 0.5, 0.125, 0.25]),
            0.75,
        ),
        ("[0.3, 0.6, 0.1], top_p 0.8", np.array([0.3, 0.6, 0.1]), 0.8),
        ("a tiny top_p: only the most probable token", softmax(rng.normal(size=20) * 2), 1e-3),
        ("top_p 1: every token", softmax(rng.normal(size=20) * 2), 1.0),
    ]
    masked = softmax(rng.normal(size=133) * 3)
    masked[rng.permutation(133)[:100]] = 0.0  # tokens the grammar forbids
    inputs.append(
        ("133 tokens, 100 of them forbidden (probability 0), top_p 0.9", masked / masked.sum(), 0.9)
    )
    for k, top_p in enumerate((0.5, 0.8, 0.95)):
        inputs.append(
            (
                f"random logits #{k + 1} over 20 tokens, top_p {top_p}",
                softmax(rng.normal(size=20) * 2),
                top_p,
            )
        )
    cases = [Case(what, (p, top_p), _nucleus(p, top_p)) for what, p, top_p in inputs]

    def compare(got, expected, case):
        problem = compare_arrays(got, expected, atol=1e-9, what="token")
        if problem is None:
            return None
        if np.shape(got) != expected.shape:
            return problem
        got = np.asarray(got, dtype=np.float64)
        kept, yours = int((expected > 0).sum()), int((got > 0).sum())
        problem += f" (the nucleus keeps {kept} tokens, yours {yours}"
        if not np.isclose(got.sum(), 1.0):
            problem += f"; yours sum to {got.sum():.6g}, not 1"
        return problem + ")"

    return run_cases(
        "Exercise 02.3 (top-p filtering)",
        my_nucleus,
        cases,
        compare,
        f"my_nucleus keeps the tokens the sampler keeps, renormalized, on {len(cases)} "
        "distributions (a mass reaching top_p exactly, tiny top_p, top_p 1, forbidden tokens).",
    )


def check_next_token_loss(my_next_token_loss) -> CheckResult:
    """Check ``my_next_token_loss(logits, tokens, mask) -> scalar`` on batches of real
    token sequences padded to one length, with random logits."""
    rng = np.random.default_rng(1)
    gen = torch.Generator().manual_seed(1)
    tok = AutoConnectTokenizer()
    skeletons = [sk for _, sk in renumbered_zoo_skeletons(rng, ["fish", "snake", "biped"])]
    skeletons += [random_tree(rng, n) for n in (1, 2, 7)]
    batches = [
        ("one sequence, no padding", skeletons[:1]),
        ("three sequences of different lengths, padded", skeletons[:3]),
        ("a one-joint skeleton (BOS x y z E2 EOS) beside longer ones", skeletons[3:]),
    ]
    cases = []
    for what, sks in batches:
        batch = tok.batch_encode(sks)
        tokens, mask = batch["tokens"], batch["attention_mask"]
        logits = torch.randn(*tokens.shape, tok.vocab_size, generator=gen, dtype=torch.float64)
        lengths = mask.sum(dim=1).tolist()
        args = (logits, tokens, mask)
        cases.append(Case(f"{what} (lengths {lengths})", args, float(next_token_loss(*args))))
    return run_cases(
        "Exercise 02.1 (the next-token loss)",
        my_next_token_loss,
        cases,
        lambda got, expected, case: compare_numbers(got, expected, tol=1e-6),
        f"my_next_token_loss equals model.next_token_loss on {len(cases)} batches (no padding, "
        "padded sequences of different lengths, a one-joint skeleton).",
    )


EXERCISES = (
    Exercise("02", "my_next_token_loss", "the next-token loss", check_next_token_loss),
    Exercise("02", "my_learning_rate", "the learning-rate schedule", check_learning_rate),
    Exercise("02", "my_nucleus", "top-p filtering", check_nucleus),
)
