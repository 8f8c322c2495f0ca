"""Every benchmark runs once, with arguments small enough for a test (the figures they
print are for people; here they only have to run and print them)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from autoconnect_lite.cli import main
from autoconnect_lite.commands.bench import available

#: Benchmarks whose tiny runs are tested with their figures, in these files.
TESTED_ELSEWHERE = {
    "zoo": "test_zoo.py",
    "tokenizer": "test_tokenizer.py",
    "reward": "test_reward.py",
}
#: Tiny arguments of the others.
TINY = {
    "candidates": ["--count", "2", "--candidates", "1,2", "--batch", "2"],
    "selection": ["--count", "1", "--pose", "rest", "--detail", "base"],
    "sampling": ["--candidates", "1", "--max-length", "24"],
    "geodesic": ["--joints", "6", "--resolution", "16", "--repeats", "1", "--no-surface"],
    "rig": ["--vertices", "1500", "--candidates", "1", "--repeats", "1"],
    "training": [
        "--preset",
        "tiny",
        "--widths",
        "16,32",
        "--steps",
        "2",
        "--warmup",
        "1",
        "--batch-size",
        "2",
        "--characters",
        "4",
    ],
}


def test_every_benchmark_is_run_by_a_test():
    assert set(TINY) | set(TESTED_ELSEWHERE) == set(available())


@pytest.mark.parametrize("name", sorted(TINY))
def test_benchmark_runs_with_tiny_arguments(name, capsys):
    assert main(["bench", name, *TINY[name]]) == 0
    assert capsys.readouterr().out.strip()


def test_training_benchmark_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "step_times.json"
    args = [*TINY["training"], "--json", str(out)]
    assert main(["bench", "training", *args]) == 0
    figures = json.loads(out.read_text())
    small, large = figures["widths"]
    assert (small["d_model"], large["d_model"]) == (16, 32)
    assert large["n_heads"] == 2 * small["n_heads"]  # the preset's head size is kept
    assert large["parameters"] > small["parameters"]
    assert large["gflops_per_step"] > 2 * small["gflops_per_step"] > 0
    # a step's seconds are the log's clock (kept to 0.1 s) over the 2 timed steps: a whole
    # number of 0.05 s ticks, never negative (a tiny model's steps may round to none)
    for row in (small, large):
        ticks = row["seconds_per_step"] / 0.05
        assert ticks >= 0 and abs(ticks - round(ticks)) < 1e-6
    assert "GFLOP/step" in capsys.readouterr().out


def test_candidate_rules_keep_what_they_promise():
    from autoconnect_lite.benchmarks.candidates import choose

    inf = np.inf
    truth = np.array([0.05, 0.02, 0.04, inf])  # candidate 3 is not a valid skeleton
    log_probs = np.array([-0.3, -0.5, -0.2, -inf])
    # candidate 2 sits between the others: the smallest mean distance to them
    between = np.array(
        [[0.0, 0.04, 0.02, inf], [0.04, 0.0, 0.03, inf], [0.02, 0.03, 0.0, inf], [inf] * 4]
    )
    assert choose("greedy", truth, log_probs, between) == 0
    assert choose("model", truth, log_probs, between) == 2
    assert choose("consensus", truth, log_probs, between) == 2
    assert choose("oracle", truth, log_probs, between) == 1
    assert choose("consensus", truth[:2], log_probs[:2], between[:2, :2]) in (0, 1)
    with pytest.raises(ValueError, match="rule must be one of"):
        choose("vote", truth, log_probs, between)


def test_candidates_benchmark_refuses_bad_counts():
    with pytest.raises(SystemExit, match="--candidates must be"):
        main(["bench", "candidates", "--candidates", "0,4"])


def test_the_oracle_selection_takes_the_largest_true_weights_then_the_nearest():
    from autoconnect_lite.benchmarks.selection import oracle_selection

    gt = np.array([[0.0, 0.7, 0.0, 0.3], [0.0, 0.0, 1.0, 0.0]])
    dist = np.array([[0.1, 0.5, 0.2, 0.3], [0.4, 0.3, 0.9, 0.1]])
    np.testing.assert_array_equal(oracle_selection(gt, dist, 3), [[1, 3, 0], [2, 3, 1]])
    assert oracle_selection(gt, dist, 9).shape == (2, 4)  # at most every joint
    with pytest.raises(ValueError, match="one \\(V, J\\) shape"):
        oracle_selection(gt, dist[:, :3], 2)


def test_selection_benchmark_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "selection.json"
    assert main(["bench", "selection", *TINY["selection"], "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["binding_error"]["oracle"] == 0.0  # the oracle leaves nothing out
    assert set(figures["predictors"]) == {"skinning", "skinning_knn"}
    for row in figures["predictors"].values():
        assert set(row["avg_l1"]) == {"geodesic", "knn", "oracle"}
        assert all(0 <= v <= 2 for v in row["avg_l1"].values())
    assert "behind each selection" in capsys.readouterr().out


def test_selection_benchmark_on_a_real_rig_scores_as_evaluate_skin_does(real_rigs, tmp_path):
    from autoconnect_lite.paths import checkpoint_dir
    from autoconnect_lite.skinning import load_skinning_model
    from autoconnect_lite.skinning.real_rigs import checkpoint_method, score_real_rigs

    fox = real_rigs / "Fox.glb"  # 1,728 vertices at 290 positions: welded for the features
    out = tmp_path / "selection.json"
    assert main(["bench", "selection", "--real-rigs", str(fox), "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["real_rigs"] == [str(fox)] and "pose" not in figures
    assert figures["binding_error"]["oracle"] == 0.0
    # each checkpoint behind its own selection is what evaluate-skin --real-rigs reports
    for name, rule in (("skinning", "geodesic"), ("skinning_knn", "knn")):
        method = checkpoint_method(load_skinning_model(checkpoint_dir(name)), name)
        report = score_real_rigs([fox], [method], n_poses=1, progress=False)[name]
        expected = report.means()["avg_l1"]
        assert figures["predictors"][name]["avg_l1"][rule] == pytest.approx(expected, abs=1e-9)
