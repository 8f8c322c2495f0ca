"""The shipped figures the lessons quote: each reader returns what the file beside the
checkpoint holds, and the accounts of DPO and of the skinning module state exactly the
stored figures and intervals."""

from __future__ import annotations

import json

import pytest

from autoconnect_lite.model import RigFormerConfig, weights_digest
from autoconnect_lite.model.checkpoint import dpo_reference
from autoconnect_lite.paper import shipped
from autoconnect_lite.paper.tables import PAPER_TABLES
from autoconnect_lite.paths import CHECKPOINTS, checkpoint_dir
from autoconnect_lite.scoring.registry import METRICS
from autoconnect_lite.zoo import TEST_SEED_START, VAL_SEED_START


def stored(name: str, filename: str) -> dict:
    return json.loads((checkpoint_dir(name) / filename).read_text())


def test_readers_return_the_files():
    assert shipped.training_summary("rigformer") == stored("rigformer", "summary.json")
    assert shipped.checkpoint_config("rigformer_dpo") == stored("rigformer_dpo", "config.json")
    rows = (checkpoint_dir("rigformer") / "train_log.jsonl").read_text().splitlines()
    log = shipped.training_log("rigformer")
    assert log == [json.loads(r) for r in rows if r.strip()]
    val = shipped.training_log("rigformer", kind="val")
    assert val and all(r["kind"] == "val" for r in val) and len(val) < len(log)


def test_a_missing_file_is_named():
    with pytest.raises(FileNotFoundError, match=r"summary\.json is missing"):
        shipped.training_summary("skinning")  # a skinning checkpoint has no summary.json
    with pytest.raises(FileNotFoundError, match="no shipped checkpoint 'nope'"):
        shipped.training_log("nope")


def test_the_budget_sentence_states_both_runs_and_refuses_unequal_ones():
    names = list(shipped.TOKENIZATION_ABLATION)  # the Auto-Connect side, then Magic-hier
    assert names[1] == "rigformer_magic_hier"
    a, b = (stored(n, "summary.json") for n in names)
    text = shipped.pretraining_budget(names)
    assert f"{a['steps']:,} steps of batch {a['batch_size']}" in text
    assert f"`{names[0]}` {a['train_seconds'] / 60:.1f} min" in text
    assert f"`rigformer_magic_hier` {b['train_seconds'] / 60:.1f} min" in text
    with pytest.raises(ValueError, match="did not have one budget"):
        shipped.pretraining_budget(["rigformer", "rigformer_dpo"])  # DPO: a few hundred steps
    with pytest.raises(ValueError, match="did not have one budget"):
        shipped.pretraining_budget(["rigformer", "rigformer_5400"])  # 8,000 vs 5,400 steps


def test_the_dpo_effect_is_the_stored_ablation():
    ablation = stored("rigformer_dpo", "ablation.json")
    # the baseline is the checkpoint DPO started from, and it is shipped
    assert ablation["baseline"] == shipped.DPO_START
    assert (checkpoint_dir(shipped.DPO_START) / "model.safetensors").is_file()
    effect = shipped.dpo_effect()
    assert effect.count == ablation["characters"]["count"]
    assert len(effect.changes) == len(shipped.DPO_KEYS)
    label = shipped.DPO_LABELS["rigformer_dpo"]
    for key in shipped.DPO_KEYS:
        c, want = effect.change(label, key), ablation["changes"]["rigformer_dpo"][key]
        assert (c.mean_diff, c.lo, c.hi) == (want["mean_change"], want["low"], want["high"])
    assert effect.summaries[label] == ablation["summaries"]["rigformer_dpo"]
    clear = {(c.method, c.key) for c in effect.clear}
    assert clear == {
        (label, k)
        for k in shipped.DPO_KEYS
        if ablation["changes"]["rigformer_dpo"][k]["low"] > 0
        or ablation["changes"]["rigformer_dpo"][k]["high"] < 0
    }
    text = effect.markdown()
    ted = ablation["changes"]["rigformer_dpo"]["tree_edit_distance"]
    assert f"{ted['mean_change']:+.3f} [{ted['low']:+.3f}, {ted['high']:+.3f}]" in text
    assert f"{len(effect.changes) * 0.05:.1f} of them would exclude 0 by chance" in text
    with pytest.raises(KeyError, match="no change of 'avg_l1'"):
        effect.change(label, "avg_l1")


