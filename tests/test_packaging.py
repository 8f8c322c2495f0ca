"""The set-up a newcomer relies on: pyproject and environment.yml agree, and CI runs the
README's test command."""

from __future__ import annotations

import re

import tomllib
import yaml

from autoconnect_lite.paths import REPO_ROOT


def _name(requirement: str) -> str:
    """The distribution name of a requirement string, normalized (PEP 503)."""
    name = re.split(r"[\s\[<>=!~;]", requirement.strip(), maxsplit=1)[0]
    return re.sub(r"[-_.]+", "-", name).lower()


def _pyproject():
    return tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())


def _conda_pip_section():
    env = yaml.safe_load((REPO_ROOT / "environment.yml").read_text())
    pip = [d for d in env["dependencies"] if isinstance(d, dict) and "pip" in d]
    assert len(pip) == 1, "environment.yml needs exactly one pip: section"
    return env, pip[0]["pip"]


def test_environment_yml_says_the_same_as_pyproject():
    project = _pyproject()["project"]
    wanted = set(project["dependencies"]) | set(project["optional-dependencies"]["dev"])
    env, pip = _conda_pip_section()
    listed = {p for p in pip if not p.startswith("-e")}
    missing = {_name(r) for r in wanted} - {_name(r) for r in listed}
    extra = {_name(r) for r in listed} - {_name(r) for r in wanted}
    assert not missing, f"in pyproject.toml but not in environment.yml: {sorted(missing)}"
    assert not extra, f"in environment.yml but not in pyproject.toml: {sorted(extra)}"
    # and with the same version constraints, not just the same names
    by_name = {_name(r): r.replace(" ", "") for r in wanted}
    for r in listed:
        assert r.replace(" ", "") == by_name[_name(r)], f"{r!r} differs from pyproject"
    assert "-e ." in pip, "environment.yml must install the package itself (pip: -e .)"
    assert "python=3.11" in env["dependencies"]


def test_ci_runs_the_readme_test_command():
    ci = (REPO_ROOT / ".ci" / "run").read_text()
    readme = (REPO_ROOT / "README.md").read_text()
    assert re.search(r"^make test\b", ci, re.MULTILINE)
    assert "make test" in readme and "make lab" in readme
    makefile = (REPO_ROOT / "Makefile").read_text()
    for target in ("lab:", "test:"):
        assert re.search(rf"^{target}", makefile, re.MULTILINE), f"Makefile lacks {target}"


def test_console_script_is_declared():
    assert _pyproject()["project"]["scripts"]["autoconnect-lite"] == "autoconnect_lite.cli:main"
