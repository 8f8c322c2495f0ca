"""The contract is in the repository: every ``DESIGN §n`` that code, tests and notebooks cite
is a section of ``docs/design.md``, and the README names that file."""

from __future__ import annotations

import re

from autoconnect_lite.paths import REPO_ROOT

DESIGN = REPO_ROOT / "docs" / "design.md"
CITED = re.compile(r"DESIGN §(\d+)")
SECTION = re.compile(r"^## (\d+)\. ", re.MULTILINE)


def cited_sections() -> dict[int, list[str]]:
    """Section number -> files that cite it."""
    out: dict[int, list[str]] = {}
    roots = ["autoconnect_lite", "tests", "notebooks"]
    for root in roots:
        for path in sorted((REPO_ROOT / root).rglob("*")):
            if path.suffix not in (".py", ".ipynb", ".md") or "node_modules" in path.parts:
                continue
            for n in CITED.findall(path.read_text(encoding="utf-8")):
                out.setdefault(int(n), []).append(str(path.relative_to(REPO_ROOT)))
    return out


def test_every_cited_section_exists():
    sections = {int(n) for n in SECTION.findall(DESIGN.read_text(encoding="utf-8"))}
    cited = cited_sections()
    assert len(cited) >= 8, "the code cites DESIGN sections; the scan found almost none"
    missing = {n: files[:3] for n, files in cited.items() if n not in sections}
    assert not missing, f"DESIGN sections cited but not in docs/design.md: {missing}"


def test_sections_are_numbered_in_order():
    numbers = [int(n) for n in SECTION.findall(DESIGN.read_text(encoding="utf-8"))]
    assert numbers == list(range(len(numbers)))


def test_readme_names_the_contract():
    assert "docs/design.md" in (REPO_ROOT / "README.md").read_text(encoding="utf-8")
