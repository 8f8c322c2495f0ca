"""Auto-Connect tokenizer (DESIGN §3): round trip, length, order, level ids, errors, batches."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import random_tree, trees

from autoconnect_lite import Skeleton
from autoconnect_lite.skeleton import dequantize, quantize
from autoconnect_lite.tokenizer import AutoConnectTokenizer, TokenizationError

TOK = AutoConnectTokenizer()
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def expected_length(sk: Skeleton) -> int:
    L = sk.n_levels
    M = int(np.sum(sk.levels < L - 1))
    return 3 * sk.n_joints + M + L + 2


# ---------------------------------------------------------------------- layout
def test_vocabulary_layout_follows_design():
    assert (TOK.n_bins, TOK.E1, TOK.E2, TOK.BOS, TOK.EOS, TOK.PAD, TOK.vocab_size) == (
        128, 128, 129, 130, 131, 132, 133,
    )  # fmt: skip
    tok5 = AutoConnectTokenizer(bits=5)
    assert (tok5.n_bins, tok5.E1, tok5.PAD, tok5.vocab_size) == (32, 32, 36, 37)
    with pytest.raises(ValueError, match="bits"):
        AutoConnectTokenizer(bits=0)


def test_hand_worked_example():
    # root at the bottom, two children (the higher one written second), one grandchild
    sk = Skeleton(
        [[0.0, 0.0, -0.4], [0.1, 0.0, 0.2], [-0.1, 0.0, 0.0], [-0.1, 0.0, 0.3]],
        [-1, 0, 0, 2],
    )
    q = quantize(sk.joints).tolist()
    E1, E2 = TOK.E1, TOK.E2
    expected = [TOK.BOS, *q[0], E2, *q[2], *q[1], E1, E2, *q[3], E1, E1, E2, TOK.EOS]
    assert TOK.encode(sk) == expected
    assert TOK.level_ids(expected) == [0] * 5 + [1] * 8 + [2] * 6 + [2]
    back = TOK.decode(expected)
    assert back.parents.tolist() == [-1, 0, 0, 1]
    assert np.allclose(back.joints, dequantize(np.asarray(q)[[0, 2, 1, 3]]))


def test_single_joint_skeleton():
    sk = Skeleton([[0.1, -0.2, 0.3]], [-1])
    tokens = TOK.encode(sk)
    assert tokens == [TOK.BOS, *quantize(sk.joints)[0].tolist(), TOK.E2, TOK.EOS]
    assert TOK.decode(tokens).n_joints == 1
    assert TOK.level_ids(tokens) == [0] * 6


# ---------------------------------------------------------------------- properties
@SETTINGS
@given(trees(max_joints=100))
def test_round_trip_at_bin_centres(sk):
    tokens = TOK.encode(sk)
    back = TOK.decode(tokens)
    assert back.allclose(sk.reordered(sk.bfs_order), atol=0)
    assert TOK.encode(back) == tokens


@SETTINGS
@given(trees(max_joints=100))
def test_length_and_special_token_counts(sk):
    tokens = TOK.encode(sk)
    assert len(tokens) == expected_length(sk)
    assert tokens.count(TOK.E2) == sk.n_levels
    assert tokens.count(TOK.E1) == int(np.sum(sk.levels < sk.n_levels - 1))
    assert tokens[0] == TOK.BOS and tokens[-1] == TOK.EOS and tokens[-2] == TOK.E2


@SETTINGS
@given(trees(max_joints=100, spread=4))
def test_siblings_in_canonical_height_order(sk):
    """Between two separators, the triples (one parent's children) ascend in (z, y, x)."""
    tokens = TOK.encode(sk)
    group: list = []
    for t in tokens[5:]:
        if t < TOK.n_bins:
            group.append(t)
            continue
        triples = np.asarray(group).reshape(-1, 3)
        keys = [tuple(tr[::-1]) for tr in triples.tolist()]
        assert keys == sorted(keys)
        group = []


@SETTINGS
@given(trees(max_joints=60, spread=4), st.integers(0, 2**16))
def test_the_unsorted_ablation_keeps_the_tree_in_any_sibling_order(sk, seed):
    from autoconnect_lite.tokenizer import make_tokenizer

    unsorted = make_tokenizer("autoconnect_unsorted")
    shuffled = sk.reordered(np.random.default_rng(seed).permutation(sk.n_joints))
    tokens = unsorted.encode(shuffled)
    assert len(tokens) == expected_length(sk)
    back = unsorted.decode(tokens)  # the same tree, perhaps in another order than TOK's

    def bones(s):  # the tree as a multiset of (parent bin, child bin) bones
        q = quantize(s.joints, TOK.bits).tolist()
        return sorted((tuple(q[p]), tuple(q[c])) for c, p in enumerate(s.parents) if p >= 0)

    assert bones(back) == bones(sk)
    # siblings come in the skeleton's joint order: the first child written is the lowest index
    kids = [c for c in range(sk.n_joints) if shuffled.parents[c] == shuffled.root]
    if kids:
        assert tokens[5:8] == quantize(shuffled.joints[min(kids)], TOK.bits).tolist()


@SETTINGS
@given(trees(max_joints=100))
def test_level_ids(sk):
    tokens = TOK.encode(sk)
    ids = TOK.level_ids(tokens)
    assert len(ids) == len(tokens)
    assert ids[0] == 0 and ids[-1] == sk.n_levels - 1
    assert ids == sorted(ids)
    order = sk.bfs_order
    coord_levels = [i for t, i in zip(tokens, ids, strict=True) if t < TOK.n_bins]
    assert coord_levels == np.repeat(sk.levels[order], 3).tolist()
    e2_levels = [i for t, i in zip(tokens, ids, strict=True) if t == TOK.E2]
    assert e2_levels == list(range(sk.n_levels))


@settings(max_examples=15, deadline=None)
@given(st.lists(trees(max_joints=40), min_size=1, max_size=5))
def test_batch_encode(sks):
    batch = TOK.batch_encode(sks)
    seqs = [TOK.encode(s) for s in sks]
    T = max(len(s) for s in seqs)
    assert batch["tokens"].shape == (len(sks), T) and batch["tokens"].dtype == torch.long
    assert batch["attention_mask"].dtype == torch.bool
    assert batch["level_ids"].dtype == torch.long
    for b, s in enumerate(seqs):
        row = batch["tokens"][b]
        assert row[: len(s)].tolist() == s
        assert (row[len(s) :] == TOK.PAD).all()
        assert batch["attention_mask"][b].sum() == len(s)
        assert batch["level_ids"][b, : len(s)].tolist() == TOK.level_ids(s)
        assert (batch["level_ids"][b, len(s) :] == 0).all()
        # a padded row decodes like the sequence itself
        assert TOK.decode(row).allclose(TOK.decode(s), atol=0)


def test_batch_encode_pads_to_max_len_and_refuses_truncation():
    sks = [random_tree(np.random.default_rng(k), 5) for k in range(3)]
    longest = max(len(TOK.encode(s)) for s in sks)
    batch = TOK.batch_encode(sks, max_len=longest + 7)
    assert batch["tokens"].shape == (3, longest + 7)
    with pytest.raises(TokenizationError, match="max_len"):
        TOK.batch_encode(sks, max_len=longest - 1)


@settings(max_examples=20, deadline=None)
@given(trees(max_joints=60), st.sampled_from([3, 5, 9]))
def test_other_bit_depths_keep_the_tree(sk, bits):
    tok = AutoConnectTokenizer(bits=bits)
    tokens = tok.encode(sk)
    assert max(t for t in tokens if t < tok.E1) < tok.n_bins
    back = tok.decode(tokens)
    assert np.array_equal(back.parents, sk.reordered(sk.bfs_order).parents)
    assert np.abs(back.joints - sk.reordered(sk.bfs_order).joints).max() <= 0.5 / 2**bits + 1e-9


# ---------------------------------------------------------------------- input checks
def test_inputs_as_numpy_and_torch():
    sk = random_tree(np.random.default_rng(1), 12)
    tokens = TOK.encode(sk)
    ref = TOK.decode(tokens)
    assert TOK.decode(np.asarray(tokens, dtype=np.int32)).allclose(ref, atol=0)
    assert TOK.decode(torch.tensor(tokens)).allclose(ref, atol=0)
    assert TOK.encode_tensor(sk).tolist() == tokens


@pytest.mark.parametrize(
    "tokens, message",
    [
        ([], "position 0: the sequence ended, expected BOS"),
        ([5, 1, 2], "position 0: got coordinate bin 5, expected BOS"),
        ([130, 1, 2], "position 3: the sequence ended, expected the z coordinate of the root"),
        ([130, 1, 2, 3, 128], "position 4: got E1, expected E2 closing level 0"),
        ([130, 1, 2, 3, 129, 128], "position 5: got E1, expected the x coordinate of a child"),
        ([130, 1, 2, 3, 129], "position 5: the sequence ended, expected EOS or the first token"),
        ([130, 1, 2, 3, 129, 4, 5, 6, 129], "position 8: got E2, expected a coordinate bin"),
        ([130, 1, 2, 3, 129, 4, 5, 6, 128, 128], "position 9: got E1, expected E2 closing level 1"),
        ([130, 1, 2, 3, 129, 131, 7], "position 6: got coordinate bin 7, expected PAD"),
        ([130, 1, 2, 3, 129, 130], "position 5: got BOS, expected EOS"),
        ([130, 1, 2, 3, 129, 133], "position 5: token 133 is not an id of this vocabulary"),
        ([130, 1, 2, -3, 129, 131], "position 3: token -3 is not an id"),
        ([130, 1, 2.5, 3, 129, 131], "position 2: token 2.5 is not an integer id"),
    ],
)
def test_malformed_streams_name_position_and_expectation(tokens, message):
    with pytest.raises(TokenizationError, match=message.replace("(", r"\(")):
        TOK.decode(tokens)


def test_wrong_shapes_and_types():
    with pytest.raises(TokenizationError, match="1-D"):
        TOK.decode([[130, 1, 2, 3, 129, 131]])
    with pytest.raises(TokenizationError, match="integer ids"):
        TOK.decode(["a", "b"])
    with pytest.raises(TokenizationError, match="Skeleton"):
        TOK.encode(np.zeros((3, 3)))


def test_encode_clips_near_the_cube_and_refuses_far_outside():
    sk = Skeleton([[0.0, 0.0, 0.0], [0.0, 0.0, 0.55]], [-1, 0])
    assert TOK.encode(sk)[7] == TOK.n_bins - 1  # clipped into the top bin
    far = Skeleton([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0]], [-1, 0])
    with pytest.raises(TokenizationError, match=r"joint 1 .* normalize"):
        TOK.encode(far)


