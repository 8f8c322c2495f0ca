"""The reading path (docs/reading.md): per lesson, the library files to read in order, as
``tools/reading_path.py`` reads them off the notebooks; the file is kept up to date and the
README links it."""

from __future__ import annotations

import json

import pytest
from conftest import load_tool

from autoconnect_lite.paths import REPO_ROOT


@pytest.fixture(scope="module")
def rp():
    return load_tool("reading_path")


@pytest.fixture(scope="module")
def lessons(rp):
    return rp.reading_path()


def test_docs_reading_md_is_what_the_tool_writes(rp, lessons):
    written = (REPO_ROOT / "docs" / "reading.md").read_text(encoding="utf-8")
    assert written == rp.render(lessons), (
        "docs/reading.md is out of date (a notebook's imports or a module's size changed): "
        "run python tools/reading_path.py"
    )


def test_the_readme_links_the_reading_path():
    assert "(docs/reading.md)" in (REPO_ROOT / "README.md").read_text(encoding="utf-8")


def test_names_are_followed_to_the_module_that_defines_them(rp):
    assert rp.resolve("autoconnect_lite", "Skeleton") == "autoconnect_lite.skeleton"
    # a documented path that re-exports another module's names
    assert rp.resolve("autoconnect_lite.reward", "RewardModel") == "autoconnect_lite.scoring.reward"
    # a submodule is itself; a package's lazy __getattr__ is followed
    assert (
        rp.resolve("autoconnect_lite.skinning", "geodesic") == "autoconnect_lite.skinning.geodesic"
    )
    assert rp.resolve("autoconnect_lite.tokenizer", "BatchedGrammar") == (
        "autoconnect_lite.tokenizer.batched"
    )


def test_a_notebooks_imports_and_module_attributes_are_its_uses_in_order(rp, tmp_path):
    cells = [
        "%matplotlib inline\nfrom autoconnect_lite import zoo, viz",
        "character = zoo.make_character('biped', 0)\n!ls",
        (
            "from autoconnect_lite.tokenizer import AutoConnectTokenizer as Tok\n"
            "from autoconnect_lite.skinning import geodesic\ngeodesic.smoothed_distances"
        ),
    ]
    notebook = tmp_path / "00_x.ipynb"
    notebook.write_text(
        json.dumps({"cells": [{"cell_type": "code", "source": c} for c in cells]}),
        encoding="utf-8",
    )
    assert rp.used_modules(notebook) == [
        "autoconnect_lite.zoo.generate",
        "autoconnect_lite.tokenizer.autoconnect",
        "autoconnect_lite.skinning.geodesic",
    ]


def test_each_lesson_reads_its_own_package_once_and_no_scaffolding(rp, lessons):
    files = {lesson.number: lesson.files for lesson in lessons}
    assert "autoconnect_lite/tokenizer/autoconnect.py" in files["01"]
    rigformer = files["02"]
    # the model is read from its entry point down to the parts it is built from
    assert rigformer.index("autoconnect_lite/model/config.py") < rigformer.index(
        "autoconnect_lite/model/rigformer.py"
    )
    assert "autoconnect_lite/scoring/metrics.py" in files["03"]
    assert "autoconnect_lite/dpo/losses.py" in files["04"]
    assert "autoconnect_lite/skinning/geodesic.py" in files["05"]
    # named by its docstring for lesson 06, though lesson 00 calls it first
    assert "autoconnect_lite/rigging/pipeline.py" in files["06"]
    on_path = [f for lesson in lessons for f in lesson.files]
    assert len(on_path) == len(set(on_path)), "a file is listed under two lessons"
    assert all((REPO_ROOT / f).is_file() for f in on_path)
    assert not [f for f in on_path if rp.scaffolding_reason(rp._dotted(f))]
    assert not [
        f for f in on_path if f.startswith(("autoconnect_lite/zoo/", "autoconnect_lite/io/"))
    ]
    total = sum(rp.lines_of(f) for f in rp.library_files())
    assert 0 < sum(rp.lines_of(f) for f in on_path) < total
