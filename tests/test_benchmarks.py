"""Every benchmark runs once, with arguments small enough for a test (the figures they
print are for people; here they only have to run and print them)."""

from __future__ import annotations

import json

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
    assert min(small["seconds_per_step"], large["seconds_per_step"]) >= 0
    assert "GFLOP/step" in capsys.readouterr().out