@pytest.mark.parametrize(
    "dpo, start", [("rigformer_dpo", "rigformer"), ("rigformer_shape_dpo", "rigformer_shape")]
)
def test_a_shipped_dpo_checkpoint_was_post_trained_from_its_shipped_start(dpo, start):
    # its reference, its candidates' sampler and the ablation's baseline are today's start
    meta = stored(dpo, "config.json")["meta"]
    assert meta["stage"] == "dpo" and meta["init"] == f"data_samples/checkpoints/{start}"
    assert dpo_reference(checkpoint_dir(dpo)).resolve() == checkpoint_dir(start).resolve()
    prefs = stored(dpo, "preference_stats.json")
    assert prefs["config"]["checkpoint_weights"] == weights_digest(checkpoint_dir(start))
    # the course's variant: one pair per character, its best sample over the greedy answer
    assert prefs["config"]["pairing"] == "over_greedy" and prefs["config"]["greedy_first"]
    assert (
        prefs["greedy_preferred_pairs"] == 0 < prefs["greedy_dispreferred_pairs"] == prefs["pairs"]
    )
    summary = stored(dpo, "summary.json")
    assert (
        summary["pairs"] == prefs["pairs"]
        and summary["loss"] == stored(dpo, "dpo_config.json")["loss"]
    )
    # the recipe the README gives is the one the files record
    readme = (checkpoint_dir(dpo) / "README.md").read_text()
    recipe = stored(dpo, "dpo_config.json")
    for flag in (
        f"--characters {prefs['config']['count']}",
        f"--candidates {prefs['config']['candidates']}",
        f"--temperature {prefs['config']['temperature']}",
        f"--pairing {prefs['config']['pairing']}",
        f"--margin {prefs['config']['margin']}",
        f"--loss {recipe['loss']}",
        f"--sft-data {recipe['sft_data']}",
        f"--lr {recipe['lr']:g}".replace("e-0", "e-"),
    ):
        assert flag in readme, flag
    # both were trained with one recipe
    assert recipe == stored("rigformer_dpo", "dpo_config.json")


def test_the_skinning_effect_is_the_stored_evaluations_beside_table_2():
    effect = shipped.skinning_effect()
    geo, knn = stored("skinning", "evaluation.json"), stored("skinning_knn", "evaluation.json")
    assert effect.module["binding_error"] == geo["binding_error"]
    assert effect.baseline["recall"] == knn["recall"]
    directions = effect.directions()
    assert directions["binding_error"] == (
        "better" if geo["binding_error"] < knn["binding_error"] else "worse"
    )
    assert directions["precision"] == ("better" if geo["precision"] > knn["precision"] else "worse")
    text = effect.markdown()
    l1 = METRICS["avg_l1"]
    assert f"| avg_l1 | {l1.format(knn['avg_l1'])} | {l1.format(geo['avg_l1'])} |" in text
    paper = PAPER_TABLES["skinning"].rows
    assert (
        f"{l1.format(paper['RigNet']['avg_l1'])} → {l1.format(paper['RigNet*']['avg_l1'])}" in text
    )
    recall = METRICS["recall"]
    assert f"| recall | {recall.format(knn['recall'])} % |" in text
    assert f"{1 - knn['binding_error']:.1%} of the true influences" in text


@pytest.mark.parametrize("file", ["real_rigs.json", "real_rigs_before_end_joints.json"])
def test_the_real_rig_skinning_table_is_the_stored_one(file, tmp_path, monkeypatch):
    table = shipped.real_rig_skinning(file)
    raw = stored("skinning", file)["methods"]
    extra = {k: v for k, v in shipped.REAL_RIG_SKINNING_EXTRA_LABELS.items() if k in raw}
    assert list(table.methods) == [*shipped.REAL_RIG_SKINNING_LABELS.values(), *extra.values()]
    for name, label in {**shipped.REAL_RIG_SKINNING_LABELS, **extra}.items():
        assert table.mean(label, "avg_l1") == raw[name]["mean"]["avg_l1"]
    if file == "real_rigs.json":  # the newer table holds the default and both baselines
        assert len(extra) == len(shipped.REAL_RIG_SKINNING_EXTRA_LABELS)
    l1 = {label: table.mean(label, "avg_l1") for label in table.methods}
    assert table.best() == min(l1, key=l1.get)
    geo = raw["skinning (geodesic)"]
    row = next(line for line in table.markdown().splitlines() if line.startswith("| geodesic"))
    assert f"{geo['rigs']['CesiumMan']['avg_l1']:.3f}" in row
    assert f"{geo['mean']['recall']:.4f}" in row
    # a table without one of the methods is refused, naming it
    broken = {"methods": {k: v for k, v in raw.items() if k != "skinning_knn (knn)"}}
    (tmp_path / "skinning").mkdir()
    (tmp_path / "skinning" / "real_rigs.json").write_text(json.dumps(broken))
    monkeypatch.setattr(shipped, "checkpoint_dir", lambda name: tmp_path / name)
    with pytest.raises(ValueError, match="no figures for \\['skinning_knn \\(knn\\)'\\]"):
        shipped.real_rig_skinning()


