"""The lessons as a course: no figure from a run typed into their prose (each is computed or
read from the shipped files and shown as output), the paper's figures carry their table or
equation label, and every lesson opens with its time, prerequisites and the pipeline map
with its own part highlighted, and closes with a recap and self-check questions."""

from __future__ import annotations

import ast
import dataclasses
import json
import re
from pathlib import Path

import pytest

from autoconnect_lite.model.config import PRESETS
from autoconnect_lite.paper.tables import PAPER_TABLES
from autoconnect_lite.paths import REPO_ROOT
from autoconnect_lite.pretrain.training_data import PRESETS as DATA_PRESETS
from autoconnect_lite.scoring.registry import PERCENT_KEYS
from autoconnect_lite.viz.pipeline import STAGE_NAMES
from autoconnect_lite.zoo.splits import TEST_SEED_START, VAL_SEED_START

NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
#: The optional appendices: a lesson's research material (sweeps, ablation tables, bounds).
APPENDICES = sorted((REPO_ROOT / "notebooks").glob("appendix_*.ipynb"))
#: The most cells a lesson may have: one story, readable in one sitting.
MAX_LESSON_CELLS = 35
#: The heading of the self-check questions that end every lesson.
SELF_CHECK = "### Check yourself"

#: Definitional constants (DESIGN and the library's own settings, not results) that prose
#: may state: the frame's half side and the pair margin 0.5, τ = 0.05 (5 %) and the
#: influence threshold 0.05, the bone-sample spacing 0.005, R_CD's 10 %, β = 0.3, the
#: nucleus 0.95, the pair threshold 3.0 and the intervals' 95 %.
DEFINITIONS = frozenset({"0.5", "0.05", "0.005", "0.3", "0.95", "3.0", "5 %", "10 %", "95 %"})

#: Where in the paper a figure is: a sentence quoting one must name it.
PAPER_LABEL = re.compile(r"\b(Table|Eq\.|Equation)\s*\(?\d")

#: The paper's figures as its tables print them (percentages as percent).
PAPER_VALUES = tuple(
    100 * v if key in PERCENT_KEYS else v
    for table in PAPER_TABLES.values()
    for row in table.rows.values()
    for key, v in row.items()
)

#: Percentages and decimals: what a typed run figure looks like.
FIGURE = re.compile(
    r"(?<![\w.§])(?P<number>\d[\d,]*\.\d+|\d[\d,]*)(?P<percent>\s*(?:\\?%|percent\b))"
    r"|(?<![\w.§])(?P<decimal>\d+\.\d+)(?!\.?\d)"
)

#: Run figures written in words or as counts: a share of a percent or a point ("a third of a
#: percent"), a number word from eleven up counting runs or recipes ("eleven recipes"; the
#: small counts name the runs a lesson shows, "the two runs"), and a count of steps,
#: characters, pairs, minutes ... ("8,000 steps over 14,000 characters") that is not one of
#: :data:`DEFINED_COUNTS`.
_SMALL = ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
_TEENS = ("eleven", "twelve", "thirteen", "fourteen", "fifteen")
_TEENS += ("sixteen", "seventeen", "eighteen", "nineteen")
_TENS = ("twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety")
_ANY_WORD = "|".join(_TENS + _TEENS + _SMALL + ("hundred", "thousand", "dozen"))
_BIG_WORD = "|".join(_TENS + _TEENS + ("hundred", "thousand", "dozen"))
_WORDS = rf"(?:{_ANY_WORD})(?:[- ](?:{_ANY_WORD}))*"
_FRACTION = (
    r"(?:(?:a|one|two|three)\s+)?"
    r"(?:half|halves|thirds?|quarters?|fifths?|tenths?|hundredths?|thousandths?)"
)
_RUN_NOUN = (
    r"(?:steps|recipes|runs|epochs|minutes|hours|pairs"
    r"|(?:zoo\s+|training\s+|test\s+|validation\s+)?characters)"
)
WORD_FIGURE = re.compile(
    rf"\b(?:{_FRACTION}\s+(?:of\s+)?an?\s+(?:percent|per\s+cent|percentage\s+point|point)"
    rf"|(?:{_WORDS}|{_FRACTION})\s+(?:percent|per\s+cent|percentage\s+points?))\b"
    rf"|\b(?:{_BIG_WORD})(?:[- ](?:{_ANY_WORD}))*\s+(?:\w+\s+)?(?:recipes|runs|epochs|sweeps)\b"
    rf"|(?<![\w.,§])(?P<count>\d{{1,3}}(?:,\d{{3}})+|\d{{3,}})\s+{_RUN_NOUN}\b",
    re.IGNORECASE,
)

