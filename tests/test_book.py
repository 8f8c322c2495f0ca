"""The rendered course's builder (``tools/build_book.py``, ``make book``): which notebooks the
site holds and in which order, what a control becomes on a page without a kernel, and a
whole build of a small notebook folder, executed and rendered, or stopped with the cell that
failed."""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest
from conftest import load_tool

REPO = Path(__file__).resolve().parents[1]
build_book = load_tool("build_book")  # registered by name: its worker processes find execute()


@pytest.fixture
def folders(tmp_path, monkeypatch):
    """A notebooks folder and a build folder of its own."""
    notebooks, build = tmp_path / "notebooks", tmp_path / "_build"
    notebooks.mkdir()
    monkeypatch.setattr(build_book, "NOTEBOOKS", notebooks)
    monkeypatch.setattr(build_book, "EXECUTED", build / "executed")
    monkeypatch.setattr(build_book, "HTML", build / "html")
    return notebooks, build


def write(folder: Path, name: str, *sources: str) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell(f"# {name}")]
    nb.cells += [nbformat.v4.new_code_cell(s) for s in sources]
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nbformat.write(nb, folder / name)


def test_the_site_holds_the_lessons_in_order_then_the_appendices(folders):
    notebooks, _ = folders
    for name in ("appendix_b.ipynb", "01_b.ipynb", "appendix_a.ipynb", "00_a.ipynb", "x.ipynb"):
        write(notebooks, name)
    names = [p.name for p in build_book.book_notebooks()]
    assert names == ["00_a.ipynb", "01_b.ipynb", "appendix_a.ipynb", "appendix_b.ipynb"]
    assert [p.name for p in build_book.book_notebooks(["01_b"])] == ["01_b.ipynb"]
    with pytest.raises(SystemExit, match="no notebook 02_c"):
        build_book.book_notebooks(["02_c"])


def test_the_real_lessons_are_all_in_the_book():
    stems = [p.stem for p in build_book.book_notebooks()]
    lessons = sorted(p.stem for p in (REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    assert stems[: len(lessons)] == lessons and "00_tour" in stems


def test_a_control_keeps_its_picture_and_a_progress_bar_goes():
    view = build_book.WIDGET_VIEW
    drawn = {"output_type": "display_data", "data": {"image/png": "AAAA"}, "metadata": {}}
    state = {
        "bar": {"model_name": "HBoxModel", "state": {"children": ["IPY_MODEL_p"]}},
        "p": {"model_name": "FloatProgressModel", "state": {}},
        "player": {"model_name": "VBoxModel", "state": {"children": ["IPY_MODEL_s"]}},
        "s": {"model_name": "IntSliderModel", "state": {}},
        "interact": {
            "model_name": "VBoxModel",
            "state": {"children": ["IPY_MODEL_s", "IPY_MODEL_o"]},
        },
        "o": {"model_name": "OutputModel", "state": {"outputs": [drawn]}},
    }
    outputs = [
        {"output_type": "display_data", "data": {view: {"model_id": "bar"}, "text/plain": "0%"}},
        {
            "output_type": "execute_result",
            "data": {view: {"model_id": "player"}, "image/png": "iVBO", "text/plain": "VBox()"},
        },
        {"output_type": "stream", "name": "stdout", "text": "done\n"},
        {"output_type": "display_data", "data": {view: {"model_id": "interact"}}},
    ]
    nb = nbformat.from_dict(
        {
            "cells": [{"cell_type": "code", "source": "", "outputs": outputs, "metadata": {}}],
            "metadata": {"widgets": {build_book.WIDGET_STATE: {"state": state}}},
        }
    )
    assert build_book.still_pictures(nb) == 3
    player, stream, interact, figure = nb.cells[0]["outputs"]  # the progress bar is gone
    assert player["data"] == {"image/png": "iVBO", "text/plain": build_book.WIDGET_NOTE}
    assert stream["text"] == "done\n"
    assert interact["data"] == {"text/plain": build_book.WIDGET_NOTE}
    assert figure == drawn  # what interact drew, after its note
    assert "widgets" not in nb.metadata


@pytest.mark.slow
def test_a_build_executes_and_renders_or_names_the_failed_cell(folders, capsys):
    notebooks, build = folders
    write(
        notebooks,
        "00_small.ipynb",
        "print('hello from the kernel')",
        "%matplotlib inline\nimport matplotlib.pyplot as plt\nplt.plot([0, 1], [1, 0])\nplt.show()",
        "import os\nprint(os.environ['PYVISTA_JUPYTER_BACKEND'], os.getcwd())",
        "import ipywidgets\nipywidgets.interact(lambda n: print(f'interact drew {n}'), n=(1, 9));",
    )
    assert build_book.main(["--jobs", "1", "--timeout", "120"]) == 0
    executed = json.loads((build / "executed" / "00_small.ipynb").read_text())
    texts = ["".join(o.get("text", "")) for c in executed["cells"] for o in c.get("outputs", [])]
    assert "hello from the kernel\n" in texts
    assert f"static {notebooks}\n" in texts  # headless, run where the notebook lives
    page = (build / "html" / "00_small.html").read_text()
    assert "hello from the kernel" in page
    assert "interact drew 5" in page and build_book.WIDGET_NOTE in page
    assert "<img" in page
    index = (build / "html" / "index.html").read_text()
    assert 'href="00_small.html"' in index

    assert build_book.main(["--no-execute"]) == 0  # renders the executed copy again

    write(notebooks, "01_broken.ipynb", "x = 1", "1 / 0", "print('never')")
    capsys.readouterr()
    assert build_book.main(["--no-execute"]) == 1
    assert "not executed yet: 01_broken.ipynb" in capsys.readouterr().err
    assert build_book.main(["--jobs", "2", "--timeout", "120"]) == 1
    err = capsys.readouterr().err
    assert "01_broken.ipynb, cell 2: ZeroDivisionError: division by zero" in err