@pytest.mark.parametrize("split", sorted(shipped.SKINNING_MIX_SPLITS))
def test_the_skinning_split_comparison_is_the_stored_one(split, tmp_path, monkeypatch):
    comparison = shipped.skinning_split_comparison(split)
    folder, file = shipped.SKINNING_MIX_SPLITS[split].split("/")
    raw = stored(folder, file)
    assert comparison.characters == raw["characters"]
    assert comparison.summaries["k-nearest"] == raw["summaries"]["mix_knn"]
    assert comparison.changes == raw["changes"]["mix_geodesic"]
    l1 = raw["changes"]["mix_geodesic"]["avg_l1"]
    row = next(line for line in comparison.markdown().splitlines() if line.startswith("| avg_l1"))
    assert f"{l1['mean_change']:+.4f} [{l1['low']:+.4f}, {l1['high']:+.4f}]" in row
    assert f"{100 * l1['relative_change']:+.1f} %" in row
    if split == "hard":
        assert raw["characters"]["pose"] == "contact" and raw["characters"]["detail"] == "dense"
    # a comparison of other checkpoints, or one without an interval, is refused
    (tmp_path / folder).mkdir()
    monkeypatch.setattr(shipped, "CHECKPOINTS", tmp_path)
    other = {**raw, "summaries": {**raw["summaries"], "extra": {}}}
    (tmp_path / folder / file).write_text(json.dumps(other))
    with pytest.raises(ValueError, match="does not compare mix_knn and mix_geodesic"):
        shipped.skinning_split_comparison(split)
    changes = {k: v for k, v in raw["changes"]["mix_geodesic"].items() if k != "recall"}
    (tmp_path / folder / file).write_text(json.dumps({**raw, "changes": {"mix_geodesic": changes}}))
    with pytest.raises(ValueError, match="no interval for recall"):
        shipped.skinning_split_comparison(split)
    with pytest.raises(ValueError, match="unknown split"):
        shipped.skinning_split_comparison("easy")


@pytest.mark.parametrize("name", sorted(shipped.ABLATIONS))
def test_each_ablation_account_states_its_stored_comparison(name):
    source, _ = shipped.ABLATIONS[name]
    ablation = json.loads((CHECKPOINTS / source).read_text())
    effect = shipped.ablation_effect(name)
    assert effect.count == ablation["characters"]["count"]
    # the characters are those the account names
    pose, families = {
        "recipe": ("rest", None),
        "pose_shift": ("contact", None),
        "held_out": ("rest", ["quadruped"]),
    }[name]
    knobs = ablation["characters"]
    assert (knobs["pose"], knobs["families"], knobs["shape"]) == (pose, families, "base")
    assert knobs["seed_start"] == TEST_SEED_START
    assert effect.baseline == shipped.ABLATION_LABELS[ablation["baseline"]]
    assert effect.methods == [shipped.ABLATION_LABELS[n] for n in ablation["changes"]]
    for folder, changes in ablation["changes"].items():
        for key in shipped.ABLATION_KEYS:
            c, want = effect.change(shipped.ABLATION_LABELS[folder], key), changes[key]
            assert (c.mean_diff, c.lo, c.hi) == (want["mean_change"], want["low"], want["high"])
    text = effect.markdown()
    assert f"`{source}`: the same {effect.count} " in text
    every = len(effect.clear) == len(effect.changes)
    assert ("Every interval excludes 0" in text) == every
    assert ("Intervals that exclude 0:" in text) == (not every)
    # every checkpoint compared is shipped with the same budget as the baseline
    shipped.pretraining_budget([f"ablations/{n}" for n in ablation["summaries"]])
    with pytest.raises(ValueError, match="unknown ablation"):
        shipped.ablation_effect("nothing")