#: Counts that prose may state because they are settings, not results: every integer of
#: the RigFormer presets and their training data (steps, batch, training characters, ...),
#: the zoo's split seeds and the paired bootstrap's 10,000 resamples.
DEFINED_COUNTS = frozenset(
    {
        v
        for preset in (*PRESETS.values(), *DATA_PRESETS.values())
        for v in dataclasses.asdict(preset).values()
        if isinstance(v, int) and not isinstance(v, bool)
    }
    | {TEST_SEED_START, VAL_SEED_START, 10_000}
)


def _prose(markdown: str) -> str:
    """The markdown without fenced code blocks and inline code (commands are not prose)."""
    markdown = re.sub(r"```.*?```", " ", markdown, flags=re.DOTALL)
    return re.sub(r"`[^`]*`", " ", markdown)


def _sentences(text: str) -> list[str]:
    """Sentences, and each line of a table or list on its own."""
    out = []
    for line in re.split(r"\n(?=\s*(?:[|*-]|\d+\.)\s)|\n\s*\n", text):
        out += re.split(r"(?<!e\.g\.)(?<!i\.e\.)(?<=[.!?:])\s+(?=[A-Z*(])", line)
    return out


def is_paper_value(number: str) -> bool:
    """Whether ``number`` is one of the paper's table figures, rounded as written."""
    half_unit = 0.5 * 10.0 ** -len(number.partition(".")[2])
    x = float(number.replace(",", ""))
    return any(abs(v - x) <= half_unit + 1e-9 for v in PAPER_VALUES)


def typed_figures(markdown: str) -> list[tuple[str, str]]:
    """The numbers of a markdown text that look like typed run figures, with their sentence.

    A percentage or a decimal is one, unless it is a definitional constant of
    :data:`DEFINITIONS`, or a figure of the paper's tables in a sentence that names its
    table or equation (:data:`PAPER_LABEL`). So is a figure written in words or as a count
    (:data:`WORD_FIGURE`), unless the count is one of :data:`DEFINED_COUNTS`. Fenced code
    and inline code are not prose.
    """
    hits = []
    for sentence in _sentences(_prose(markdown)):
        for m in WORD_FIGURE.finditer(sentence):
            if m["count"] is None or int(m["count"].replace(",", "")) not in DEFINED_COUNTS:
                hits.append((" ".join(m.group(0).split()), " ".join(sentence.split())))
        labelled = PAPER_LABEL.search(sentence) is not None
        for m in FIGURE.finditer(sentence):
            number = m["decimal"] or m["number"]
            value = number if m["decimal"] else f"{number} %"
            if value in DEFINITIONS or (labelled and is_paper_value(number)):
                continue
            hits.append((value, " ".join(sentence.split())))
    return hits


def cells(notebook: Path) -> list[dict]:
    return json.loads(notebook.read_text(encoding="utf-8"))["cells"]


def source(cell: dict) -> str:
    return "".join(cell["source"])


def is_exercise_statement(cell: dict) -> bool:
    """A markdown cell that states an exercise (its inputs are given, not measured)."""
    return bool(re.search(r"^\s*(#+\s.*Exercise|\*\*Exercise)", source(cell), flags=re.MULTILINE))


