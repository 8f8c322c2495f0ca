"""The paper's tables in miniature (lesson 07): the paper's figures as typed in, the
comparison tables, and the live rows against the library's own evaluation."""

import json
import math

import numpy as np
import pytest

from autoconnect_lite.paper import tables as pt
from autoconnect_lite.paper.shipped import TOKENIZATION_ABLATION
from autoconnect_lite.paths import checkpoint_dir
from autoconnect_lite.scoring.registry import PERCENT_KEYS
from autoconnect_lite.tokenizer import AutoConnectTokenizer, MagicHierTokenizer
from autoconnect_lite.zoo import TEST_SEED_START

TEST_START = TEST_SEED_START


@pytest.fixture(scope="module")
def rig_results():
    # the tokenization ablation: two checkpoints trained with the same steps, data and batch
    dirs = {label: checkpoint_dir(name) for name, label in TOKENIZATION_ABLATION.items()}
    return pt.evaluate_rig_checkpoints(dirs, count=3)


def test_paper_figures_agree_across_tables():
    # The paper's full model appears in both Table 1 and the DPO ablation (Tables 4 and 6):
    # the same numbers, so a typing error in either shows up here.
    assert pt.PAPER_TABLES["rigging"].rows["Ours"] == pt.PAPER_TABLES["dpo"].rows["Ours"]
    assert pt.PAPER_TABLES["rigging_mr"].rows["Ours"] == pt.PAPER_TABLES["dpo_mr"].rows["Ours"]
    for table in pt.PAPER_TABLES.values():
        for method, values in table.rows.items():
            for key, v in values.items():
                if key in PERCENT_KEYS:
                    assert 0 < v < 1, (table.number, method, key, v)  # stored as fractions
    assert pt.PAPER_TABLES["rigging"].rows["Ours"]["cd_j2j"] == pytest.approx(0.02572)
    assert pt.PAPER_TABLES["skinning"].rows["RigNet*"]["avg_l1"] == pytest.approx(0.44)
    tokens = pt.PAPER_TABLES["tokens"].rows
    assert tokens["Ours"]["mean_tokens"] / tokens["MagicArticulate"][
        "mean_tokens"
    ] == pytest.approx(0.7065, abs=1e-4)
    assert pt.PAPER_TABLES["dpo"].citation == "paper Table 4, Art-XL2.0"


def test_comparison_table_rows_and_formatting():
    t = pt.ComparisonTable("demo", ("cd_j2j", "tree_edit_distance", "valid_rate"))
    t.add("Ours", "live", {"cd_j2j": 0.0512, "valid_rate": 1.0, "unrelated": 3})
    t.add("Ours", "paper", {"cd_j2j": None})
    assert t.value("Ours", "live", "cd_j2j") == 0.0512
    assert math.isnan(t.value("Ours", "live", "tree_edit_distance"))
    assert math.isnan(t.value("Ours", "paper", "cd_j2j"))
    md = t.markdown().splitlines()
    assert md[2] == "| method | source | CD-J2J% | TED | valid |"
    assert md[4] == "| Ours | live | 5.120 | – | 1.000 |"  # percent, as the paper prints it
    assert "5.120" in t.text()
    with pytest.raises(ValueError, match="already has a row"):
        t.add("Ours", "live", {})
    with pytest.raises(ValueError, match="cd_j2j must be a number"):
        t.add("Magic", "live", {"cd_j2j": "low"})
    with pytest.raises(KeyError, match="no row"):
        t.row("Magic", "live")


def test_verdict_follows_the_metric_direction():
    def change(key, d, lo, hi):
        return pt.PairedChange("base", "new", key, d, lo, hi, 10)

    assert change("cd_j2j", -0.01, -0.02, -0.005).verdict() == "better"  # lower CD is better
    assert change("cd_j2j", 0.01, 0.005, 0.02).verdict() == "worse"
    assert change("total", 0.2, 0.1, 0.3).verdict() == "better"  # higher reward is better
    assert change("iou", -0.2, -0.3, -0.1).verdict() == "worse"
    assert change("total", 0.2, -0.1, 0.5).verdict() == "no clear change"
    assert str(change("total", 0.2, -0.1, 0.5)).endswith("over 10 characters: no clear change")


