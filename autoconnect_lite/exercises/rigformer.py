"""Checks of lesson 02's exercises: the masked next-token loss, the grammar-masked sampling
step and top-p (nucleus) filtering.

- :func:`check_next_token_loss`: ``my_next_token_loss(logits, tokens, mask)`` against
  :func:`autoconnect_lite.model.next_token_loss`;
- :func:`check_sampling_step`: ``my_sampling_step(logits, allowed, temperature, top_p)``
  against :func:`autoconnect_lite.pretrain.sample.next_token_distribution`, the step the
  sampler runs (and, in the lesson's later cells, the student's step instead);
- :func:`check_nucleus`: ``my_nucleus(probs, top_p)`` against
  :func:`autoconnect_lite.pretrain.sample.nucleus_mask`, what the sampler keeps.

Explained in lesson 02.
"""

from __future__ import annotations

import numpy as np
import torch

from ..model import next_token_loss
from ..pretrain.sample import next_token_distribution, nucleus_mask
from ..tokenizer import AutoConnectTokenizer
from .cases import random_tree, renumbered_zoo_skeletons
from .checking import (
    Case,
    CheckResult,
    Exercise,
    as_array,
    compare_arrays,
    compare_numbers,
    run_cases,
)


def _grammar_masks(tok: AutoConnectTokenizer, tokens: list[int]) -> np.ndarray:
    """(T, V) bool: what the grammar allows after each prefix of a valid sequence."""
    grammar, masks = tok.grammar(), []
    for t in tokens[:-1]:
        grammar.feed(t)
        masks.append(np.asarray(grammar.allowed_mask(), dtype=bool))
    return np.stack(masks)


def check_sampling_step(my_sampling_step) -> CheckResult:
    """Check ``my_sampling_step(logits, allowed, temperature, top_p) -> (B, V)
    probabilities`` against :func:`~autoconnect_lite.pretrain.sample.next_token_distribution`
    on the grammar's masks along a real sequence (a single allowed token, the coordinates
    only, the separators), greedy and sampled, with and without a nucleus."""
    gen = torch.Generator().manual_seed(2)
    tok = AutoConnectTokenizer()
    biped = renumbered_zoo_skeletons(np.random.default_rng(3), ["biped"])[0][1]
    masks = torch.from_numpy(_grammar_masks(tok, tok.encode(biped)))
    rows = torch.randperm(len(masks), generator=gen)[:6]
    allowed = masks[rows]
    only_one = masks[masks.sum(dim=1) == 1][:2]
    every = torch.ones((3, tok.vocab_size), dtype=torch.bool)
    settings = [
        ("greedy (temperature 0), the grammar's masks", allowed, 0.0, 1.0),
        ("temperature 1, no nucleus", allowed, 1.0, 1.0),
        ("temperature 0.7, top-p 0.9", allowed, 0.7, 0.9),
        ("temperature 1.5, top-p 0.5", allowed, 1.5, 0.5),
        ("positions where the grammar allows a single token, temperature 1", only_one, 1.0, 0.9),
        ("unconstrained (every token allowed), temperature 1, top-p 0.8", every, 1.0, 0.8),
        ("unconstrained, greedy", every, 0.0, 1.0),
    ]
    cases = []
    for what, mask, temperature, top_p in settings:
        logits = 3 * torch.randn(mask.shape, generator=gen)
        args = (logits, mask, temperature, top_p)
        cases.append(Case(what, args, next_token_distribution(*args).numpy()))

    def compare(got, expected, case):
        problem = compare_arrays(got, expected, atol=1e-6, what="(row, token)")
        if problem is None or np.shape(got) != expected.shape:
            return problem
        got = np.asarray(as_array(got), dtype=np.float64)
        forbidden = ~case.args[1].numpy()
        if (got[forbidden] > 0).any():
            problem += "; your distribution gives probability to tokens the grammar forbids"
        if not np.allclose(got.sum(axis=1), 1.0, atol=1e-6):
            problem += "; your rows do not sum to 1"
        return problem

    return run_cases(
        "Exercise 02.2 (the grammar-masked sampling step)",
        my_sampling_step,
        cases,
        compare,
        f"my_sampling_step gives the sampler's next-token distribution on {len(cases)} batches "
        "(the grammar's masks along a biped, greedy and sampled, with and without a nucleus, "
        "a single allowed token, unconstrained).",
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
    Exercise("02", "my_sampling_step", "the grammar-masked sampling step", check_sampling_step),
    Exercise("02", "my_nucleus", "top-p filtering", check_nucleus),
)