# ---------------------------------------------------------------------- the scanner itself
@pytest.mark.parametrize(
    "text, found",
    [
        ("Auto-Connect is about 30 % shorter than bone pairs.", ["30 %"]),
        ("the free error is 5.25 % and the placement error 3.37 %.", ["5.25 %", "3.37 %"]),
        ("avg L1 improves only slightly (0.2925 → 0.2918).", ["0.2925", "0.2918"]),
        ("CD-J2J about 13\\% lower here.", ["13 %"]),
        ("The issue's 3 % target needs better placement.", ["3 %"]),
        ("a 1.6M-parameter model", ["1.6"]),
        ("about the same fraction (28 % here, 29 % in the paper's Table 3)", ["28 %", "29 %"]),
        ("the paper's model reaches 2.572 % CD-J2J", ["2.572 %"]),  # no label
    ],
)
def test_typed_run_figures_are_found(text, found):
    assert [value for value, _ in typed_figures(text)] == found


@pytest.mark.parametrize(
    "text, found",
    [
        ("So at this scale, after eleven recipes, the gain is not reproduced.", ["eleven recipes"]),
        ("none of twenty-one DPO runs raises it", ["twenty-one DPO runs"]),
        (
            "the 6 nearest handles leave out a third of a percent of the influences",
            ["a third of a percent"],
        ),
        ("it moves the reward by half a point", ["half a point"]),
        ("two percent of the joints", ["two percent"]),
        (
            "the same model trained for 8,000 steps over 14,000 characters",
            ["8,000 steps", "14,000 characters"],
        ),
        ("Even 500 characters give the same validation loss.", ["500 characters"]),
    ],
)
def test_run_figures_written_in_words_are_found(text, found):
    assert [value for value, _ in typed_figures(text)] == found


def test_a_lesson_with_a_figure_in_words_fails_the_guard(tmp_path, monkeypatch):
    """The lessons' test itself fails on such a sentence, and names it."""
    lesson = tmp_path / "99_words.ipynb"
    prose = "After eleven recipes the reward has not moved."
    cell = {"cell_type": "markdown", "id": "w1", "metadata": {}, "source": [prose]}
    lesson.write_text(json.dumps({"cells": [cell]}), encoding="utf-8")
    with pytest.raises(AssertionError, match="eleven recipes"):
        test_no_run_figure_is_typed_into_a_lessons_prose(lesson)


@pytest.mark.parametrize(
    "text",
    [
        "The paper's Table 4 gives CD-J2J 2.695 % → 2.572 %.",
        "a pair is a true positive below $\\tau = 0.05$ (5 %), R_CD falls to 0 at 10 %.",
        "threshold 3.0, margin 0.5, β = 0.3, nucleus 0.95, samples every 0.005",
        "Auto-Connect (paper §3.1) on Articulation-XL2.0 and in Table 3: 201.00 tokens",
        "the paper's Table 1 gives 2.6 % CD-J2J and 83 % IoU",
        "| DPO improves joints (Table 4) | e.g. CD-J2J 2.70 % → 2.57 % | not here |",
        "run `autoconnect-lite evaluate-skin --count 48 --json 0.25.json` first",
        "```\nloss 1.445 at 5.25 %\n```",
        "zoo seeds from 1,000,000, 5,400 steps of batch 32",
        "the preset's 2,000 training characters and 10,000 resamples",
        "the two runs, the four runs of one budget, three more recipes",
        "a quarter of the characters, one third of the joints",
    ],
)
def test_definitions_labelled_paper_figures_and_code_are_not_figures(text):
    assert typed_figures(text) == []


# ---------------------------------------------------------------------- the lessons
@pytest.mark.parametrize("notebook", NOTEBOOKS + APPENDICES, ids=lambda p: p.stem)
def test_no_run_figure_is_typed_into_a_lessons_prose(notebook):
    """Every markdown cell but the exercise statements and the self-check questions, whose
    numbers are made-up inputs; a figure from a run belongs in a cell's output."""
    found = []
    for cell in cells(notebook):
        if cell["cell_type"] != "markdown" or is_exercise_statement(cell):
            continue
        # self-check questions, like exercise statements, give made-up inputs
        prose = source(cell).split(SELF_CHECK)[0]
        for value, sentence in typed_figures(prose):
            found.append(f"cell {cell.get('id')}: {value!r} in {sentence[:160]!r}")
    assert not found, (
        "figures from runs typed into the prose (print them from the run or the shipped "
        "JSON instead, or name the paper's table/equation):\n" + "\n".join(found)
    )


