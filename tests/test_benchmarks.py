"""Every benchmark runs once, with arguments small enough for a test (the figures they
print are for people; here they only have to run and print them)."""

from __future__ import annotations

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
}


def test_every_benchmark_is_run_by_a_test():
    assert set(TINY) | set(TESTED_ELSEWHERE) == set(available())


@pytest.mark.parametrize("name", sorted(TINY))
def test_benchmark_runs_with_tiny_arguments(name, capsys):
    assert main(["bench", name, *TINY[name]]) == 0
    assert capsys.readouterr().out.strip()