def test_trailing_padding_is_accepted_and_level_zero():
    tokens = TOK.encode(random_tree(np.random.default_rng(2), 7)) + [TOK.PAD] * 3
    assert TOK.decode(tokens).n_joints == 7
    assert TOK.level_ids(tokens)[-3:] == [0, 0, 0]


# ---------------------------------------------------------------------- lenient decoding
@SETTINGS
@given(trees(max_joints=80), st.data())
def test_prefix_decodes_to_the_complete_joints_so_far(sk, data):
    tokens = TOK.encode(sk)
    cut = data.draw(st.integers(4, len(tokens)))
    prefix = tokens[:cut]
    partial = TOK.decode_prefix(prefix)
    full = TOK.decode(tokens)
    n_complete = sum(1 for t in prefix if t < TOK.n_bins) // 3
    assert partial.n_joints == n_complete
    # the prefix tree is the full tree restricted to its first joints
    assert np.array_equal(partial.parents, full.parents[:n_complete])
    assert np.array_equal(partial.joints, full.joints[:n_complete])
    assert TOK.level_ids(prefix) == TOK.level_ids(tokens)[:cut]
    if cut < len(tokens):
        with pytest.raises(TokenizationError, match="the sequence ended"):
            TOK.decode(prefix)


def test_prefix_stops_at_the_first_invalid_token():
    tokens = [TOK.BOS, 1, 2, 3, TOK.E2, 4, 5, 6, 7, 8, 9, TOK.E1, TOK.E2, 10, TOK.BOS, 11]
    sk = TOK.decode_prefix(tokens)
    assert sk.n_joints == 3 and sk.parents.tolist() == [-1, 0, 0]
    with pytest.raises(TokenizationError, match="position 14"):
        TOK.level_ids(tokens)
    with pytest.raises(TokenizationError, match="no complete root"):
        TOK.decode_prefix([TOK.BOS, 1, 2])


