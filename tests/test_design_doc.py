"""The contract is in the repository: every ``DESIGN §n`` that code, tests, notebooks and
READMEs cite is a section of ``docs/design.md``, every ``lesson NN §n`` (or
``appendix_NAME.ipynb §n``) a numbered section of that notebook, every other ``§`` in code
and READMEs a section of the paper (or of the glTF specification); and the README names
that file."""

from __future__ import annotations

import json
import re

from autoconnect_lite.paths import REPO_ROOT

DESIGN = REPO_ROOT / "docs" / "design.md"
SECTION = re.compile(r"^## (\d+)\. ", re.MULTILINE)
#: A lesson's numbered section heading: ``## 12. Scaling`` (lesson 01: ``## 1 · ...``).
LESSON_SECTION = re.compile(r"^## (\d+)(?:\.| ·) ", re.MULTILINE)
#: ``DESIGN §4``, with what follows it in the same citation: ``DESIGN §0-§2, §7``.
DESIGN_CITATION = re.compile(r"DESIGN §\d+(?:\s*(?:[-–,]|and)\s*§\d+)*")
#: ``lesson 03 §9``, also ``lessons 02 §10 and 07 §2``.
LESSON_CITATION = re.compile(r"[Ll]essons? (\d\d) §(\d+)((?:,? (?:and )?\d\d §\d+)*)")
#: ``appendix_pretraining.ipynb`` §3 (backquoted or not, in parentheses or not).
APPENDIX_CITATION = re.compile(r"(appendix_[a-z_]+)\.ipynb`*\)? §(\d+)")
#: Sections of the Auto-Connect paper that a bare ``§`` may name (DESIGN preamble).
PAPER_SECTIONS = {"1", "2", "3", "3.1", "3.2", "3.3", "4", "4.1", "4.2", "4.3", "4.4", "5"}
#: What else may stand before a ``§``: a specification's own sections.
OTHER_SPEC = re.compile(r"glTF 2\.0 $")
SOURCES = ["autoconnect_lite", "tests", "notebooks", "docs", "data_samples", "tools"]


def _files(suffixes: tuple[str, ...]):
    yield REPO_ROOT / "README.md"
    for root in SOURCES:
        for path in sorted((REPO_ROOT / root).rglob("*")):
            if path.suffix in suffixes and "node_modules" not in path.parts:
                yield path


def _text(path) -> str:
    """A file's text; a notebook's cell sources only (not its metadata)."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".ipynb":
        cells = json.loads(text)["cells"]
        return "\n".join("".join(c["source"]) for c in cells)
    return text


def cited_sections() -> dict[int, list[str]]:
    """DESIGN section number -> files that cite it."""
    out: dict[int, list[str]] = {}
    for path in _files((".py", ".ipynb", ".md")):
        for citation in DESIGN_CITATION.findall(_text(path)):
            for n in re.findall(r"§(\d+)", citation):
                out.setdefault(int(n), []).append(str(path.relative_to(REPO_ROOT)))
    return out


def lesson_sections() -> dict[str, set[int]]:
    """Lesson number (``"02"``) or appendix name (``"appendix_pretraining"``) -> its numbered
    sections (``## 12. ...`` headings)."""
    out = {}
    for path in sorted((REPO_ROOT / "notebooks").glob("*.ipynb")):
        key = path.name[:2] if path.name[:2].isdigit() else path.stem
        out[key] = {int(n) for n in LESSON_SECTION.findall(_text(path))}
    return out


def test_every_cited_section_exists():
    sections = {int(n) for n in SECTION.findall(DESIGN.read_text(encoding="utf-8"))}
    cited = cited_sections()
    assert len(cited) >= 8, "the code cites DESIGN sections; the scan found almost none"
    missing = {n: files[:3] for n, files in cited.items() if n not in sections}
    assert not missing, f"DESIGN sections cited but not in docs/design.md: {missing}"


def test_every_cited_lesson_section_exists():
    lessons = lesson_sections()
    assert len(lessons) >= 8 and all(lessons.values())
    found, missing = 0, []
    for path in _files((".py", ".ipynb", ".md")):
        text = _text(path)
        pairs = APPENDIX_CITATION.findall(text)
        for match in LESSON_CITATION.finditer(text):
            pairs += [(match[1], match[2]), *re.findall(r"(\d\d) §(\d+)", match[3])]
        for lesson, n in pairs:
            found += 1
            if int(n) not in lessons.get(lesson, set()):
                missing.append(f"{path.relative_to(REPO_ROOT)}: {lesson} §{n}")
    assert found >= 10, "the course cites lesson sections; the scan found almost none"
    assert not missing, f"lesson sections cited but not in the notebooks: {missing}"


def test_every_other_section_sign_names_the_paper():
    """In code and READMEs a ``§`` that is neither DESIGN's, a lesson's nor glTF's is the
    paper's, so ``§12`` alone (no such paper section) is a citation with its source lost.
    In design.md a bare ``§`` is one of its own sections."""
    own = set(SECTION.findall(DESIGN.read_text(encoding="utf-8")))
    wrong, seen = [], 0
    for path in _files((".py", ".md")):
        if path.name == "test_design_doc.py":  # this file's examples
            continue
        text = _text(path)
        citations = (DESIGN_CITATION, LESSON_CITATION, APPENDIX_CITATION)
        covered = [m.span() for rx in citations for m in rx.finditer(text)]
        allowed = own | PAPER_SECTIONS if path == DESIGN else PAPER_SECTIONS
        for m in re.finditer(r"§ ?(\d+(?:\.\d+)?)", text):
            if any(a <= m.start() < b for a, b in covered):
                continue
            if OTHER_SPEC.search(text[max(0, m.start() - 20) : m.start()]):
                continue
            seen += 1
            if m[1] not in allowed:
                line = text.count("\n", 0, m.start()) + 1
                wrong.append(f"{path.relative_to(REPO_ROOT)}:{line}: {m[0]}")
    assert seen >= 10, "code and READMEs cite the paper's sections; the scan found almost none"
    assert not wrong, (
        "a § that names no paper section (write DESIGN §n, lesson NN §n, or the paper's "
        f"section): {wrong}"
    )


def test_sections_are_numbered_in_order():
    numbers = [int(n) for n in SECTION.findall(DESIGN.read_text(encoding="utf-8"))]
    assert numbers == list(range(len(numbers)))


def test_readme_names_the_contract():
    assert "docs/design.md" in (REPO_ROOT / "README.md").read_text(encoding="utf-8")


def test_no_issue_tracker_references():
    """A reader of a clone cannot open the project's issues: code and docs say what they
    mean instead of pointing to an issue number."""
    reference = re.compile(r"\bissues? #?\d+", re.IGNORECASE)
    found = [
        f"{path.relative_to(REPO_ROOT)}:{_text(path).count(chr(10), 0, m.start()) + 1}: {m[0]}"
        for path in _files((".py", ".ipynb", ".md", ".txt", ".json"))
        for m in reference.finditer(_text(path))
    ]
    assert not found, f"issue references: {found[:10]}"