def test_training_seeds_are_refused():
    with pytest.raises(ValueError, match="test split"):
        pt.check_test_seeds(0, 8)
    with pytest.raises(ValueError, match="at least 1"):
        pt.check_test_seeds(TEST_START, 0)
    with pytest.raises(ValueError, match="test split"):
        pt.evaluate_rig_checkpoints({"x": checkpoint_dir("rigformer")}, 4, seed_start=999_999)
    with pytest.raises(ValueError, match="test split"):
        pt.token_lengths(4, seed_start=5)


def test_stored_evaluation(tmp_path):
    assert pt.stored_evaluation(tmp_path) is None
    (tmp_path / "eval_test.json").write_text('{"cd_j2j": 0.05, "hjs": null, "name": "x"}')
    got = pt.stored_evaluation(tmp_path)
    assert got["cd_j2j"] == 0.05 and math.isnan(got["hjs"]) and "name" not in got
    (tmp_path / "eval_test.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"eval_test\.json is not valid JSON"):
        pt.stored_evaluation(tmp_path)
    (tmp_path / "eval_test.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="one flat JSON object"):
        pt.stored_evaluation(tmp_path)
    shipped = pt.stored_evaluation(checkpoint_dir("rigformer"))
    assert shipped == json.loads((checkpoint_dir("rigformer") / "eval_test.json").read_text())


def test_shipped_checkpoints_splits_present_from_missing():
    present, missing = pt.shipped_checkpoints(["rigformer", "no_such_checkpoint"])
    assert present == {"rigformer": checkpoint_dir("rigformer")}
    assert missing == ["no_such_checkpoint"]


def test_tokenization_table_matches_the_tokenizers():
    from autoconnect_lite.zoo import character_specs, make_character

    lengths = pt.token_lengths(4)
    gts = [make_character(f, s).skeleton for f, s in character_specs(4, TEST_START)]
    ac = [len(AutoConnectTokenizer().encode(g)) for g in gts]
    mh = [len(MagicHierTokenizer().encode(g)) for g in gts]
    assert list(lengths["Auto-Connect"]) == ac and list(lengths["Magic-hier"]) == mh
    table = pt.tokenization_table(lengths)
    assert table.value("Auto-Connect", "live, 4 test chars", "mean_tokens") == np.mean(ac)
    assert table.value("Auto-Connect", "live, 4 test chars", "ratio_to_magic") == pytest.approx(
        np.mean(ac) / np.mean(mh)
    )
    assert table.value("Auto-Connect", "live, 4 test chars", "max_tokens") == max(ac)
    assert (
        table.value("Chain (UniRig)", "paper Table 3, Art-XL2.0 (UniRig)", "mean_tokens") == 140.26
    )
    with pytest.raises(ValueError, match="Magic-hier"):
        pt.tokenization_table({"Auto-Connect": lengths["Auto-Connect"]})


def test_rig_table_rows_come_from_the_evaluation(rig_results):
    ac, mh = rig_results["Auto-Connect"], rig_results["Magic-hier"]
    assert ac.constrained and not mh.constrained
    assert ac.report.ids == mh.report.ids == ["biped/1000000", "quadruped/1000001", "bird/1000002"]
    table = pt.rig_table(
        "t1",
        rig_results,
        {"Auto-Connect": [("rigging", "Ours")], "Magic-hier": [("rigging", "Magic-hier")]},
    )
    live = table.row("Auto-Connect", "live, 3 test chars").values
    summary = ac.summary
    for key in pt.RIG_TABLE_KEYS:
        assert live[key] == pytest.approx(summary[key], nan_ok=True)
    assert live["valid_rate"] == 1.0 and live["not_a_tree_rate"] == 0.0  # constrained decoding
    ac_name = next(n for n, label in TOKENIZATION_ABLATION.items() if label == "Auto-Connect")
    stored = json.loads((checkpoint_dir(ac_name) / "eval_test.json").read_text())
    row = f"shipped eval_test.json, {stored['count']} test chars"
    assert table.value("Auto-Connect", row, "cd_j2j") == stored["cd_j2j"]
    paper_iou = table.value("Magic-hier", "paper Table 1, Art-XL2.0 (Magic-hier)", "iou")
    assert paper_iou == pytest.approx(0.76364)
    with pytest.raises(KeyError, match="no row 'Theirs'"):
        pt.rig_table("t1", rig_results, {"Auto-Connect": [("rigging", "Theirs")]})


def test_paired_changes_are_paired_bootstraps(rig_results):
    changes = pt.paired_changes(rig_results, "Magic-hier", keys=("total",), n=500)
    (change,) = changes
    a = rig_results["Magic-hier"].report.column("total")
    b = rig_results["Auto-Connect"].report.column("total")
    assert change.method == "Auto-Connect" and change.count == 3
    assert change.mean_diff == pytest.approx(float(np.mean(b - a)))
    assert change.lo <= change.mean_diff <= change.hi
    assert "over 3 characters" in str(change)
    assert change.verdict() == (
        "no clear change"
        if not change.excludes_zero
        else "better"
        if change.mean_diff > 0
        else "worse"
    )
    with pytest.raises(KeyError, match="no result"):
        pt.paired_changes(rig_results, "SFT")


def test_skinning_table_rows_come_from_evaluate_skin():
    from autoconnect_lite.skinning import load_skinning_model
    from autoconnect_lite.skinning.evaluation import score_character
    from autoconnect_lite.zoo import make_character

    dirs = {"k-nearest": checkpoint_dir("skinning_knn")}
    results = pt.evaluate_skinning_checkpoints(dirs, count=1)
    model = load_skinning_model(dirs["k-nearest"])
    row, _ = score_character(model, make_character("biped", TEST_START))
    table = pt.skinning_table("t2", results, {"k-nearest": [("skinning", "RigNet")]})
    live = table.row("k-nearest", "live, 1 test chars").values
    for key in pt.SKIN_TABLE_KEYS:
        assert live[key] == pytest.approx(row.metrics[key])
    paper_recall = table.value("k-nearest", "paper Table 2, Art-XL2.0 (RigNet)", "recall")
    assert paper_recall == pytest.approx(0.5604)
    stored = json.loads((dirs["k-nearest"] / "evaluation.json").read_text())
    assert (
        table.value("k-nearest", "shipped evaluation.json, 48 test chars", "avg_l1")
        == stored["avg_l1"]
    )


def test_stored_ablation_rows_and_intervals(tmp_path):
    from autoconnect_lite.paper.ablation import compare_checkpoints

    dirs = [checkpoint_dir(name) for name in TOKENIZATION_ABLATION]
    result = compare_checkpoints(dirs, TEST_START, count=2, resamples=200, progress=False)
    (tmp_path / "ablation.json").write_text(json.dumps(result))
    ablation = pt.stored_ablation(tmp_path)
    labels = TOKENIZATION_ABLATION
    table = pt.ComparisonTable("t", pt.RIG_TABLE_KEYS)
    pt.add_ablation_rows(table, ablation, labels)
    row = table.row("Magic-hier", "shipped ablation.json, 2 test chars").values
    assert row["total"] == result["summaries"]["rigformer_magic_hier"]["total"]
    (change,) = pt.ablation_changes(ablation, labels, keys=("total",))
    assert (change.baseline, change.method, change.count) == ("Auto-Connect", "Magic-hier", 2)
    assert change.mean_diff == result["changes"]["rigformer_magic_hier"]["total"]["mean_change"]
    with pytest.raises(KeyError, match="no interval for 'nothing'"):
        pt.ablation_changes(ablation, labels, keys=("nothing",))
    assert pt.stored_ablation(tmp_path / "elsewhere") is None
    (tmp_path / "ablation.json").write_text('{"summaries": {}}')
    with pytest.raises(ValueError, match="not a compare-rigs result"):
        pt.stored_ablation(tmp_path)