# ---------------------------------------------------------------------- baselines
from autoconnect_lite.tokenizer import (
    ChainTokenizer,
    MagicHierTokenizer,
    MagicSpatialTokenizer,
    RepairWarning,
)
from autoconnect_lite.tokenizer.baselines import dfs_preorder

BASELINES = [MagicHierTokenizer(), MagicSpatialTokenizer(), ChainTokenizer()]


def distinct_tree(rng: np.random.Generator, n_joints: int) -> Skeleton:
    """A random tree whose joints all lie in different bins (what bone pairs need)."""
    sk = random_tree(rng, n_joints)
    flat = rng.choice(128**3, n_joints, replace=False)
    bins = np.stack([flat % 128, flat // 128 % 128, flat // 128**2], axis=1)
    return sk.with_joints(dequantize(bins))


def same_tree_up_to_numbering(a: Skeleton, b: Skeleton) -> bool:
    """Same joints (by bin) with the same parent links, whatever the joint numbering."""
    if a.n_joints != b.n_joints:
        return False
    where = {tuple(q): i for i, q in enumerate(quantize(b.joints).tolist())}
    m = [where.get(tuple(q), -1) for q in quantize(a.joints).tolist()]
    return -1 not in m and all(
        (b.parents[m[i]] == -1) if p < 0 else (b.parents[m[i]] == m[p])
        for i, p in enumerate(a.parents.tolist())
    )


def test_baseline_vocabularies():
    hier, spatial, chain = BASELINES
    for t in (hier, spatial):
        assert (t.BOS, t.EOS, t.PAD, t.vocab_size) == (128, 129, 130, 131)
    assert (chain.BRANCH, chain.BOS, chain.EOS, chain.PAD, chain.vocab_size) == (
        128, 129, 130, 131, 132,
    )  # fmt: skip


@SETTINGS
@given(st.integers(2, 200), st.integers(0, 2**32 - 1))
def test_baselines_round_trip_and_lengths(n, seed):
    sk = distinct_tree(np.random.default_rng(seed), n)
    hier, _, chain = BASELINES
    for tok in BASELINES:
        tokens = tok.encode(sk)
        back, report = tok.decode_with_report(tokens)
        assert not report.repaired, report.summary()
        assert same_tree_up_to_numbering(back, sk)
        assert len(tokens) == (
            3 * n + 4 * (len(sk.leaves) - 1) + 2 if tok is chain else 6 * (n - 1) + 2
        )
    # decoded joint numbering follows each scheme's own order
    assert hier.decode(hier.encode(sk)).allclose(sk.reordered(sk.bfs_order), atol=0)
    assert chain.decode(chain.encode(sk)).allclose(sk.reordered(dfs_preorder(sk)), atol=0)


@SETTINGS
@given(st.integers(2, 80), st.integers(0, 2**32 - 1))
def test_hier_bones_follow_bfs_and_spatial_bones_ascend(n, seed):
    sk = distinct_tree(np.random.default_rng(seed), n)
    hier, spatial, _ = BASELINES
    assert hier.bones(sk)[:, 1].tolist() == sk.bfs_order[1:].tolist()
    body = np.asarray(spatial.encode(sk)[1:-1]).reshape(-1, 2, 3)
    keys = [tuple(b[0][::-1]) + tuple(b[1][::-1]) for b in body.tolist()]
    assert keys == sorted(keys)


def test_perturbed_bone_pairs_disconnect_while_auto_connect_stays_a_tree():
    sk = distinct_tree(np.random.default_rng(7), 25)
    hier = BASELINES[0]
    tokens = hier.encode(sk)
    # move the parent endpoint of the 6th bone by one bin: it now matches no joint
    tokens[1 + 6 * 5] = (tokens[1 + 6 * 5] + 1) % 128
    back, report = hier.decode_with_report(tokens)
    assert report.repaired and report.unseen_parents == [5] and len(report.extra_roots) == 1
    assert back.n_joints == sk.n_joints + 1  # the moved endpoint became a new joint
    with pytest.warns(RepairWarning, match="unseen parents"):
        hier.decode(tokens)
    # the same one-bin error in an Auto-Connect sequence moves a joint, the tree is intact
    ac = TOK.encode(sk)
    ac[7] = (ac[7] + 1) % 128
    moved = TOK.decode(ac)
    assert np.array_equal(moved.parents, sk.reordered(sk.bfs_order).parents)


def test_bone_pair_repairs_are_reported():
    hier, spatial, _ = BASELINES
    a, b, c = [1, 1, 1], [1, 1, 9], [1, 9, 9]
    # a->b, b->c, c->b (second parent for b), b->b (self loop), a->b again (duplicate)
    tokens = [128, *a, *b, *b, *c, *c, *b, *b, *b, *a, *b, 129]
    sk, rep = hier.decode_with_report(tokens)
    assert sk.parents.tolist() == [-1, 0, 1]
    assert rep.extra_parents == [(1, 2)] and rep.self_loops == [3] and rep.duplicate_bones == [4]
    # a 2-cycle with no parentless joint: spatial order has to guess the root
    tokens = [128, *a, *b, *b, *a, 129]
    sk, rep = spatial.decode_with_report(tokens)
    assert rep.root_guessed and sk.n_joints == 2


def test_chain_branch_repairs_are_reported():
    chain = BASELINES[2]
    a, b, c, d = [1, 1, 1], [1, 1, 9], [1, 9, 9], [9, 9, 9]
    tokens = [129, *a, *b, *c, 128, *[2, 2, 2], *d, 130]  # BRANCH parent matches nothing
    sk, rep = chain.decode_with_report(tokens)
    assert rep.unmatched_branches == [(3, 0)] and sk.parents.tolist() == [-1, 0, 1, 0]
    tokens = [129, *a, *b, *a, 128, *a, *d, 130]  # two earlier joints sit at a
    sk, rep = chain.decode_with_report(tokens)
    assert rep.ambiguous_branches == [3] and sk.parents.tolist() == [-1, 0, 1, 2]


@pytest.mark.parametrize(
    "tok_index, tokens, message",
    [
        (0, [], "position 0: got the end of the sequence, expected BOS"),
        (0, [128, 1, 2, 3, 4, 5], "ended without EOS"),
        (0, [128, 1, 2, 3, 4, 5, 129], "position 6: got EOS, expected 1 more coordinate"),
        (0, [128, 1, 2, 3, 4, 5, 128, 129], "position 6: got BOS, expected a coordinate bin"),
        (0, [128, 129], "expected a bone"),
        (0, [128, 1, 2, 3, 4, 5, 6, 129, 5], "position 8: got coordinate bin 5, expected PAD"),
        (2, [129, 128, 1, 2, 3, 4, 5, 6, 130], "position 1: got BRANCH, expected the root"),
        (2, [129, 1, 2, 3, 128, 128, 130], "position 5: got BRANCH, expected the x coordinate"),
        (2, [129, 1, 2, 130], "position 3: got EOS, expected the z coordinate of the root"),
    ],
)
def test_malformed_baseline_streams(tok_index, tokens, message):
    with pytest.raises(TokenizationError, match=message):
        BASELINES[tok_index].decode(tokens)


def test_bone_pairs_cannot_hold_a_single_joint():
    with pytest.raises(TokenizationError, match="single joint"):
        BASELINES[0].encode(Skeleton([[0.0, 0.0, 0.0]], [-1]))


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(2, 30), st.integers(0, 2**32 - 1), st.sampled_from([0, 1, 2]))
def test_fuzzed_baseline_streams_give_a_tree_or_tokenization_error(n, seed, which):
    rng = np.random.default_rng(seed)
    tok = BASELINES[which]
    tokens = tok.encode(random_tree(rng, n, spread=int(rng.choice([4, 128]))))
    for _ in range(int(rng.integers(1, 4))):
        i = int(rng.integers(len(tokens)))
        if rng.random() < 0.7:
            tokens[i] = int(rng.integers(tok.n_bins))  # a wrong coordinate: needs repair
        else:
            tokens.insert(i, int(rng.integers(tok.vocab_size)))
    try:
        sk, report = tok.decode_with_report(tokens)
    except TokenizationError as e:
        assert "position" in str(e) or "bone" in str(e)
        return
    assert isinstance(sk, Skeleton) and sk.n_joints == report.n_joints


# ---------------------------------------------------------------------- pictures and names
def test_token_strings_name_axes_and_specials():
    sk = Skeleton([[0.0, 0.0, -0.4], [0.0, 0.0, 0.2]], [-1, 0])
    names = TOK.token_strings(TOK.encode(sk))
    assert names == ["BOS", "x64", "y64", "z12", "E2", "x64", "y64", "z89", "E1", "E2", "EOS"]


def test_allowed_table_and_token_strip():
    import matplotlib

    matplotlib.use("Agg")
    from autoconnect_lite.tokenizer.drawing import allowed_table, draw_tokens

    sk = random_tree(np.random.default_rng(3), 9)
    tokens = TOK.encode(sk)
    table, kinds = allowed_table(TOK, tokens)
    assert table.shape == (len(tokens), 6) and kinds[0] == "coordinate"
    assert table[0].tolist() == [False, False, False, True, False, False]  # only BOS first
    assert table[-1, kinds.index("EOS")]  # EOS was allowed where it was written
    ax = draw_tokens(TOK, tokens, per_row=10)
    assert len(ax.patches) == len(tokens) and len(ax.texts) == len(tokens)
    with pytest.raises(TokenizationError):
        allowed_table(TOK, tokens[:5] + [TOK.E1])


def test_bench_tokenizer_prints_speed_and_length_table(capsys):
    from autoconnect_lite.cli import main

    assert main(["bench", "tokenizer", "--count", "8"]) == 0
    out = capsys.readouterr().out
    assert "8 zoo characters" in out and "grammar:" in out and "steps/s" in out
    for scheme in ("Auto-Connect", "Magic-hier", "Magic-spatial", "Chain (UniRig)"):
        assert scheme in out
    magic_line = next(line for line in out.splitlines() if line.strip().startswith("Magic-hier "))
    assert magic_line.split()[-1] == "1.000"
    assert main(["bench", "tokenizer", "--count", "0"]) == 2


def test_lenient_decoding_stops_at_an_entry_that_is_no_id():
    tokens = [TOK.BOS, 1, 2, 3, TOK.E2, 4, 5, 6, 999, 7]
    assert TOK.decode_prefix(tokens).n_joints == 2
    with pytest.raises(TokenizationError, match="position 8: token 999 is not an id"):
        TOK.decode(tokens)
    with pytest.raises(TokenizationError, match="position 8: token 999"):
        TOK.level_ids(tokens)
    complete = TOK.encode(random_tree(np.random.default_rng(4), 3))
    with pytest.raises(TokenizationError, match="token -1 is not an id"):
        TOK.decode(complete + [-1])


def test_grammar_refuses_non_integer_tokens():
    g = TOK.grammar()
    with pytest.raises(TokenizationError, match=r"position 0: token 3\.5 is not an integer id"):
        g.feed(3.5)
    g.feed(np.int64(TOK.BOS))
    g.feed(torch.tensor(7))
    assert g.position == 2


def test_baseline_specials_out_of_place_are_named():
    hier, _, chain = BASELINES
    with pytest.raises(TokenizationError, match="position 3: got BOS, expected a coordinate"):
        hier.decode([128, 1, 2, 128, 4, 5, 6, 129])
    with pytest.raises(TokenizationError, match="position 4: got PAD, expected a coordinate"):
        chain.decode([129, 1, 2, 3, 131, 130])
    with pytest.raises(TokenizationError, match="position 3: got BOS, expected the z"):
        chain.decode([129, 1, 2, 129, 130])


def test_every_tokenizer_is_a_tokenizer_and_the_registry_builds_them():
    from autoconnect_lite.tokenizer import (
        TOKENIZERS,
        ChainTokenizer,
        MagicHierTokenizer,
        MagicSpatialTokenizer,
        Tokenizer,
        make_tokenizer,
    )

    for cls in (AutoConnectTokenizer, MagicHierTokenizer, MagicSpatialTokenizer, ChainTokenizer):
        assert isinstance(cls(bits=5), Tokenizer)
    for name, cls in TOKENIZERS.items():
        tok = make_tokenizer(name, bits=6)
        assert type(tok) is cls and tok.bits == 6
    with pytest.raises(
        ValueError, match="unknown tokenizer 'chain'; choose 'autoconnect', 'magic_hier'"
    ):
        make_tokenizer("chain")