def test_a_validation_curve_is_the_logged_rows_against_the_examples_seen():
    curve = shipped.validation_curve("rigformer")
    rows = [
        r for r in shipped.training_log("rigformer", kind="val") if r.get("val_cd_j2j") is not None
    ]
    batch = stored("rigformer", "summary.json")["batch_size"]
    assert curve.steps.tolist() == [r["step"] for r in rows]
    assert curve.examples.tolist() == [r["step"] * batch for r in rows]
    assert curve.val_loss.tolist() == [r["val_loss"] for r in rows]
    assert curve.val_cd_j2j[-1] == rows[-1]["val_cd_j2j"]
    assert curve.summary == stored("rigformer", "summary.json")


#: The scaling sweep of ``appendix_pretraining.ipynb`` §3: training characters at the ablations' budget, and
#: widths at equal compute, each beside ``ablations/baseline``.
CHARACTER_RUNS = ("scaling/characters_500", "ablations/baseline", "scaling/characters_8000")
WIDTH_RUNS = ("scaling/width_64", "ablations/baseline", "scaling/width_256")


def test_the_step_times_are_the_stored_benchmark():
    times = shipped.step_times()
    rows = json.loads((CHECKPOINTS / "scaling" / "step_times.json").read_text())["widths"]
    assert times == {r["d_model"]: r for r in rows}
    assert sorted(times) == [64, 128, 256]
    with pytest.raises(FileNotFoundError, match="expected a bench training figures"):
        shipped.step_times("scaling/nothing.json")


def test_the_character_runs_differ_only_in_their_characters():
    summaries = [shipped.training_summary(n) for n in CHARACTER_RUNS]
    assert [s["train_characters"] for s in summaries] == [500, 2000, 8000]
    assert {(s["steps"], s["batch_size"], s["parameters"]) for s in summaries} == {
        (2000, 16, summaries[1]["parameters"])
    }
    configs = [shipped.checkpoint_config(n)["config"] for n in CHARACTER_RUNS]
    assert [{**c, "train_count": 0} for c in configs] == [{**configs[1], "train_count": 0}] * 3


