"""Sampling: constrained decoding always valid, KV cache, greedy / temperature / top-p."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from autoconnect_lite.model import RigFormer, RigFormerConfig
from autoconnect_lite.pretrain.sample import (
    SamplingOptions,
    evaluate_on_zoo,
    evaluate_refinements_on_zoo,
    generate,
    nucleus_mask,
    predict_character,
    predict_chosen,
    predict_skeletons,
    shape_points,
)
from autoconnect_lite.tokenizer import AutoConnectTokenizer, stream_level_ids
from autoconnect_lite.zoo import FAMILIES, TEST_SEED_START, make_character


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return RigFormer(RigFormerConfig.preset("tiny", max_len=160)).eval()


@pytest.fixture(scope="module")
def points(model):
    rng = np.random.default_rng(0)
    return rng.normal(size=(2, model.config.n_points, 6)).astype(np.float32)


def test_constrained_sampling_always_decodes_to_a_tree(model, points):
    tok = AutoConnectTokenizer()
    for max_length in (40, None):
        opts = SamplingOptions(temperature=1.5, max_length=max_length)
        preds = predict_skeletons(model, points, n_candidates=4, options=opts, seed=3)
        assert len(preds) == 8
        for p in preds:
            assert p.valid, p.error
            assert p.tokens[0] == tok.BOS and p.tokens[-1] == tok.EOS
            assert len(p.tokens) <= (max_length or model.config.max_len)
            assert len(tok.encode(p.skeleton)) == len(p.tokens)  # the same tree, re-encoded


def test_unconstrained_sampling_of_an_untrained_model_is_not_a_tree(model, points):
    opts = SamplingOptions(temperature=1.0, constrained=False)
    preds = predict_skeletons(model, points, n_candidates=4, options=opts, seed=0)
    assert not all(p.valid for p in preds)
    assert all(p.error for p in preds if not p.valid)


@pytest.mark.parametrize("temperature", [0.0, 1.0])
def test_kv_cache_writes_the_same_tokens(model, points, temperature):
    a = generate(model, points, 2, SamplingOptions(temperature=temperature, max_length=60), seed=5)
    b = generate(
        model,
        points,
        2,
        SamplingOptions(temperature=temperature, max_length=60, use_cache=False),
        seed=5,
    )
    assert a == b


def test_a_parent_embedding_decodes_the_same_with_and_without_the_cache(model, points):
    torch.manual_seed(1)
    parent = RigFormer(model.config.replace(parent_embedding=True)).eval()
    with torch.no_grad():
        parent.parent_proj.weight.normal_()
    options = SamplingOptions(temperature=1.0, max_length=80)
    a = generate(parent, points, 2, options, seed=5)
    b = generate(
        parent, points, 2, SamplingOptions(temperature=1.0, max_length=80, use_cache=False), seed=5
    )
    assert a == b
    assert all(p.valid for p in predict_skeletons(parent, points, 2, options, seed=5))


def test_greedy_is_deterministic_and_tiny_top_p_is_greedy(model, points):
    greedy = generate(model, points, 1, SamplingOptions(max_length=60))
    assert greedy == generate(model, points, 1, SamplingOptions(max_length=60))
    nucleus = generate(
        model, points, 1, SamplingOptions(temperature=1.0, top_p=1e-6, max_length=60), seed=9
    )
    assert nucleus == greedy
    hot = generate(model, points, 3, SamplingOptions(temperature=2.0, max_length=60), seed=1)
    assert len({tuple(s) for s in hot}) > 1  # candidates differ when sampling


def test_nucleus_mask_keeps_the_smallest_most_probable_set_reaching_top_p():
    rng = np.random.default_rng(4)
    probs = torch.softmax(torch.tensor(rng.normal(size=(50, 30)) * 2), dim=-1)
    for top_p in (0.05, 0.5, 0.9):
        keep = nucleus_mask(probs, top_p)
        for p, k in zip(probs, keep, strict=True):
            kept = p[k]
            assert kept.sum() >= top_p  # the kept mass reaches top_p ...
            assert kept.sum() - kept.min() < top_p  # ... and no smaller set does
            if (~k).any():
                assert p[~k].max() <= kept.min()  # ... of the most probable tokens
    # a mass that reaches top_p exactly stops there: 0.5 + 0.25 = 0.75
    exact = nucleus_mask(torch.tensor([0.125, 0.5, 0.125, 0.25], dtype=torch.float64), 0.75)
    assert exact.tolist() == [False, True, False, True]
    assert nucleus_mask(probs, 1.0).all()


def test_sampling_options_and_inputs_are_checked(model, points):
    with pytest.raises(ValueError, match="temperature"):
        SamplingOptions(temperature=-1)
    with pytest.raises(ValueError, match="top_p"):
        SamplingOptions(top_p=0)
    with pytest.raises(ValueError, match=r"\(N, 6\)"):
        generate(model, points[..., :3])
    with pytest.raises(ValueError, match="n_candidates"):
        generate(model, points, 0)
    magic = RigFormer(RigFormerConfig.preset("tiny", tokenizer="magic_hier", vocab_size=133))
    with pytest.raises(ValueError, match="constrained=False"):
        generate(magic, points)


def test_baseline_predictions_record_the_repairs_of_their_decoder(points):
    from autoconnect_lite.pretrain.sample import decode_prediction
    from autoconnect_lite.tokenizer import MagicHierTokenizer

    tok = MagicHierTokenizer()
    sk = make_character("biped", 3).skeleton
    seq = tok.encode(sk)
    clean = decode_prediction(seq, tok)
    assert clean.valid and clean.is_tree and clean.skeleton.n_joints == sk.n_joints
    broken = list(seq)
    broken[4:7] = [5, 5, 5]  # the first bone's child moves away: later bones lose their parent
    broken[10:13] = [100, 100, 100]  # a bone whose parent endpoint matches no joint
    repaired = decode_prediction(broken, tok)
    assert repaired.valid and not repaired.is_tree and repaired.repairs
    magic = RigFormer(
        RigFormerConfig.preset("tiny", tokenizer="magic_hier", vocab_size=tok.vocab_size)
    )
    preds = predict_skeletons(
        magic, points, 2, SamplingOptions(constrained=False, temperature=1.0, max_length=50)
    )
    assert len(preds) == 4
    for p in preds:  # each prediction is the strict decoding of its own tokens
        assert p.tokens[0] == tok.BOS and len(p.tokens) <= 50
        assert p.valid == (p.error is None)
        again = decode_prediction(p.tokens, tok)
        assert (again.valid, again.error, again.repairs) == (p.valid, p.error, p.repairs)
        assert not p.valid or again.skeleton == p.skeleton


def test_stream_level_ids_match_the_tokenizer():
    tok = AutoConnectTokenizer()
    for i, family in enumerate(FAMILIES):
        sk = make_character(family, i).skeleton
        seq = tok.encode(sk)
        assert stream_level_ids(seq, tok) == list(tok.level_ids(seq))


def test_predict_character_and_evaluate_on_zoo(model, tube_character):
    preds = predict_character(
        model,
        tube_character.normalized()[0].mesh,
        n_candidates=2,
        options=SamplingOptions(max_length=50),
    )
    assert len(preds) == 2 and all(p.valid for p in preds)
    pts = shape_points(tube_character.mesh, 64, seed=1)
    assert pts.shape == (64, 6) and np.allclose(np.linalg.norm(pts[:, 3:], axis=1), 1, atol=1e-5)
    report, extra, preds = evaluate_on_zoo(
        model, TEST_SEED_START, 2, SamplingOptions(max_length=60), progress=False
    )
    summary = report.summary(extra)
    assert summary["count"] == 2 and summary["valid_rate"] == 1.0
    assert {"cd_j2j", "r_ted", "total", "mean_tokens", "seconds_per_character"} <= set(summary)
    assert summary["not_a_tree_rate"] == 0.0


def test_evaluate_on_zoo_scores_the_characters_its_knobs_name(model):
    # lesson 07's held-out-family and pose-shift tests: the knobs must reach the characters
    opts = SamplingOptions(max_length=60)
    rest, _, _ = evaluate_on_zoo(model, TEST_SEED_START, 2, opts, progress=False, families=["fish"])
    posed, _, _ = evaluate_on_zoo(
        model, TEST_SEED_START, 2, opts, progress=False, families=["fish"], pose="contact"
    )
    assert rest.ids == posed.ids == [f"fish/{TEST_SEED_START}", f"fish/{TEST_SEED_START + 1}"]
    assert "contact pose" in posed.title and "pose" not in rest.title
    assert not np.array_equal(rest.column("cd_j2j"), posed.column("cd_j2j"))


def test_the_chosen_candidate_is_the_models_most_likely_per_token(model, points):
    from autoconnect_lite.model.likelihood import sequence_log_likelihoods

    sampled = SamplingOptions(temperature=1.0, top_p=0.95)
    chosen = predict_chosen(model, points, 3, sampled, seed=4)
    greedy = predict_skeletons(model, points, 1, SamplingOptions())
    others = predict_skeletons(model, points, 2, sampled, seed=4)
    for s, pick in enumerate(chosen):
        cands = [greedy[s], *others[2 * s : 2 * s + 2]]
        assert pick.tokens in [c.tokens for c in cands]
        scores = sequence_log_likelihoods(
            model, points[s], [c.tokens for c in cands], per_token=True
        )
        best = max(range(3), key=lambda i: scores[i] if cands[i].valid else -np.inf)
        assert pick.tokens == cands[best].tokens
    assert [p.tokens for p in predict_chosen(model, points, 1, sampled)] == [
        g.tokens for g in greedy
    ]


def test_the_implicit_reward_chooser_ranks_by_the_log_ratio_to_the_reference(model, points):
    from autoconnect_lite.model.likelihood import sequence_log_likelihoods

    torch.manual_seed(1)
    reference = RigFormer(model.config).eval()
    sampled = SamplingOptions(temperature=1.0, top_p=0.95)
    chosen = predict_chosen(model, points, 4, sampled, seed=7, reference=reference)
    greedy = predict_skeletons(model, points, 1, SamplingOptions())
    others = predict_skeletons(model, points, 3, sampled, seed=7)
    for s, pick in enumerate(chosen):
        cands = [greedy[s], *others[3 * s : 3 * s + 3]]
        tokens = [c.tokens for c in cands]
        ratio = np.subtract(
            sequence_log_likelihoods(model, points[s], tokens),
            sequence_log_likelihoods(reference, points[s], tokens),
        )
        ratio[[not c.valid for c in cands]] = -np.inf
        assert pick.tokens == tokens[int(np.argmax(ratio))]
    # against itself every log-ratio is 0: the first (greedy) candidate is kept
    same = predict_chosen(model, points, 4, sampled, seed=7, reference=model)
    assert [p.tokens for p in same] == [g.tokens for g in greedy]
    with pytest.raises(ValueError, match="candidates > 1"):
        evaluate_on_zoo(model, TEST_SEED_START, 1, reference=reference, progress=False)


def test_candidates_must_be_sampled_after_the_first(model):
    with pytest.raises(ValueError, match="sampled"):
        evaluate_on_zoo(model, TEST_SEED_START, 1, SamplingOptions(), candidates=2, progress=False)


def test_evaluate_on_zoo_reports_joints_outside_and_refines_when_asked(model):
    from autoconnect_lite.pretrain.refine import refine_with_field, snap_joints
    from autoconnect_lite.scoring.surface import SurfaceField, outside_rate

    opts = SamplingOptions(max_length=60)
    plain, _, raw = evaluate_on_zoo(model, TEST_SEED_START, 2, opts, progress=False)
    snapped, _, refined = evaluate_on_zoo(
        model, TEST_SEED_START, 2, opts, progress=False, refine="snap"
    )
    for i, (family, seed) in enumerate(
        [(FAMILIES[0], TEST_SEED_START), (FAMILIES[1], TEST_SEED_START + 1)]
    ):
        character = make_character(family, seed)
        field = SurfaceField.from_mesh(character.mesh)
        row = plain.rows[i].values
        assert row["outside_rate"] == outside_rate(raw[i].skeleton.joints, field)
        assert row["joint_ratio"] == raw[i].skeleton.n_joints / character.skeleton.n_joints
        # the same tree, its joints snapped (and siblings written level kept level: heights only)
        snapped_only = snap_joints(raw[i].skeleton, field)[0]
        assert refined[i].skeleton == refine_with_field(raw[i].skeleton, field, "snap")
        assert np.array_equal(refined[i].skeleton.parents, raw[i].skeleton.parents)
        np.testing.assert_array_equal(refined[i].skeleton.joints[:, :2], snapped_only.joints[:, :2])
        assert refined[i].tokens == raw[i].tokens
        assert snapped.rows[i].values["outside_rate"] <= row["outside_rate"]
    with pytest.raises(ValueError, match="refine must be one of"):
        evaluate_on_zoo(model, TEST_SEED_START, 1, opts, progress=False, refine="sharpen")


def test_several_refinements_score_one_decoding(model, monkeypatch):
    from autoconnect_lite.pretrain import sample

    opts = SamplingOptions(max_length=60)
    alone = {
        r: evaluate_on_zoo(model, TEST_SEED_START, 2, opts, progress=False, refine=r)
        for r in ("none", "snap")
    }
    calls = []
    decode = sample.predict_skeletons
    monkeypatch.setattr(
        sample, "predict_skeletons", lambda *a, **k: calls.append(1) or decode(*a, **k)
    )
    together = evaluate_refinements_on_zoo(
        model, TEST_SEED_START, 2, ("none", "snap"), opts, progress=False, batch=2
    )
    assert len(calls) == 1  # one batch, decoded once for both refinements
    for stage, (report, extra, preds) in together.items():
        want, want_extra, want_preds = alone[stage]
        assert [r.values for r in report.rows] == [r.values for r in want.rows]
        assert [p.skeleton for p in preds] == [p.skeleton for p in want_preds]
        assert extra["mean_tokens"] == want_extra["mean_tokens"]
    with pytest.raises(ValueError, match="refine must be one of"):
        evaluate_refinements_on_zoo(model, TEST_SEED_START, 1, ("snap", "sharpen"), opts)
