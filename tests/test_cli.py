"""The ``autoconnect-lite`` command: every subcommand and benchmark answers ``--help``."""

from __future__ import annotations

import subprocess
import sys

import pytest

from autoconnect_lite.cli import _command_modules, main
from autoconnect_lite.commands.bench import available

COMMANDS = [name for name, _ in _command_modules()]


def test_top_level_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


@pytest.mark.parametrize("name", COMMANDS)
def test_every_subcommand_prints_help(name, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([name, "--help"])
    assert exit_.value.code == 0
    assert "usage: autoconnect-lite " + name in capsys.readouterr().out


@pytest.mark.parametrize("name", available())
def test_every_benchmark_prints_help(name, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["bench", name, "--help"])
    assert exit_.value.code == 0
    assert name in capsys.readouterr().out


def test_python_dash_m_is_the_same_command():
    out = subprocess.run(
        [sys.executable, "-m", "autoconnect_lite", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0 and "usage: autoconnect-lite" in out.stdout
