"""Build the rendered course: every lesson and appendix executed once, then a static site.

    python tools/build_book.py [--only 00_tour 03_reward_design] [--jobs 2] [--timeout 600]
                               [--no-execute]

1. Each notebook of ``notebooks/`` (the lessons ``NN_*.ipynb`` in order, then the appendices
   ``appendix_*.ipynb``) is executed top to bottom with nbclient, in ``notebooks/`` as a
   student runs it, under the headless settings of ``make test`` (static pyvista pictures,
   matplotlib's Agg), and saved with its outputs to ``_build/executed/``. A cell that raises
   stops the build with the notebook, the cell and the error.
2. An ipywidgets control cannot run without a kernel: its output keeps the picture it
   carries (a pose player's frame strip, a weight map) and what its ``Output`` widgets
   showed (``ipywidgets.interact``'s figure at its first value), and its text becomes a
   one-line note; progress bars go.
3. ``book/index.md`` plus one table of contents (lessons, then appendices) becomes the
   site's front page, and Sphinx with myst-nb (``book/conf.py``) renders
   ``_build/executed/`` into ``_build/html/`` without executing anything.

Open ``_build/html/index.html`` in a browser. ``--only`` builds a site of some notebooks
(while writing one); ``--jobs`` runs that many notebooks at once (one kernel each);
``--no-execute`` renders the executed copies already there (after editing prose or
``book/conf.py``).
Exit status 1 with one line naming the notebook and cell when a notebook fails.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import nbformat

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
BOOK = REPO / "book"
BUILD = REPO / "_build"
EXECUTED = BUILD / "executed"
HTML = BUILD / "html"
#: What the kernels run under: the Makefile's HEADLESS settings (static 3D pictures).
HEADLESS = {
    "VTK_DEFAULT_OPENGL_WINDOW": "vtkEGLRenderWindow",
    "PYVISTA_OFF_SCREEN": "true",
    "PYVISTA_JUPYTER_BACKEND": "static",
    "AUTOCONNECT_VIEWER": "static",
    "MPLBACKEND": "Agg",
    "PYTHONWARNINGS": "ignore",
}
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
#: Widget models of a progress bar.
PROGRESS = {"FloatProgressModel", "IntProgressModel"}
#: The text a control shows in the site in place of its widget.
WIDGET_NOTE = "(an interactive control: run the notebook in JupyterLab to use it)"


def book_notebooks(only: list[str] | None = None) -> list[Path]:
    """The notebooks of the site, in its order: the lessons, then the appendices.

    Parameters
    ----------
    only : list of str, optional
        Stems (``"00_tour"``) or file names to keep; each must exist.
    """
    found = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")) + sorted(
        NOTEBOOKS.glob("appendix_*.ipynb")
    )
    if only is None:
        return found
    stems = {Path(name).stem for name in only}
    missing = sorted(stems - {p.stem for p in found})
    if missing:
        raise SystemExit(f"build_book: no notebook {', '.join(missing)} in {NOTEBOOKS}")
    return [p for p in found if p.stem in stems]


def _widgets(state: dict, model_id: str) -> list[dict]:
    """A widget's stored model and every model inside it, outermost first (ipywidgets'
    stored state: ``model_name`` and ``state``, whose ``children`` name other models)."""
    model = state.get(model_id, {})
    found = [model]
    for child in model.get("state", {}).get("children", []):
        if isinstance(child, str) and child.startswith("IPY_MODEL_"):
            found += _widgets(state, child.removeprefix("IPY_MODEL_"))
    return found


def still_pictures(nb) -> int:
    """Replace what a control needs a kernel for; return how many outputs changed.

    A progress bar (tqdm's) is dropped. Any other widget view gives way to what it showed
    when the notebook ran: its picture (``image/png``, when the control carries one, e.g.
    a pose player's frame strip) and :data:`WIDGET_NOTE` as its text, followed by the
    outputs its ``Output`` widgets held (what ``ipywidgets.interact`` drew). The stored
    widget state goes: no page loads a widget manager.
    """
    state = nb.metadata.pop("widgets", {}).get(WIDGET_STATE, {}).get("state", {})
    changed = 0
    for cell in nb.cells:
        kept = []
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if WIDGET_VIEW not in data:
                kept.append(out)
                continue
            changed += 1
            models = _widgets(state, data.pop(WIDGET_VIEW).get("model_id", ""))
            if PROGRESS & {m.get("model_name") for m in models}:
                continue
            data["text/plain"] = WIDGET_NOTE
            kept.append(out)
            for model in models:
                if model.get("model_name") == "OutputModel":
                    kept += [nbformat.from_dict(o) for o in model["state"].get("outputs", [])]
        if "outputs" in cell:
            cell["outputs"] = kept
    return changed


def _since(start: float) -> float:
    return time.perf_counter() - start


def execute(path: Path, out: Path, timeout_s: int) -> tuple[str, float]:
    """Execute one notebook in its own folder and save it, outputs kept, into ``out``.

    Returns
    -------
    (str, float)
        An error line (``""`` when it ran) and the seconds it took.
    """
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError

    os.environ.update(HEADLESS)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    nb = nbformat.read(path, as_version=4)
    running = {"cell": None}
    client = NotebookClient(
        nb,
        timeout=timeout_s,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
        on_cell_start=lambda cell, cell_index: running.update(cell=cell_index),
    )
    start = time.perf_counter()
    try:
        client.execute()
    except CellExecutionError as exc:
        where = f"{path.name}, cell {running['cell']}"
        return f"{where}: {exc.ename}: {exc.evalue}", _since(start)
    except CellTimeoutError:
        return f"{path.name}, cell {running['cell']}: ran past {timeout_s} s", _since(start)
    still_pictures(nb)
    nbformat.write(nb, out / path.name)
    return "", _since(start)


def write_index(notebooks: list[Path]) -> None:
    """``book/index.md`` plus the tables of contents, as the site's front page."""
    groups = {
        "Lessons": [p.stem for p in notebooks if not p.stem.startswith("appendix_")],
        "Appendices": [p.stem for p in notebooks if p.stem.startswith("appendix_")],
    }
    parts = [(BOOK / "index.md").read_text(encoding="utf-8").rstrip(), ""]
    for caption, stems in groups.items():
        if stems:
            parts += ["```{toctree}", f":caption: {caption}", ":maxdepth: 1", "", *stems, "```", ""]
    (EXECUTED / "index.md").write_text("\n".join(parts), encoding="utf-8")


def build(only: list[str] | None, jobs: int, timeout_s: int, run: bool = True) -> int:
    notebooks = book_notebooks(only)
    if run:
        if EXECUTED.exists():
            shutil.rmtree(EXECUTED)
        EXECUTED.mkdir(parents=True)
        print(f"build_book: executing {len(notebooks)} notebooks, {jobs} at a time", flush=True)
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            n = len(notebooks)
            runs = list(pool.map(execute, notebooks, [EXECUTED] * n, [timeout_s] * n))
        failures = [error for error, _ in runs if error]
        for path, (error, seconds) in zip(notebooks, runs, strict=True):
            print(f"  {path.name}: {seconds:.0f} s{' FAILED' if error else ''}", flush=True)
        if failures:
            print("build_book: " + "; ".join(failures), file=sys.stderr)
            return 1
    else:
        missing = [p.name for p in notebooks if not (EXECUTED / p.name).is_file()]
        if missing:
            print(f"build_book: not executed yet: {', '.join(missing)}", file=sys.stderr)
            return 1
    write_index(notebooks)
    if HTML.exists():
        shutil.rmtree(HTML)
    cmd = [sys.executable, "-m", "sphinx", "-q", "-b", "html", "-c", str(BOOK)]
    cmd += [str(EXECUTED), str(HTML)]
    start = time.perf_counter()
    done = subprocess.run(cmd, check=False, cwd=REPO)
    if done.returncode != 0:
        print(f"build_book: sphinx-build exited with {done.returncode}", file=sys.stderr)
        return 1
    print(f"build_book: {HTML / 'index.html'} ({time.perf_counter() - start:.0f} s of Sphinx)")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NOTEBOOK", help="only these notebooks")
    parser.add_argument("--jobs", type=int, default=2, help="notebooks executed at once")
    parser.add_argument("--timeout", type=int, default=600, help="seconds a cell may take")
    parser.add_argument(
        "--no-execute",
        action="store_true",
        help="render the notebooks already in _build/executed (after editing prose or conf)",
    )
    args = parser.parse_args(argv)
    if args.jobs < 1 or args.timeout < 1:
        parser.error("--jobs and --timeout must be at least 1")
    return build(args.only, args.jobs, args.timeout, run=not args.no_execute)


if __name__ == "__main__":
    sys.exit(main())
