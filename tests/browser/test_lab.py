"""The course as a student meets it: the notebooks in a real JupyterLab, in headless chromium.

For every notebook with a 3D viewer or a widget, a JupyterLab server (loopback, random token,
its own config and settings) opens the notebook in Debian's chromium, driven by
``tools/lab_browser.mjs`` (playwright-core), runs all cells with JupyterLab's command
``notebook:run-all-cells`` (the Run menu's entry) and checks that

- every code cell ran and none shows an error, and the kernel raised none (widget callbacks
  included, whose errors JupyterLab shows only in its log console);
- every viewer (a trame ``<iframe>``, a ``<canvas>`` or an ``<img>``) draws something: the
  middle of its picture is not one flat colour; an interactive one turns when the mouse
  drags across it;
- moving a slider (a mouse drag) and picking another option of a dropdown (the first of
  each in every cell) changes what a viewer shows, preferably the one in the control's own
  cell, the kernel survives it, and the changed picture still draws something.

Lesson 00 runs three times: with the interactive viewer a student gets by default
(``AUTOCONNECT_VIEWER=interactive``: pyvista's trame backend, pictures rendered in the kernel),
with WebGL drawing in the browser (trame mode ``client``: vtk.js, SwiftShader in headless
chromium) and with the static fallback (``AUTOCONNECT_VIEWER=static``); the other lessons run
with the default interactive viewer. Screenshots, a ``report.json`` per run and the JupyterLab
log are kept under ``test-artifacts/browser/<backend>/``; ``timings.txt`` sums up the runs.

The test needs chromium, node and ``tools/node_modules`` (``tests/browser/ensure_chromium.sh``
installs what is missing) and takes minutes, so it runs only when ``AUTOCONNECT_LITE_BROWSER=1``
(``make test-browser``); the library suite (``pytest tests``) skips it.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = REPO / "notebooks"
ARTIFACTS = REPO / "test-artifacts" / "browser"
DRIVER = REPO / "tools" / "lab_browser.mjs"
CHROMIUM = Path(os.environ.get("CHROMIUM", "/usr/bin/chromium"))
GATE = "AUTOCONNECT_LITE_BROWSER"
#: The lesson every student opens first: it must have a viewer, a slider and a dropdown, and
#: it also runs with the static fallback.
TOUR = "00_tour.ipynb"
#: Seconds the whole notebook may take to run in the browser (nbval's budget is 2 minutes).
RUN_TIMEOUT_S = 240
#: A picture "draws something" when, in its middle (the central 60 % in each direction),
#: more than this share of pixels differs from the most common colour there.
MIN_DRAWN_SHARE = 0.01
#: A widget "changes what the viewer shows" when this share of a viewer's pixels changes.
MIN_CHANGED_SHARE = 0.002

if os.environ.get(GATE) != "1":
    pytest.skip(f"the browser test runs with {GATE}=1 (make test-browser)", allow_module_level=True)

# JupyterLab settings for a test run: no news or update prompts over the notebook, never
# save the notebook (the repository's copy stays as committed), every cell rendered.
LAB_SETTINGS = {
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
    "@jupyterlab/docmanager-extension/plugin.jupyterlab-settings": {"autosave": False},
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
}
#: How each run shows views: the environment its JupyterLab (and so its kernels) gets.
#: ``interactive`` is what a student gets by default (pyvista's trame backend in mode
#: ``trame``: the kernel renders, the iframe shows the pictures); ``webgl`` draws in the
#: browser (trame mode ``client``: vtk.js on a WebGL canvas, SwiftShader in headless
#: chromium); ``static`` is the fallback that the single setting switches on.
BACKENDS = {
    "interactive": {"AUTOCONNECT_VIEWER": "interactive"},
    "webgl": {"AUTOCONNECT_VIEWER": "interactive", "PYVISTA_JUPYTER_BACKEND": "client"},
    "static": {"AUTOCONNECT_VIEWER": "static"},
}
# What the kernel must not inherit from a headless test shell: these select static images
# (the Makefile's HEADLESS settings) or a non-inline matplotlib backend.
DROPPED_ENV = (
    "PYVISTA_OFF_SCREEN",
    "PYVISTA_JUPYTER_BACKEND",
    "AUTOCONNECT_VIEWER",
    "MPLBACKEND",
    "JUPYTER_TOKEN",
    "JUPYTER_CONFIG_DIR",
    "JUPYTER_RUNTIME_DIR",
)


def _uses_viewers(path: Path) -> bool:
    """Whether a notebook shows a 3D viewer or an ipywidgets control."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    code = "\n".join(
        "".join(c.get("source", "")) for c in nb.get("cells", []) if c.get("cell_type") == "code"
    )
    return any(word in code for word in ("viz.", "autoconnect_lite.viz", "ipywidgets", "interact("))