def _pipeline_highlight(cell: dict) -> tuple[str, ...] | None:
    """The stage names a code cell's ``pipeline_figure(highlight=...)`` call highlights."""
    if cell["cell_type"] != "code":
        return None
    try:
        tree = ast.parse("".join(l for l in cell["source"] if not l.lstrip().startswith("%")))
    except SyntaxError:
        return None
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and getattr(node.func, "attr", getattr(node.func, "id", None)) == "pipeline_figure"
        ):
            for kw in node.keywords:
                if kw.arg == "highlight":
                    value = ast.literal_eval(kw.value)
                    return (value,) if isinstance(value, str) else tuple(value)
    return None


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_lesson_opens_with_its_time_prerequisites_and_map(notebook):
    all_cells = cells(notebook)
    intro = source(all_cells[0])
    assert all_cells[0]["cell_type"] == "markdown" and intro.startswith("# ")
    assert re.search(r"\*\*Time:\*\*[^\n]*\d+\s*min", intro), "the first cell states the time"
    assert "**Prerequisites:**" in intro, "the first cell states the prerequisites"
    highlights = [h for h in map(_pipeline_highlight, all_cells[:8]) if h is not None]
    assert highlights, "one of the first cells draws viz.pipeline_figure(highlight=...)"
    assert highlights[0] and set(highlights[0]) <= set(STAGE_NAMES)


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_lesson_ends_with_a_recap_and_self_check(notebook):
    markdown = [source(c) for c in cells(notebook) if c["cell_type"] == "markdown"]
    tail = "\n".join(markdown[-2:])
    assert re.search(r"^## Recap", tail, flags=re.MULTILINE), "a '## Recap' section near the end"
    check = tail[tail.index(SELF_CHECK) :] if SELF_CHECK in tail else ""
    assert check, f"a '{SELF_CHECK}' part after the recap"
    questions = re.findall(r"^\d+\.\s", check, flags=re.MULTILINE)
    answers = check.count("<details>")
    assert 2 <= len(questions) <= 4, f"2-4 self-check questions, found {len(questions)}"
    assert answers == len(questions), "every question has a collapsible answer"


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_lesson_tells_one_story_in_at_most_35_cells(notebook):
    n = len(cells(notebook))
    assert n <= MAX_LESSON_CELLS, (
        f"{n} cells: merge short cells, or move research material to an appendix notebook"
    )


def test_there_are_appendices():
    assert APPENDICES, "the research material of the lessons lives in notebooks/appendix_*.ipynb"


@pytest.mark.parametrize("notebook", APPENDICES, ids=lambda p: p.stem)
def test_every_appendix_opens_with_what_it_holds_and_the_lesson_it_extends(notebook):
    """A title, then one paragraph saying which lesson it extends and what it holds."""
    first = cells(notebook)[0]
    intro = source(first)
    assert first["cell_type"] == "markdown" and intro.startswith("# Appendix"), (
        "the first cell is a '# Appendix ...' title"
    )
    extends = re.search(r"\*\*Extends lessons? \d\d(?:(?:, | and )\d\d)*\*\*", intro)
    assert extends, "its opening paragraph starts '**Extends lesson NN**'"
    lessons = {p.name[:2] for p in NOTEBOOKS}
    assert set(re.findall(r"\d\d", extends.group(0))) <= lessons, "it names existing lessons"
    assert len(intro.split()) >= 40, "the opening paragraph says what the appendix holds"


@pytest.mark.parametrize("notebook", NOTEBOOKS + APPENDICES, ids=lambda p: p.stem)
def test_no_markdown_has_a_control_character_where_a_backslash_was_meant(notebook):
    # "\big", "\frac" or "\text" written into the JSON with one backslash is read as a
    # backspace, a form feed or a tab, and the equation renders broken ("fig(", "rac", "ext")
    for i, cell in enumerate(cells(notebook)):
        if cell["cell_type"] != "markdown":
            continue
        bad = re.search(r"[\x00-\x09\x0b-\x1f]", source(cell).replace("\r\n", "\n"))
        assert bad is None, (
            f"{notebook.name} cell {i}: control character {bad.group()!r} in the markdown "
            "(a LaTeX backslash lost to a JSON escape?)"
        )