def test_the_width_runs_differ_only_in_width_and_steps():
    times = shipped.step_times()
    configs = [shipped.checkpoint_config(n)["config"] for n in WIDTH_RUNS]
    assert [c["d_model"] for c in configs] == [64, 128, 256]
    assert {c["d_model"] // c["n_heads"] for c in configs} == {32}  # the course's head size
    moved = ("d_model", "n_heads", "max_steps")
    assert [{**c, **dict.fromkeys(moved)} for c in configs] == [
        {**configs[1], **dict.fromkeys(moved)}
    ] * 3
    # fewer steps for a wider model: the slower its step, the fewer
    steps = [shipped.training_summary(n)["steps"] for n in WIDTH_RUNS]
    seconds = [times[c["d_model"]]["seconds_per_step"] for c in configs]
    assert steps == sorted(steps, reverse=True) and seconds == sorted(seconds)


REFINE_COLUMNS = ("model's joints", "snapped joints", "centred joints", "learned offsets")


def test_the_refine_effect_is_the_stored_comparison_of_the_refinements():
    stored_file = stored("rigformer", "refine_test_256.json")
    assert stored_file["characters"]["refine"] == ["none", "snap", "center", "learned"]
    assert stored_file["characters"]["seed_start"] == TEST_SEED_START
    effect = shipped.refine_effect()
    assert effect.baseline == "model's joints"
    assert effect.methods == ["snapped joints", "centred joints", "learned offsets"]
    for label, name in (
        ("snapped joints", "rigformer+snap"),
        ("centred joints", "rigformer+center"),
        ("learned offsets", "rigformer+learned"),
    ):
        for key in effect.keys:
            c, want = effect.change(label, key), stored_file["changes"][name][key]
            assert (c.mean_diff, c.lo, c.hi) == (want["mean_change"], want["low"], want["high"])
        assert effect.summaries[label] == stored_file["summaries"][name]
    # the refinements keep every joint: the columns have the same joint counts
    counts = {effect.summaries[k]["joint_ratio"] for k in REFINE_COLUMNS}
    assert len(counts) == 1 and effect.summaries["model's joints"]["count"] == 256


def test_the_shape_pathway_effect_is_the_stored_equal_time_comparison():
    stored_file = stored("rigformer", "shape_pathway_val128.json")
    effect = shipped.shape_pathway_effect()
    assert effect.baseline == "shipped rigformer" and effect.count == 128
    assert effect.methods == ["more training", "more training, local shape tokens"]
    for label, name in (
        ("more training", "ft_control"),
        ("more training, local shape tokens", "ft_local128"),
    ):
        c, want = effect.change(label, "cd_j2j"), stored_file["changes"][name]["cd_j2j"]
        assert (c.mean_diff, c.lo, c.hi) == (want["mean_change"], want["low"], want["high"])


def test_the_shape_encoder_effect_is_the_stored_comparison_of_the_two_runs():
    stored_file = stored("shape_encoder", "rigformer_on_top_val128.json")
    assert stored_file["characters"]["seed_start"] == VAL_SEED_START
    effect = shipped.shape_encoder_effect()
    assert effect.baseline == "from scratch" and effect.count == 128
    assert effect.methods == ["from scratch, pre-trained shape encoder"]
    for key in ("cd_j2j", "r_ted", "total", "outside_rate"):
        c = effect.change("from scratch, pre-trained shape encoder", key)
        want = stored_file["changes"]["scratch_shape"][key]
        assert (c.mean_diff, c.lo, c.hi) == (want["mean_change"], want["low"], want["high"])
    # the README gives the command that trains on top of the shipped shape encoder
    readme = (CHECKPOINTS / "shape_encoder" / "README.md").read_text()
    assert "--shape-encoder data_samples/checkpoints/shape_encoder" in readme


@pytest.mark.parametrize("run", ["recipe", "recipe_refined"])
def test_the_recipe_on_top_of_the_shape_encoder_is_the_stored_comparison(run):
    source, _ = shipped.SHAPE_ENCODER_RUNS[run]
    stored_file = stored(*source.split("/"))
    assert stored_file["characters"]["seed_start"] == TEST_SEED_START
    assert stored_file["characters"]["refine"] == (["none"] if run == "recipe" else ["learned"])
    effect = shipped.shape_encoder_effect(run)
    assert effect.baseline == "shipped rigformer" and effect.count == 256
    label = "shipped recipe, pre-trained shape encoder"
    assert effect.methods == [label]
    (name,) = stored_file["changes"]
    for key in ("cd_j2j", "r_ted", "total", "outside_rate"):
        c, want = effect.change(label, key), stored_file["changes"][name][key]
        assert (c.mean_diff, c.lo, c.hi) == (want["mean_change"], want["low"], want["high"])


def test_rigformer_shape_is_the_shipped_recipe_started_from_the_shape_encoder():
    ours, theirs = (stored(n, "summary.json") for n in ("rigformer_shape", "rigformer"))
    recipe = ("preset", "tokenizer", "steps", "batch_size", "train_characters", "zoo_shape")
    assert {k: ours[k] for k in recipe} == {k: theirs[k] for k in recipe}
    assert ours["completed"] and ours["shape_encoder"] == "data_samples/checkpoints/shape_encoder"
    assert ours["init"] is None
    # the same model (the older config also holds data fields, and lacks later defaults)
    configs = (stored(n, "config.json")["config"] for n in ("rigformer_shape", "rigformer"))
    ours_config, their_config = (RigFormerConfig.from_dict(c) for c in configs)
    assert ours_config == their_config, "the same architecture"


def test_rig_defaults_to_the_shipped_rigformer_that_measured_best():
    from autoconnect_lite.rigging import DEFAULT_RIGFORMER

    for source, _ in (shipped.SHAPE_ENCODER_RUNS[r] for r in ("recipe", "recipe_refined")):
        summaries = stored(*source.split("/"))["summaries"]
        best = min(summaries, key=lambda name: summaries[name]["cd_j2j"])
        assert best.split("+")[0] == DEFAULT_RIGFORMER
        assert summaries[best]["valid_rate"] == 1.0


def test_an_unknown_shape_encoder_run_is_named():
    with pytest.raises(ValueError, match="equal_time"):
        shipped.shape_encoder_effect("longest")
