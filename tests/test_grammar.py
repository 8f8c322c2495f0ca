"""The Auto-Connect grammar machine, cross-checked against the tokenizer's parser."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import trees

from autoconnect_lite.tokenizer import AutoConnectGrammar, AutoConnectTokenizer, TokenizationError

TOK = AutoConnectTokenizer()
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def sample(grammar: AutoConnectGrammar, rng: np.random.Generator, by_kind: bool, limit=5000):
    """Sample a sequence through the grammar's masks until EOS.

    ``by_kind=False``: uniform over the allowed tokens. ``by_kind=True``: uniform over the
    allowed kinds (coordinate, E1, E2, EOS), then over the tokens of that kind, which gives
    far more varied trees. Asserts the mask is never empty and agrees with ``is_allowed``.
    """
    tokens, levels = [], []
    while not grammar.done:
        mask = grammar.allowed_mask()
        assert mask.any(), f"dead end after {tokens}"
        allowed = np.flatnonzero(mask)
        probe = rng.integers(TOK.vocab_size)
        assert grammar.is_allowed(int(probe)) == bool(mask[probe])
        if by_kind:
            kinds = [allowed[allowed < TOK.n_bins]] + [[t] for t in allowed if t >= TOK.n_bins]
            kinds = [k for k in kinds if len(k)]
            pick = kinds[rng.integers(len(kinds))]
            t = int(pick[rng.integers(len(pick))])
        else:
            t = int(allowed[rng.integers(len(allowed))])
        levels.append(grammar.level_of(t))
        if t != TOK.EOS:
            assert levels[-1] == grammar.level
        grammar.feed(t)
        tokens.append(t)
        assert len(tokens) < limit
    assert levels == TOK.level_ids(tokens)
    return tokens


def test_fresh_machine_expects_bos():
    g = AutoConnectGrammar(TOK)
    assert np.flatnonzero(g.allowed_mask()).tolist() == [TOK.BOS]
    assert g.level == 0 and not g.done and g.n_joints == 0
    with pytest.raises(TokenizationError, match="position 0: got coordinate bin 3, expected BOS"):
        g.feed(3)


def test_masks_at_each_state_of_a_small_tree():
    g = AutoConnectGrammar(TOK)
    coords = np.arange(TOK.n_bins)

    def allowed():
        m = g.allowed_mask()
        specials = [n for n in ("E1", "E2", "BOS", "EOS", "PAD") if m[getattr(TOK, n)]]
        return bool(m[coords].all()), bool(m[coords].any()), specials

    for t in [TOK.BOS, 1, 2]:
        g.feed(t)
        assert allowed() == (True, True, [])
    g.feed(3)
    assert allowed() == (False, False, ["E2"])
    g.feed(TOK.E2)  # root level closed: one parent, so E1 would leave level 1 empty
    assert allowed() == (True, True, ["EOS"]) and g.level == 1 and g.level_of(TOK.EOS) == 0
    for t in [4, 5]:
        g.feed(t)
        assert allowed() == (True, True, [])
    g.feed(6)  # one child of the root written: more children or E1
    assert allowed() == (True, True, ["E1"])
    g.feed(7), g.feed(8), g.feed(9)
    g.feed(TOK.E1)  # the root was the only parent: E2 must follow
    assert allowed() == (False, False, ["E2"])
    g.feed(TOK.E2)  # two parents now: E1 allowed for the first
    assert allowed() == (True, True, ["E1", "EOS"])
    g.feed(TOK.E1)  # first parent closed empty: the second must have a child
    assert allowed() == (True, True, [])
    g.feed(10), g.feed(11), g.feed(12)
    assert allowed() == (True, True, ["E1"])
    g.feed(TOK.E1)
    assert allowed() == (False, False, ["E2"]) and g.level == 2
    g.feed(TOK.E2)
    g.feed(TOK.EOS)
    assert g.done and g.n_joints == 4 and allowed() == (False, False, ["PAD"])
    g.feed(TOK.PAD)
    assert g.done and g.position == 20


@SETTINGS
@given(trees())
def test_every_encoded_sequence_is_accepted_even_with_tight_budgets(sk):
    tokens = TOK.encode(sk)
    levels = TOK.level_ids(tokens)
    for budget in [{}, {"max_joints": sk.n_joints, "max_length": len(tokens)}]:
        g = AutoConnectGrammar(TOK, **budget)
        for i, t in enumerate(tokens):
            assert g.allowed_mask()[t], f"token {i} refused: expected {g.expected()}"
            assert g.level_of(t) == levels[i]
            if t != TOK.EOS:
                assert g.level == levels[i]
            g.feed(t)
        assert g.done and g.n_joints == sk.n_joints and g.position == len(tokens)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.booleans())
def test_sequences_sampled_through_the_mask_decode_strictly_within_budget(seed, budget, by_kind):
    rng = np.random.default_rng(seed)
    g = AutoConnectGrammar(TOK, max_joints=budget)
    tokens = sample(g, rng, by_kind)
    sk = TOK.decode(tokens)
    assert sk.n_joints == g.n_joints <= budget


@pytest.mark.parametrize("budget", [1, 2, 3, 17, 60])
def test_the_joint_budget_can_be_filled_exactly(budget):
    """Greedy: a coordinate whenever one is allowed, else the first allowed special."""
    g = AutoConnectGrammar(TOK, max_joints=budget)
    tokens = []
    while not g.done:
        t = int(np.flatnonzero(g.allowed_mask())[0])
        g.feed(t)
        tokens.append(t)
    assert TOK.decode(tokens).n_joints == budget


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(6, 300))
def test_length_budget_is_respected(seed, max_length):
    rng = np.random.default_rng(seed)
    g = AutoConnectGrammar(TOK, max_length=max_length, max_joints=200)
    tokens = sample(g, rng, by_kind=bool(seed % 2))
    assert len(tokens) <= max_length
    TOK.decode(tokens)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_unbudgeted_kind_sampling_gives_valid_varied_trees(seed):
    g = AutoConnectGrammar(TOK, max_joints=200)
    tokens = sample(g, np.random.default_rng(seed), by_kind=True)
    sk = TOK.decode(tokens)
    # siblings may come out of canonical order, but the counts of the layout hold
    assert sk.n_levels == tokens.count(TOK.E2)
    assert 3 * sk.n_joints == sum(1 for t in tokens if t < TOK.n_bins)
    assert tokens.count(TOK.E1) == int(np.sum(sk.levels < sk.n_levels - 1))
    assert len(TOK.encode(sk)) == len(tokens)


def test_copy_is_independent():
    g = AutoConnectGrammar(TOK, max_joints=3)
    for t in [TOK.BOS, 1, 2, 3, TOK.E2]:
        g.feed(t)
    h = g.copy()
    h.feed(TOK.EOS)
    assert h.done and not g.done
    assert g.allowed_mask()[5] and h.allowed_mask()[TOK.PAD]
    assert h.max_joints == 3


def test_budget_closes_the_sequence():
    g = AutoConnectGrammar(TOK, max_joints=2)
    for t in [TOK.BOS, 1, 2, 3, TOK.E2, 4, 5, 6]:
        g.feed(t)
    m = g.allowed_mask()
    assert not m[: TOK.n_bins].any() and m[TOK.E1]  # no third joint
    g.feed(TOK.E1)
    g.feed(TOK.E2)
    assert np.flatnonzero(g.allowed_mask()).tolist() == [TOK.EOS]
    with pytest.raises(TokenizationError, match="budget leaves no room"):
        g.feed(7)


def test_bad_budgets_are_refused():
    with pytest.raises(ValueError, match="max_joints"):
        AutoConnectGrammar(TOK, max_joints=0)
    with pytest.raises(ValueError, match="max_length"):
        AutoConnectGrammar(TOK, max_length=5)


# ---------------------------------------------------------------------- fuzzing
def mutate(tokens: list, rng: np.random.Generator) -> list:
    out = list(tokens)
    for _ in range(int(rng.integers(1, 4))):
        op = rng.integers(5)
        i = int(rng.integers(len(out) + 1))
        t = int(rng.choice([rng.integers(TOK.vocab_size), TOK.E1, TOK.E2, TOK.EOS, TOK.PAD]))
        if op == 0 and i < len(out):
            out[i] = t
        elif op == 1:
            out.insert(i, t)
        elif op == 2 and i < len(out):
            del out[i]
        elif op == 3:
            out = out[:i]
        else:
            j = int(rng.integers(len(out) + 1))
            out[i:j] = out[j:i:-1] if j > i else out[i:j]
    return out


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trees(max_joints=30), st.integers(0, 2**32 - 1))
def test_fuzzed_streams_only_raise_tokenization_error_and_agree_with_grammar(sk, seed):
    tokens = mutate(TOK.encode(sk), np.random.default_rng(seed))
    g = AutoConnectGrammar(TOK)
    accepted = True
    for t in tokens:
        if not g.is_allowed(t):
            accepted = False
            with pytest.raises(TokenizationError, match="position"):
                g.feed(t)
            break
        g.feed(t)
    accepted = accepted and g.done
    try:
        TOK.decode(tokens)
        decoded = True
    except TokenizationError as e:
        assert "position" in str(e)
        decoded = False
    assert decoded == accepted
    try:
        TOK.decode_prefix(tokens)
        TOK.level_ids(tokens)
    except TokenizationError:
        pass


@settings(max_examples=150, deadline=None)
@given(st.lists(st.integers(-3, TOK.vocab_size + 3), max_size=40))
def test_garbage_only_raises_tokenization_error(tokens):
    for call in (TOK.decode, TOK.decode_prefix, TOK.level_ids):
        with contextlib.suppress(TokenizationError):
            call(tokens)


# ---------------------------------------------------------------------- the batched grammar
@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([None, 6, 20, 60, 200]))
def test_the_batched_grammar_follows_the_grammar_state_for_state(seed, max_length):
    """Eight streams sampled through the one-sequence machines (by kind, so the trees vary):
    at every step the batched masks and levels equal theirs, ended rows take PAD."""
    import torch

    from autoconnect_lite.tokenizer import BatchedGrammar

    rng = np.random.default_rng(seed)
    b = 8
    singles = [AutoConnectGrammar(TOK, max_length=max_length) for _ in range(b)]
    batched = BatchedGrammar(TOK, b, max_length=max_length)
    # without a length limit a random walk ends with probability 1, but 2 % of these
    # eight-stream walks need more than 400 steps (the longest of 300 seeds: 713)
    for _ in range(max_length or 5000):
        masks = np.stack([g.allowed_mask() if not g.done else _pad_only() for g in singles])
        assert np.array_equal(batched.allowed_mask().numpy(), masks)
        if all(g.done for g in singles):
            break
        step = []
        for mask in masks:
            allowed = np.flatnonzero(mask)
            coords, specials = allowed[allowed < TOK.n_bins], allowed[allowed >= TOK.n_bins]
            kinds = [k for k in (coords, *[[t] for t in specials]) if len(k)]
            pick = kinds[rng.integers(len(kinds))]
            step.append(int(pick[rng.integers(len(pick))]))
        want = [g.level_of(t) if not g.done else 0 for g, t in zip(singles, step, strict=True)]
        for g, t in zip(singles, step, strict=True):
            if not g.done:
                g.feed(t)
        assert batched.feed(torch.tensor(step)).tolist() == want
        assert batched.done.tolist() == [g.done for g in singles]
    assert all(g.done for g in singles)


def _pad_only() -> np.ndarray:
    mask = np.zeros(TOK.vocab_size, dtype=bool)
    mask[TOK.PAD] = True
    return mask


def test_the_batched_level_counter_alone_allows_everything_and_counts_levels():
    import torch

    from autoconnect_lite.tokenizer import BatchedGrammar, LevelCounter, MagicHierTokenizer

    stream = [TOK.BOS, 5, 5, 5, TOK.E2, TOK.E1, TOK.E2, TOK.E2, TOK.EOS, TOK.E2, TOK.PAD]
    counter, batched = LevelCounter(TOK), BatchedGrammar(TOK, 1, constrained=False)
    for t in stream:
        assert batched.allowed_mask().all()
        assert batched.feed(torch.tensor([t])).item() == counter.feed(t)
    assert batched.done.item()
    magic = MagicHierTokenizer()
    plain = BatchedGrammar(magic, 2, constrained=False)
    assert plain.feed(torch.tensor([magic.BOS, magic.EOS])).tolist() == [0, 0]
    with pytest.raises(ValueError, match="at least 6"):
        BatchedGrammar(TOK, 1, max_length=5)