def _cases() -> list:
    notebooks = sorted(p.name for p in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb") if _uses_viewers(p))
    cases = [
        pytest.param("interactive", name, id=f"interactive-{Path(name).stem}") for name in notebooks
    ]
    if TOUR in notebooks:
        cases += [
            pytest.param(backend, TOUR, id=f"{backend}-{Path(TOUR).stem}")
            for backend in ("webgl", "static")
        ]
    return cases


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_group(proc: subprocess.Popen, grace_s: float) -> None:
    """SIGTERM the process group this test started, then SIGKILL what is left."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=grace_s)
    # the kernels and trame servers it left, if any
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    if proc.poll() is None:
        proc.wait(timeout=10)


@dataclass
class LabServer:
    """A JupyterLab server on a free loopback port, serving ``notebooks/``."""

    backend: str
    home: Path
    port: int = field(default_factory=_free_port)
    token: str = field(default_factory=lambda: secrets.token_hex(16))
    proc: subprocess.Popen | None = None

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self, timeout_s: float = 90) -> None:
        settings = self.home / "settings"
        for rel, values in LAB_SETTINGS.items():
            target = settings / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(json.dumps(values), encoding="utf-8")
        env = {k: v for k, v in os.environ.items() if k not in DROPPED_ENV}
        env.update(
            **BACKENDS[self.backend],
            JUPYTER_CONFIG_DIR=str(self.home / "config"),
            JUPYTER_RUNTIME_DIR=str(self.home / "runtime"),
            IPYTHONDIR=str(self.home / "ipython"),
            VTK_DEFAULT_OPENGL_WINDOW=os.environ.get(
                "VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow"
            ),
        )
        cmd = [
            sys.executable,
            "-m",
            "jupyterlab",
            "--no-browser",
            "--allow-root",
            "--ip=127.0.0.1",
            f"--port={self.port}",
            "--ServerApp.port_retries=0",
            f"--ServerApp.token={self.token}",
            f"--ServerApp.root_dir={NOTEBOOKS}",
            "--LabApp.expose_app_in_browser=True",
            f"--LabApp.workspaces_dir={self.home / 'workspaces'}",
            f"--LabApp.user_settings_dir={settings}",
            # checkpoints (made when a notebook is opened) go to the temporary home, not
            # into notebooks/.ipynb_checkpoints
            f"--FileCheckpoints.checkpoint_dir={self.home / 'checkpoints'}",
        ]
        self.log = open(self.home / "jupyterlab.log", "wb")
        self.proc = subprocess.Popen(
            cmd,
            cwd=NOTEBOOKS,
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(
                    f"JupyterLab exited with {self.proc.returncode}:\n" + self.log_tail()
                )
            try:
                self.api("GET", "/api/status")
                return
            except (urllib.error.URLError, ConnectionError, OSError):
                time.sleep(0.5)
        raise RuntimeError(f"JupyterLab did not answer within {timeout_s} s:\n" + self.log_tail())

    def api(self, method: str, path: str, timeout_s: float = 10):
        request = urllib.request.Request(
            self.base + path, method=method, headers={"Authorization": f"token {self.token}"}
        )
        with urllib.request.urlopen(request, timeout=timeout_s) as response:
            body = response.read()
        return json.loads(body) if body else None

    def shutdown_kernels(self) -> None:
        """Shut down every kernel this server runs (one per opened notebook)."""
        for session in self.api("GET", "/api/sessions") or []:
            with contextlib.suppress(urllib.error.URLError, OSError):
                self.api("DELETE", f"/api/sessions/{session['id']}", timeout_s=30)

    def log_tail(self, n: int = 4000) -> str:
        self.log.flush()
        return (self.home / "jupyterlab.log").read_bytes()[-n:].decode("utf-8", "replace")

    def stop(self) -> None:
        if self.proc is None:
            return
        try:
            self.api("POST", "/api/shutdown", timeout_s=10)
            self.proc.wait(timeout=20)
        except (urllib.error.URLError, OSError, subprocess.TimeoutExpired):
            pass
        _stop_group(self.proc, grace_s=10)
        self.log.close()
        keep = ARTIFACTS / self.backend
        keep.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(self.home / "jupyterlab.log", keep / "jupyterlab.log")

    def saved_files(self) -> list[str]:
        """The files JupyterLab saved (it must save none: the notebooks stay as committed)."""
        return [
            line.split("Saving file at", 1)[1].strip()
            for line in self.log_tail(1_000_000).splitlines()
            if "Saving file at" in line
        ]

    def crash_lines(self) -> str:
        """The lines of the server log that tell how a kernel died."""
        words = ("terminate called", "Segmentation", "Aborted", "restarting kernel", "ERR|")
        lines = [
            line for line in self.log_tail(200_000).splitlines() if any(w in line for w in words)
        ]
        return "\n".join(lines[-8:])


@pytest.fixture(scope="module", autouse=True)
def fresh_artifacts():
    """Start each run with an empty ``test-artifacts/browser/``."""
    if ARTIFACTS.exists():
        shutil.rmtree(ARTIFACTS)
    ARTIFACTS.mkdir(parents=True)


@pytest.fixture(scope="module")
def lab(request, tmp_path_factory, fresh_artifacts):
    """A JupyterLab server whose kernels show views with ``request.param``'s backend."""
    for need, hint in (
        (CHROMIUM, "run tests/browser/ensure_chromium.sh"),
        (REPO / "tools" / "node_modules" / "playwright-core", "run npm install --prefix tools"),
    ):
        if not need.exists():
            pytest.fail(f"{need} is missing: {hint}")
    if shutil.which("node") is None:
        pytest.fail("node is missing: the browser driver tools/lab_browser.mjs needs it")
    for attempt in range(3):  # another process may take the free port before the server
        server = LabServer(request.param, tmp_path_factory.mktemp(f"lab-{request.param}"))
        try:
            server.start()
            break
        except RuntimeError:
            server.stop()
            if attempt == 2:
                raise
    try:
        yield server
    finally:
        server.stop()


def drive(server: LabServer, notebook: str, out: Path, *extra: str) -> dict:
    """Run ``tools/lab_browser.mjs`` on one notebook and return its report.

    ``extra`` are more driver arguments, e.g. ``"--open-timeout", "10"``.
    """
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    cmd = [
        "node",
        str(DRIVER),
        "--base",
        server.base,
        "--token",
        server.token,
        "--notebook",
        notebook,
        "--out",
        str(out),
        "--timeout",
        str(RUN_TIMEOUT_S),
        *extra,
    ]
    proc = subprocess.Popen(
        cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True
    )
    try:
        log, _ = proc.communicate(timeout=RUN_TIMEOUT_S + 180)
    except subprocess.TimeoutExpired:
        _stop_group(proc, grace_s=5)  # node and the chromium it started
        log, _ = proc.communicate()
        pytest.fail(f"the browser driver did not finish:\n{log.decode(errors='replace')[-3000:]}")
    finally:
        server.shutdown_kernels()
    (out / "driver.log").write_bytes(log)
    report_path = out / "report.json"
    if not report_path.exists():
        pytest.fail(
            f"the browser driver wrote no report (exit {proc.returncode}):\n"
            + log.decode(errors="replace")[-3000:]
        )
    return json.loads(report_path.read_text(encoding="utf-8"))


def load_rgb(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def drawn_share(image: np.ndarray) -> float:
    """Share of the middle of ``image`` (central 60 % each way) off its most common colour."""
    h, w = image.shape[:2]
    middle = image[int(0.2 * h) : int(0.8 * h), int(0.2 * w) : int(0.8 * w)].reshape(-1, 3)
    colours, counts = np.unique(middle, axis=0, return_counts=True)
    background = colours[counts.argmax()]
    return float((np.abs(middle - background).max(axis=1) > 8).mean())


def changed_share(a: np.ndarray, b: np.ndarray) -> float:
    """Share of pixels that differ between two pictures of one viewer."""
    if a.shape != b.shape:
        return 1.0
    return float((np.abs(a - b).max(axis=2) > 8).mean())


def describe_errors(report: dict) -> list[str]:
    errors = []
    for cells in (report.get("cells", []), report.get("cells_after_widgets", [])):
        for cell in cells:
            for out in cell["outputs"]:
                if out["type"] == "error":
                    errors.append(
                        f"cell {cell['index']} ({cell['source'][:60]!r}): "
                        f"{out['ename']}: {out['evalue']}"
                    )
    for err in report.get("kernel_errors", []):
        errors.append(
            f"kernel ({err['parent']}): {err['ename']}: {err['evalue']}\n{err['traceback'][-1500:]}"
        )
    return sorted(set(errors))


@pytest.mark.parametrize("lab, notebook", _cases(), indirect=["lab"])
def test_notebook_in_jupyterlab(lab, notebook):
    out = ARTIFACTS / lab.backend / Path(notebook).stem
    report = drive(lab, notebook, out)
    line = (
        f"{lab.backend} {notebook}: {json.dumps(report.get('timings', {}))}; "
        f"JupyterLab {report.get('jupyterlab')}; chromium {report.get('chromium')}; "
        f"WebGL {report.get('webgl')}"
    )
    print(line)
    with open(ARTIFACTS / "timings.txt", "a", encoding="utf-8") as f:
        f.write(line + "\n")

    shot = report.get("failure_screenshot")
    assert "failure" not in report, (
        f"the browser run failed:\n{report['failure']}\n"
        + (f"the page at that moment: {out / shot}\n" if shot else "")
        + "".join(f"dialog: {d}\n" for d in report.get("dialogs_at_failure", []))
        + "\n".join(describe_errors(report))
    )
    assert not lab.saved_files(), f"JupyterLab saved {lab.saved_files()}: it must save nothing"

    # every code cell ran and nothing raised
    not_run = [c["index"] for c in report["cells"] if c["executionCount"] is None]
    errors = describe_errors(report)
    assert not errors, "errors in the notebook:\n" + "\n".join(errors)
    assert not not_run, f"code cells that did not run: {not_run}"
    assert not report["dialogs_after_run"], f"dialogs after the run: {report['dialogs_after_run']}"

    # every viewer draws something
    viewers = report["viewers"]
    assert viewers, "no viewer (canvas, img or iframe) in any output"
    blank = {v["id"]: round(drawn_share(load_rgb(out / v["screenshot"])), 4) for v in viewers}
    blank = {k: s for k, s in blank.items() if s <= MIN_DRAWN_SHARE}
    assert not blank, f"viewers whose middle is one flat colour (share drawn): {blank}"
    tags = {v["tag"] for v in viewers}
    if lab.backend == "static":
        assert "iframe" not in tags, "the static fallback still shows an interactive viewer"
    elif notebook == TOUR:  # other lessons may draw only 2D figures
        assert "iframe" in tags, f"no trame viewer (iframe) in interactive mode, only {tags}"
    if lab.backend == "webgl":
        webgl = [c for c in report["canvases"] if c["context"].startswith("webgl")]
        assert webgl, f"no WebGL canvas in the trame viewers: {report['canvases']}"
    if "iframe" in tags:  # the mouse turns an interactive view, and it still draws
        turn = report["rotation"]
        assert turn["before"] and turn["after"], f"viewer {turn['id']} went away when turned"
        a, b = load_rgb(out / turn["before"]), load_rgb(out / turn["after"])
        assert changed_share(a, b) > MIN_CHANGED_SHARE, (
            f"dragging the mouse over viewer {turn['id']} (cell {turn['cell']}) did not turn it"
        )
        assert drawn_share(b) > MIN_DRAWN_SHARE, f"viewer {turn['id']} is blank once turned"

    # every slider and dropdown changes what its viewer shows (the one in its own cell, if
    # any), the kernel survives it, and the changed picture still draws something
    interactions = report["interactions"]
    kinds = {i["kind"] for i in interactions}
    if notebook == TOUR:
        assert {"slider", "dropdown"} <= kinds, (
            f"lesson 00 needs a pose slider and a joint picker, found {sorted(kinds)}"
        )
    for step in interactions:
        what = f"{step['kind']} {step['label']!r} in cell {step['cell']}"
        assert step["operated"] and step["value_after"] != step["value_before"], (
            f"{what}: could not change its value ({step['value_before']!r})"
        )
        assert not step["kernel_events"] and not step["dialogs"], (
            f"{what}: the kernel did not survive the change ({step['kernel_events']}, "
            f"dialogs {step['dialogs']}); JupyterLab's log says:\n{lab.crash_lines()}"
        )
        own = [v for v in step["viewers"] if v["cell"] == step["cell"]]
        changes = {}
        for v in own or step["viewers"]:
            if v["before"] is None or v["after"] is None:
                # a picture appeared, or gave way to text (e.g. "not a valid perturbation")
                changes[v["id"]] = (
                    1.0,
                    drawn_share(load_rgb(out / v["after"])) if v["after"] else None,
                )
                continue
            a, b = load_rgb(out / v["before"]), load_rgb(out / v["after"])
            share = changed_share(a, b)
            if share > MIN_CHANGED_SHARE:
                changes[v["id"]] = (share, drawn_share(b))
        assert changes, f"{what}: {step['value_before']} -> {step['value_after']} changed no viewer"
        broken = {
            k: round(d, 4)
            for k, (_, d) in changes.items()
            if d is not None and d <= MIN_DRAWN_SHARE
        }
        assert not broken, f"{what}: after the change these viewers are blank: {broken}"
    assert not report["kernel_events"], (
        f"the kernel died or restarted: {report['kernel_events']}\n{lab.crash_lines()}"
    )


@pytest.mark.parametrize("lab", ["static"], indirect=True)
def test_a_failed_run_names_jupyterlab_what_it_waited_for_and_leaves_a_picture(lab):
    """A driver that cannot do its job says which JupyterLab it drove and what it waited for,
    and keeps a screenshot of the page: here a notebook that does not exist never opens."""
    out = ARTIFACTS / lab.backend / "missing_notebook"
    report = drive(lab, "no_such_lesson.ipynb", out, "--open-timeout", "10")
    import jupyterlab

    assert f"JupyterLab {jupyterlab.__version__}:" in report.get("failure", ""), report
    assert "waiting for the notebook and its kernel" in report["failure"]
    assert report["jupyterlab"] == jupyterlab.__version__
    assert report.get("failure_screenshot") == "failure.png"
    assert load_rgb(out / "failure.png").size > 0
