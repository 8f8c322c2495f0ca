"""Checks of lesson 01's exercises: writing a skeleton as Auto-Connect tokens, reading the
tree back, and the level id of every token (DESIGN §3).

- :func:`check_encode`: ``my_encode(skeleton, tok)`` against
  :meth:`AutoConnectTokenizer.encode` (:func:`library_encode`, also what the lesson's later
  cells run until ``my_encode`` is written: the tokens of its round trip and its length
  table);
- :func:`check_decode_parents`: ``my_decode_parents(tokens, tok)`` against the parents of
  :meth:`AutoConnectTokenizer.decode`;
- :func:`check_level_ids`: ``my_level_ids(tokens, tok)`` against
  :meth:`AutoConnectTokenizer.level_ids`.

Explained in lesson 01.
"""

from __future__ import annotations

import numpy as np

from ..skeleton import Skeleton, dequantize
from ..tokenizer import AutoConnectTokenizer
from .cases import random_tree, renumbered_zoo_skeletons, small_skeletons
from .checking import Case, CheckResult, Exercise, as_array, compare_arrays, run_cases


def library_encode(skeleton: Skeleton, tok: AutoConnectTokenizer) -> list[int]:
    """The library's encoder with the exercise's signature: ``tok.encode(skeleton)``, what
    lesson 01's later cells run while ``my_encode`` is the stub."""
    return tok.encode(skeleton)


#: The lesson's five-joint example: a root, a spine, two arms at one height and a head.
LESSON_BINS = [[64, 64, 10], [64, 64, 40], [80, 64, 60], [48, 64, 60], [64, 64, 70]]


def _skeletons(seed: int) -> list[tuple[str, Skeleton]]:
    rng = np.random.default_rng(seed)
    lesson = Skeleton(dequantize(np.array(LESSON_BINS)), [-1, 0, 1, 1, 1])
    out = [("the lesson's five-joint example", lesson), *small_skeletons()]
    out += [
        (f"a {family}", sk) for family, sk in renumbered_zoo_skeletons(rng, ["biped", "spider"])
    ]
    out += [(f"a random tree of {n} joints", random_tree(rng, n)) for n in (3, 12, 50)]
    return out


def _token_difference(tok: AutoConnectTokenizer, got, expected: list[int]) -> str | None:
    """Where two token lists first differ, shown as token names around that position."""
    got = [int(t) for t in as_array(got).ravel()]
    if got == expected:
        return None
    i = next((k for k, (a, b) in enumerate(zip(got, expected, strict=False)) if a != b), None)
    if i is None:  # one is a prefix of the other
        i = min(len(got), len(expected))
    names = {tok.E1: "E1", tok.E2: "E2", tok.BOS: "BOS", tok.EOS: "EOS", tok.PAD: "PAD"}

    def show(seq):
        window = seq[max(0, i - 4) : i + 3]
        return " ".join(names.get(t, str(t)) for t in window) or "(nothing)"

    return (
        f"{len(expected)} tokens expected, {len(got)} written; the first difference is at "
        f"position {i}: expected ... {show(expected)} ..., got ... {show(got)} ... "
        "(coordinates shown as bin numbers)"
    )


def check_encode(my_encode) -> CheckResult:
    """Check ``my_encode(skeleton, tok) -> list of int`` on the lesson's example, small
    trees, zoo skeletons and random trees."""
    tok = AutoConnectTokenizer()
    cases = [Case(what, (sk, tok), library_encode(sk, tok)) for what, sk in _skeletons(0)]
    return run_cases(
        "Exercise 01.1 (write a skeleton as tokens)",
        my_encode,
        cases,
        lambda got, expected, case: _token_difference(tok, got, expected),
        f"my_encode writes the same {len(cases)} sequences as AutoConnectTokenizer.encode "
        "(one joint, a chain, a star, a leaf above the deepest level, zoo skeletons, random "
        "trees).",
    )


def check_decode_parents(my_decode_parents) -> CheckResult:
    """Check ``my_decode_parents(tokens, tok) -> (J,) parents`` (joints in order of
    appearance, the root ``-1``) on the lesson's sequence and on encoded skeletons."""
    tok = AutoConnectTokenizer()
    E1, E2, BOS, EOS = tok.E1, tok.E2, tok.BOS, tok.EOS
    a, b, c, d, e, f = ([10 * k] * 3 for k in range(1, 7))
    lesson = [BOS, *a, E2, *b, *c, E1, E2, *d, E1, *e, *f, E1, E2, EOS]
    sequences = [("the lesson's BOS a E2 b c E1 E2 d E1 e f E1 E2 EOS", lesson)]
    sequences += [(f"the tokens of {what}", tok.encode(sk)) for what, sk in _skeletons(1)]
    cases = [Case(what, (seq, tok), tok.decode(seq).parents) for what, seq in sequences]
    return run_cases(
        "Exercise 01.2 (read the tree back)",
        my_decode_parents,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, what="joint"),
        f"my_decode_parents finds the parents AutoConnectTokenizer.decode finds in "
        f"{len(cases)} sequences.",
    )


def check_level_ids(my_level_ids) -> CheckResult:
    """Check ``my_level_ids(tokens, tok) -> (T,) ints`` on whole sequences, sequences
    padded after EOS, and unfinished prefixes."""
    tok = AutoConnectTokenizer()
    sequences = [(f"the tokens of {what}", tok.encode(sk)) for what, sk in _skeletons(2)]
    lesson, biped = sequences[0][1], sequences[5][1]
    sequences += [
        ("the lesson's example padded with 4 PAD after EOS", lesson + [tok.PAD] * 4),
        ("the first 40 tokens of a biped (unfinished: no EOS yet)", biped[:40]),
    ]
    cases = [Case(what, (seq, tok), np.array(tok.level_ids(seq))) for what, seq in sequences]
    return run_cases(
        "Exercise 01.3 (level ids)",
        my_level_ids,
        cases,
        lambda got, expected, case: compare_arrays(got, expected, what="position"),
        f"my_level_ids gives AutoConnectTokenizer.level_ids on {len(cases)} sequences "
        "(whole, padded after EOS, unfinished).",
    )


EXERCISES = (
    Exercise("01", "my_encode", "write a skeleton as tokens", check_encode),
    Exercise("01", "my_decode_parents", "read the tree back", check_decode_parents),
    Exercise("01", "my_level_ids", "level ids", check_level_ids),
)
