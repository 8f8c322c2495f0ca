"""The rendered course as a reader meets it: the site of ``make book`` in headless chromium.

``tools/book_browser.mjs`` (playwright-core) opens ``_build/html/index.html`` from disk and
the lesson page of :data:`PAGE`, and reports every code cell's source and the pictures in
its outputs. The test checks that

- the front page's table of contents links every executed lesson, in order, then the
  appendices;
- the page holds every picture its executed notebook holds (``_build/executed/``), each
  loaded and drawing something (its middle is not one flat colour), and no file of the site
  failed to load;
- a 3D view (``viz.show_character``) is there as a static snapshot, and so is the pose
  player, as the frame strip of its motion;
- its formulas are typeset by the MathJax the site serves itself (offline);
- the page keeps the text outputs: the exercise checks' verdicts.

It reads the site ``make book`` built (it fails, saying so, when there is none) and runs
only with ``AUTOCONNECT_LITE_BROWSER=1`` (``make test-browser``), like the JupyterLab test.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

GATE = "AUTOCONNECT_LITE_BROWSER"
if os.environ.get(GATE) != "1":
    pytest.skip(f"the browser test runs with {GATE}=1 (make test-browser)", allow_module_level=True)

# the JupyterLab test's judges of a picture (its directory is on sys.path under pytest)
from test_lab import CHROMIUM, MIN_DRAWN_SHARE, drawn_share, load_rgb

REPO = Path(__file__).resolve().parents[2]
SITE = REPO / "_build" / "html"
EXECUTED = REPO / "_build" / "executed"
DRIVER = REPO / "tools" / "book_browser.mjs"
ARTIFACTS = REPO / "test-artifacts" / "book"
#: The lesson page the test reads: lesson 00 has 3D views, a pose player and exercises.
PAGE = "00_tour"


@pytest.fixture(scope="module")
def report() -> dict:
    if not (SITE / "index.html").is_file() or not (EXECUTED / f"{PAGE}.ipynb").is_file():
        pytest.fail(f"no built site in {SITE}: run make book first")
    for need in (CHROMIUM, REPO / "tools" / "node_modules" / "playwright-core"):
        if not need.exists():
            pytest.fail(f"{need} is missing: run tests/browser/ensure_chromium.sh")
    if shutil.which("node") is None:
        pytest.fail("node is missing: the browser driver tools/book_browser.mjs needs it")
    if ARTIFACTS.exists():
        shutil.rmtree(ARTIFACTS)
    ARTIFACTS.mkdir(parents=True)
    cmd = ["node", str(DRIVER), "--site", str(SITE), "--page", f"{PAGE}.html"]
    done = subprocess.run(
        [*cmd, "--out", str(ARTIFACTS)],
        check=False,
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if done.returncode != 0:
        pytest.fail(f"the book driver failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return json.loads((ARTIFACTS / "report.json").read_text(encoding="utf-8"))


def executed(name: str) -> dict:
    return json.loads((EXECUTED / f"{name}.ipynb").read_text(encoding="utf-8"))


def test_the_front_page_lists_the_lessons_in_order(report):
    stems = sorted(p.stem for p in EXECUTED.glob("[0-9][0-9]_*.ipynb"))
    stems += sorted(p.stem for p in EXECUTED.glob("appendix_*.ipynb"))
    linked = [Path(link["href"]).stem for link in report["toc"]]
    assert linked == stems, f"the table of contents links {linked}, not {stems}"
    titles = {Path(link["href"]).stem: link["text"] for link in report["toc"]}
    assert titles[PAGE].startswith(PAGE[:2]), titles[PAGE]  # the notebook's own heading


def test_every_picture_of_the_lesson_is_on_its_page_and_draws(report):
    assert not report["failed_files"], (
        f"files of the site that did not load: {report['failed_files']}"
    )
    nb = executed(PAGE)
    pictures = [
        sum("image/png" in out.get("data", {}) for out in cell.get("outputs", []))
        for cell in nb["cells"]
        if cell["cell_type"] == "code"
    ]
    on_page = [len(cell["images"]) for cell in report["cells"]]
    assert on_page == pictures, f"pictures per code cell: page {on_page}, notebook {pictures}"
    assert sum(on_page) >= 10
    for cell in report["cells"]:
        for img in cell["images"]:
            where = f"cell {cell['index']} ({cell['source'][:50]!r}), {img['src']}"
            assert img["complete"] and img["width"] > 0, f"{where} did not load"
            share = drawn_share(load_rgb(ARTIFACTS / img["screenshot"]))
            assert share > MIN_DRAWN_SHARE, f"{where} is one flat colour ({share:.4f})"


def test_a_3d_view_and_a_pose_player_are_there_as_pictures(report):
    def cell_with(call: str) -> dict:
        found = [c for c in report["cells"] if call in c["source"]]
        assert found, f"no code cell calls {call} on the page"
        return found[0]

    snapshot = cell_with("viz.show_character(")
    assert len(snapshot["images"]) == 1, "the 3D view has no static snapshot"
    strip = cell_with("viz.pose_player(")
    (image,) = strip["images"]
    assert image["width"] > 2 * image["height"], "the pose player's picture is not a frame strip"
    assert "interactive control" not in strip["text"]  # the picture stands for the control


def test_the_formulas_are_typeset_by_the_site_itself(report):
    math = report["math"]
    assert math["mathjax"], "MathJax did not load from the site (npm ci --prefix tools)"
    assert math["formulas"] >= 5 and math["typeset"] == math["formulas"], math


def test_the_text_outputs_are_kept(report):
    checks = [c for c in report["cells"] if "check_levels(" in c["source"]]
    assert checks and "not attempted yet" in checks[0]["text"]
    assert any("round trip OK" in c["text"] for c in report["cells"])
