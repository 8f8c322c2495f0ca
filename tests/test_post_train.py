"""DPO post-training: preference data (candidates, rewards, the pair rule, the cache) and the
training loop (the preferred sequence gains probability relative to the reference)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from conftest import handmade_preference_set

from autoconnect_lite.cli import main
from autoconnect_lite.dpo.pairs import preference_pairs
from autoconnect_lite.dpo.post_train import DPOConfig, post_train
from autoconnect_lite.dpo.preferences import (
    PreferenceConfig,
    PreferenceSet,
    build_preference_set,
    cached_preference_set,
    pair_candidates,
)
from autoconnect_lite.model import RigFormer, RigFormerConfig, load_checkpoint, save_checkpoint
from autoconnect_lite.model.likelihood import sequence_log_likelihoods
from autoconnect_lite.pretrain.data import cached_character_set
from autoconnect_lite.pretrain.sample import decode_prediction
from autoconnect_lite.pretrain.training_data import TrainingData
from autoconnect_lite.reward import RewardModel
from autoconnect_lite.tokenizer import make_tokenizer
from autoconnect_lite.zoo import TEST_SEED_START


@pytest.fixture
def tiny_checkpoint(tmp_path):
    torch.manual_seed(0)
    torch.set_num_threads(1)
    return save_checkpoint(RigFormer(RigFormerConfig.preset("tiny")), tmp_path / "tiny")


def test_preference_set_scores_candidates_and_keeps_the_pairs_of_the_rule(cache, tiny_checkpoint):
    model = load_checkpoint(tiny_checkpoint)
    config = PreferenceConfig(count=3, candidates=3, threshold=0.5, margin=0.1)
    prefs = build_preference_set(model, config, progress=False)
    tokenizer = make_tokenizer("autoconnect")
    data = cached_character_set(3, 0, progress=False)
    expected_pairs = []
    for c in range(3):
        gt = data.skeleton(c)
        assert prefs.ground_truth(c) == tokenizer.encode(gt)
        cands = [decode_prediction(prefs.candidate(c, k), tokenizer) for k in range(3)]
        assert all(p.valid for p in cands)  # grammar-constrained: always trees
        assert np.allclose(prefs.rewards[c], RewardModel(gt).totals(p.skeleton for p in cands))
        expected_pairs += [(c, g, b) for g, b in preference_pairs(prefs.rewards[c], 0.5, 0.1)]
    assert [tuple(p) for p in prefs.pairs] == expected_pairs
    assert prefs.points.shape == (3, model.config.n_points, 6)
    stats = prefs.stats()
    assert stats["pairs"] == len(expected_pairs) and stats["characters"] == 3
    assert np.isclose(stats["discarded_share"], 1 - len(expected_pairs) / 9)
    assert np.isclose(
        stats["discarded_both_low_share"] + stats["discarded_close_share"], stats["discarded_share"]
    )
    assert np.all(prefs.reward_gaps() > 0.1)


def test_greedy_first_makes_candidate_zero_the_greedy_skeleton(cache, tiny_checkpoint):
    from autoconnect_lite.pretrain.sample import generate

    model = load_checkpoint(tiny_checkpoint)
    prefs = build_preference_set(
        model, PreferenceConfig(count=2, candidates=3, greedy_first=True), progress=False
    )
    greedy = generate(model, prefs.points, 1)
    assert [prefs.candidate(c, 0) for c in range(2)] == greedy
    assert prefs.candidate_tokens.shape[:2] == (2, 3)
    stats = prefs.stats()
    assert stats["greedy_preferred_pairs"] == int((prefs.pairs[:, 1] == 0).sum())
    assert stats["greedy_dispreferred_pairs"] == int((prefs.pairs[:, 2] == 0).sum())
    assert np.isclose(stats["greedy_reward_mean"], prefs.rewards[:, 0].mean())


def test_beats_greedy_keeps_the_pairs_of_the_rule_that_point_past_the_greedy_answer(
    cache, tiny_checkpoint
):
    model = load_checkpoint(tiny_checkpoint)
    common = {"count": 3, "candidates": 4, "threshold": 0.5, "margin": 0.1}
    everything = build_preference_set(model, PreferenceConfig(**common), progress=False)
    prefs = build_preference_set(
        model, PreferenceConfig(**common, pairing="beats_greedy"), progress=False
    )
    assert np.array_equal(prefs.rewards, everything.rewards)  # the same candidates
    r = prefs.rewards
    expected = [tuple(p) for p in everything.pairs if r[p[0], p[1]] > r[p[0], 0]]
    assert [tuple(p) for p in prefs.pairs] == expected
    assert not (prefs.pairs[:, 1] == 0).any()  # greedy never wins a kept pair
    stats = prefs.stats()
    assert np.isclose(
        stats["discarded_both_low_share"]
        + stats["discarded_close_share"]
        + stats["discarded_not_past_greedy_share"],
        stats["discarded_share"],
    )
    with pytest.raises(ValueError, match="greedy_first"):
        PreferenceConfig(pairing="beats_greedy", greedy_first=False)
    with pytest.raises(ValueError, match="pairing must be one of"):
        PreferenceConfig(pairing="best")


def test_a_longer_preference_set_is_its_chunks_joined(cache, tiny_checkpoint):
    config = PreferenceConfig(count=3, candidates=2, threshold=0.0, margin=0.0)
    whole, paths = cached_preference_set(tiny_checkpoint, config, progress=False, chunk=2)
    assert len(paths) == 2 and all(p.is_file() for p in paths)
    # the first chunk is the file a two-character set reads: a longer set reuses it
    head, [head_path] = cached_preference_set(
        tiny_checkpoint, dataclasses.replace(config, count=2), progress=False, chunk=2
    )
    tail, _ = cached_preference_set(
        tiny_checkpoint, dataclasses.replace(config, count=1, seed_start=2), progress=False
    )
    assert head_path == paths[0]
    assert whole.seeds.tolist() == [0, 1, 2] and whole.config["count"] == 3
    assert np.array_equal(whole.rewards, np.concatenate([head.rewards, tail.rewards]))
    for c, part, i in ((0, head, 0), (1, head, 1), (2, tail, 0)):
        assert whole.candidate(c, 1) == part.candidate(i, 1)
        assert whole.ground_truth(c) == part.ground_truth(i)
    # the joined pairs are the rule's pairs of the joined rewards, numbered across chunks
    assert np.array_equal(whole.pairs, pair_candidates(whole.rewards, 0.0, 0.0))
    with pytest.raises(ValueError, match="do not follow each other"):
        PreferenceSet.concatenate([tail, head])


def test_preference_cache_is_named_by_weights_and_recipe(cache, tiny_checkpoint):
    config = PreferenceConfig(count=2, candidates=2)
    first, [path] = cached_preference_set(tiny_checkpoint, config, progress=False)
    again, [path2] = cached_preference_set(tiny_checkpoint, config, progress=False)
    assert path == path2 and path.is_file()
    assert np.array_equal(first.candidate_tokens, again.candidate_tokens)
    assert again.config["checkpoint_weights"] in path.name
    _, [other] = cached_preference_set(
        tiny_checkpoint, PreferenceConfig(count=2, candidates=3), progress=False
    )
    assert other != path
    # another pair rule or pairing reuses the sampling and re-pairs its rewards
    strict = PreferenceConfig(
        count=2, candidates=2, threshold=0.0, margin=0.0, pairing="beats_greedy"
    )
    repaired, [path3] = cached_preference_set(tiny_checkpoint, strict, progress=False)
    assert path3 == path and np.array_equal(repaired.rewards, first.rewards)
    r = first.rewards
    expected = [(c, 1, 0) for c in range(2) if r[c, 1] > r[c, 0]]
    assert [tuple(p) for p in repaired.pairs] == expected
    assert repaired.config["pairing"] == "beats_greedy"
    with pytest.raises(ValueError, match="sampled by"):
        first.repaired(PreferenceConfig(count=2, candidates=2, temperature=0.5))
    np.savez(cache / "bad.npz", pairs=np.zeros((1, 3)))
    with pytest.raises(ValueError, match="missing"):
        PreferenceSet.load(cache / "bad.npz")


@pytest.mark.parametrize("loss", ["reward_weighted", "plain", "ipo", "dpo_positive"])
def test_dpo_raises_the_preferred_sequence_relative_to_the_reference(
    cache, tiny_checkpoint, tmp_path, loss
):
    ref = load_checkpoint(tiny_checkpoint)
    prefs = handmade_preference_set(ref)
    config = DPOConfig(
        loss=loss, sft_weight=0.0, lr=3e-3, warmup_steps=1, steps=12, pairs_per_step=2
    )
    summary = post_train(
        tiny_checkpoint, prefs, config, tmp_path / "dpo", val_every=0, val_count=1, progress=False
    )
    policy = load_checkpoint(tmp_path / "dpo")

    def margin(model):
        out = []
        for c in range(2):
            lp = sequence_log_likelihoods(
                model, prefs.points[c], [prefs.candidate(c, 0), prefs.candidate(c, 1)]
            )
            out.append(lp[0] - lp[1])
        return np.array(out)

    assert np.all(margin(policy) > margin(ref) + 1.0)
    rows = [json.loads(r) for r in (tmp_path / "dpo" / "train_log.jsonl").read_text().splitlines()]
    train_rows = [r for r in rows if r["kind"] == "train"]
    assert train_rows[-1]["accuracy"] == 1.0 and train_rows[-1]["dpo"] < train_rows[0]["dpo"]
    first, last = train_rows[0]["margin"], train_rows[-1]["margin"]
    if loss == "ipo":  # IPO regresses beta * h onto beta / (2 beta) = 0.5 instead of pushing it
        assert abs(last - 0.5) < abs(first - 0.5)
    else:
        assert last > first
    assert summary["steps"] == 12 and summary["val_after"]["kind"] == "val"
    assert json.loads((tmp_path / "dpo" / "dpo_config.json").read_text())["loss"] == loss


def test_config_and_command_reject_bad_settings(tmp_path, capsys):
    with pytest.raises(ValueError, match="loss"):
        DPOConfig(loss="ppo")
    with pytest.raises(ValueError, match="trains nothing"):
        DPOConfig(loss="sft", sft_weight=0)
    assert DPOConfig(epochs=5, pairs_per_step=16).total_steps(100) == 32
    assert main(["train-dpo", "--init", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a RigFormer checkpoint" in err[0]


def test_compare_checkpoints_pairs_the_same_characters(tiny_checkpoint, tmp_path, capsys):
    from autoconnect_lite.paper.ablation import compare_checkpoints

    torch.manual_seed(1)
    long_name = "other_with_a_long_folder_name"  # longer than a 24-character column
    other = save_checkpoint(RigFormer(RigFormerConfig.preset("tiny")), tmp_path / long_name)
    result = compare_checkpoints([tiny_checkpoint, other], count=2, resamples=200, progress=False)
    a, b = result["summaries"]["tiny"], result["summaries"][long_name]
    change = result["changes"][long_name]["total"]
    assert np.isclose(change["mean_change"], b["total"] - a["total"])
    assert change["low"] <= change["mean_change"] <= change["high"]
    assert "tiny" not in result["changes"]
    with pytest.raises(ValueError, match="distinct names"):
        compare_checkpoints([tiny_checkpoint, tiny_checkpoint], count=1, progress=False)
    out = tmp_path / "cmp.json"
    assert (
        main(
            [
                "compare-rigs",
                "--checkpoints",
                str(tiny_checkpoint),
                str(other),
                "--count",
                "2",
                "--resamples",
                "100",
                "--no-progress",
                "--json",
                str(out),
                "--families",
                "snake",
                "--pose",
                "contact",
            ]
        )
        == 0
    )
    written = json.loads(out.read_text())
    assert written["baseline"] == "tiny"
    assert written["characters"] == {
        "seed_start": TEST_SEED_START,
        "count": 2,
        "shape": "base",
        "pose": "contact",
        "families": ["snake"],
        "refine": ["none"],
        "candidates": 1,
        "chooser": "greedy",
    }
    printed = capsys.readouterr().out
    assert f"{long_name} - tiny: total" in printed
    header = next(line for line in printed.splitlines() if line.startswith("metric"))
    assert header.split() == ["metric", "tiny", long_name]  # the names stay apart


def test_rounds_sample_each_round_from_the_previous_rounds_policy(cache, tiny_checkpoint, tmp_path):
    from autoconnect_lite.dpo.rounds import post_train_rounds, read_recipe
    from autoconnect_lite.model import weights_digest

    prefs_config = PreferenceConfig(count=2, candidates=3, threshold=0.0, margin=0.0)
    config = DPOConfig(steps=2, pairs_per_step=2, lr=1e-3)
    out = tmp_path / "rounds"
    summary = post_train_rounds(
        tiny_checkpoint,
        prefs_config,
        config,
        out,
        rounds=2,
        val_every=0,
        val_count=1,
        progress=False,
    )
    first, second = summary["rounds"]
    assert first["init"] == str(tiny_checkpoint) and second["init"] == str(out / "round_1")
    # round 2's candidates were sampled by round 1's weights, which differ from the start
    assert weights_digest(tiny_checkpoint) in first["preferences"][0]
    assert weights_digest(out / "round_1") in second["preferences"][0]
    assert weights_digest(out / "round_1") != weights_digest(tiny_checkpoint)
    assert weights_digest(out) == weights_digest(out / "round_2")
    from autoconnect_lite.model import ancestry

    chain = [weights_digest(out / "round_1"), weights_digest(tiny_checkpoint)]
    assert ancestry(out / "round_2") == chain
    assert json.loads((out / "summary.json").read_text())["rounds"][1]["round"] == 2
    with pytest.raises(ValueError, match="rounds must be"):
        post_train_rounds(tiny_checkpoint, prefs_config, config, out, rounds=0)
    # each round's folder holds its recipe, which reads back as the configs it ran with
    assert read_recipe(out / "round_2") == (prefs_config, config)
    (out / "round_2" / "dpo_config.json").write_text(json.dumps({"loss": "plain", "bta": 1}))
    with pytest.raises(ValueError, match=r"unknown DPOConfig keys \['bta'\]"):
        read_recipe(out / "round_2")
    with pytest.raises(
        FileNotFoundError, match=r"preference_stats\.json not found: .* is not a DPO checkpoint"
    ):
        read_recipe(tiny_checkpoint)


def test_sft_on_pretraining_data_trains_on_the_checkpoints_own_characters(cache, tmp_path):

    from autoconnect_lite.model import next_token_loss
    from autoconnect_lite.model.config import Augmentation
    from autoconnect_lite.pretrain.data import make_batch

    torch.manual_seed(0)
    # pre-trained on characters 10..12; the pairs are of characters 0 and 1
    data = TrainingData(train_count=3, train_seed_start=10)
    start = save_checkpoint(
        RigFormer(RigFormerConfig.preset("tiny")), tmp_path / "start", {"data": data.to_dict()}
    )
    prefs = handmade_preference_set(load_checkpoint(start))
    tokenizer = make_tokenizer("autoconnect")

    @torch.no_grad()
    def loss_on(model, train_set):
        batch = make_batch(
            train_set,
            range(len(train_set)),
            256,
            tokenizer,
            Augmentation(),
            np.random.default_rng(0),
        )
        logits = model(batch["points"], batch["tokens"], batch["level_ids"])
        return float(next_token_loss(logits, batch["tokens"], batch["attention_mask"]))

    own, paired = (
        cached_character_set(3, 10, progress=False),
        cached_character_set(2, 0, progress=False),
    )
    losses = {}
    for data in ("pretraining", "pairs"):
        dpo = DPOConfig(loss="sft", sft_data=data, lr=3e-3, warmup_steps=1, steps=10)
        post_train(start, prefs, dpo, tmp_path / data, val_every=0, val_count=1, progress=False)
        model = load_checkpoint(tmp_path / data)
        losses[data] = loss_on(model, own), loss_on(model, paired)
    assert losses["pretraining"][0] < losses["pairs"][0], "its own characters are what it learned"
    assert losses["pairs"][1] < losses["pretraining"][1], "the pair characters are what it learned"
    stored = json.loads((tmp_path / "pretraining" / "dpo_config.json").read_text())
    assert stored["sft_data"] == "pretraining"
    with pytest.raises(ValueError, match="sft_data must be one of"):
        DPOConfig(sft_data="everything")


def test_the_chosen_sft_term_is_the_loss_of_each_pairs_preferred_candidate(cache, tiny_checkpoint):
    import dataclasses

    from autoconnect_lite.dpo.post_train import (
        chosen_sft_term,
        pair_batch,
        pair_log_probs,
        sft_term,
    )

    model = load_checkpoint(tiny_checkpoint)
    prefs = handmade_preference_set(model)  # candidate 0 of each character is its ground truth
    tokenizer = make_tokenizer("autoconnect")
    both = np.array([0, 1])

    def chosen(p, idx):
        batch = pair_batch(p, tokenizer, idx)
        return float(chosen_sft_term(pair_log_probs(model, batch)[0], batch))

    with torch.no_grad():
        assert chosen(prefs, both) == pytest.approx(
            float(sft_term(model, prefs, tokenizer, both)), rel=1e-6
        )
        # the same candidates, the other one preferred: now it is the model's own output
        flipped = dataclasses.replace(prefs, pairs=np.array([[0, 1, 0], [1, 1, 0]]))
        own = chosen(flipped, both)
        assert own < float(sft_term(model, flipped, tokenizer, both)), (
            "its greedy output is likelier"
        )
        one = chosen(flipped, np.array([1]))
        assert own != pytest.approx(one)  # only the pairs asked for


def test_prefs_only_samples_the_characters_from_seed_start(
    cache, tiny_checkpoint, tmp_path, capsys
):
    args = ["train-dpo", "--init", str(tiny_checkpoint), "--prefs-only", "--no-progress"]
    args += ["--characters", "2", "--candidates", "2", "--seed-start", "900000"]
    assert main([*args, "--stats-json", str(tmp_path / "stats.json")]) == 0
    (path,) = cache.glob("candidates_*.npz")
    prefs = PreferenceSet.load(path)
    assert prefs.seeds.tolist() == [900000, 900001]  # validation characters, not training ones
    assert prefs.config["seed_start"] == 900000
    assert '"greedy_reward_mean"' in capsys.readouterr().out
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["checkpoint"] == str(tiny_checkpoint) and stats["characters"] == 2
    assert stats["preferences"]["seed_start"] == 900000
    assert stats["greedy_reward_mean"] == pytest.approx(float(prefs.rewards[:, 0].mean()))
    assert stats["best_sampled_reward_mean"] == pytest.approx(float(prefs.rewards[:, 1].mean()))
    # training on them is refused, in one line, before anything is sampled
    train = [a for a in args if a != "--prefs-only"] + ["--out", str(tmp_path / "o")]
    assert main(train) == 2
    assert "validation and test splits" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_compare_checkpoints_chooses_among_candidates_by_likelihood_or_implicit_reward(
    tiny_checkpoint, tmp_path
):
    from autoconnect_lite.model import dpo_reference
    from autoconnect_lite.paper.ablation import compare_checkpoints

    torch.manual_seed(2)
    dpo = save_checkpoint(
        RigFormer(RigFormerConfig.preset("tiny")),
        tmp_path / "dpo",
        extra={"stage": "dpo", "init": str(tiny_checkpoint)},
    )
    assert dpo_reference(dpo) == tiny_checkpoint
    result = compare_checkpoints(
        [tiny_checkpoint, dpo, dpo],
        count=2,
        resamples=100,
        progress=False,
        candidates=3,
        chooser=["likelihood", "likelihood", "implicit_reward"],
    )
    assert list(result["summaries"]) == ["tiny", "dpo", "dpo+implicit"]
    assert set(result["changes"]) == {"dpo", "dpo+implicit"}
    assert result["characters"]["chooser"] == ["likelihood", "likelihood", "implicit_reward"]
    assert result["characters"]["candidates"] == 3 and result["characters"]["temperature"] == 0.5
    with pytest.raises(ValueError, match="not a DPO-trained checkpoint"):
        compare_checkpoints(
            [tiny_checkpoint], count=1, progress=False, candidates=2, chooser="implicit_reward"
        )
    with pytest.raises(ValueError, match="one per checkpoint"):
        compare_checkpoints([tiny_checkpoint], count=1, progress=False, chooser=["a", "b"])


def test_compare_checkpoints_scores_each_refinement_as_its_own_column(tiny_checkpoint):
    from autoconnect_lite.paper.ablation import compare_checkpoints

    result = compare_checkpoints(
        [tiny_checkpoint], count=2, resamples=200, progress=False, refine=("none", "snap")
    )
    assert list(result["summaries"]) == ["tiny", "tiny+snap"] and result["baseline"] == "tiny"
    assert result["characters"]["refine"] == ["none", "snap"]
    plain, snapped = result["summaries"]["tiny"], result["summaries"]["tiny+snap"]
    assert snapped["outside_rate"] <= plain["outside_rate"]
    assert snapped["joint_ratio"] == plain["joint_ratio"]  # the snap keeps every joint
    change = result["changes"]["tiny+snap"]["outside_rate"]
    assert np.isclose(change["mean_change"], snapped["outside_rate"] - plain["outside_rate"])
    with pytest.raises(ValueError, match="each refinement once"):
        compare_checkpoints([tiny_checkpoint], count=1, progress=False, refine=("snap", "snap"))


def test_over_greedy_pairs_each_characters_best_sample_with_its_greedy_answer(
    cache, tiny_checkpoint
):
    model = load_checkpoint(tiny_checkpoint)
    common = {"count": 3, "candidates": 4, "threshold": 0.5, "margin": 0.1}
    prefs = build_preference_set(
        model, PreferenceConfig(**common, pairing="over_greedy"), progress=False
    )
    r = prefs.rewards
    expected = []
    for c in range(len(r)):
        best = 1 + int(np.argmax(r[c, 1:]))
        if r[c, best] - r[c, 0] > 0.1 and max(r[c, best], r[c, 0]) >= 0.5:
            expected.append((c, best, 0))
    assert [tuple(p) for p in prefs.pairs] == expected
    assert len(set(prefs.pairs[:, 0].tolist())) == len(prefs.pairs)  # one pair per character
    with pytest.raises(ValueError, match="greedy_first"):
        PreferenceConfig(pairing="over_greedy", greedy_first=False)


def test_compare_checkpoints_labels_the_medial_choice_and_needs_candidates(tiny_checkpoint):
    from autoconnect_lite.paper.ablation import compare_checkpoints

    result = compare_checkpoints(
        [tiny_checkpoint, tiny_checkpoint],
        count=2,
        resamples=100,
        progress=False,
        candidates=2,
        chooser=["likelihood", "medial"],
    )
    assert list(result["summaries"]) == ["tiny", "tiny+medial"]
    assert result["characters"]["chooser"] == ["likelihood", "medial"]
    with pytest.raises(ValueError, match="medial chooser chooses among candidates"):
        compare_checkpoints([tiny_checkpoint], count=1, progress=False, chooser="medial")
