"""Opening exported characters in Blender: what Blender's own glTF importer makes of a file.

Blender runs as a Python module (PyPI ``bpy``) in its own environment, ``.venv-blender``
beside ``.venv`` (``make blender-env``, i.e. ``tools/make_blender_env.sh``, creates it:
bpy is about 1 GB and pins numpy < 2, so it stays out of the course's environment).
:func:`inspect_in_blender` runs ``tools/blender_inspect.py`` with that environment's
interpreter in a subprocess; the script imports each file with
``bpy.ops.import_scene.gltf`` (default options) into an empty scene and describes the
armatures, bones, meshes, vertex groups and actions Blender created (the script's
docstring lists every field). Blender converts glTF's y up back to z up, so bone heads
come out in the course's own frame.

:func:`automatic_weights_in_blender` runs ``tools/blender_autoweights.py`` the same way:
it skins a file's meshes again with Ctrl+P > With Automatic Weights (Blender's bone heat)
and returns the weights, the baseline of ``evaluate-skin --real-rigs --baseline blender``.
"""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..paths import REPO_ROOT

#: The script Blender's Python runs to import and describe files.
INSPECT_SCRIPT = REPO_ROOT / "tools" / "blender_inspect.py"
#: The script Blender's Python runs to skin files with Automatic Weights.
AUTOWEIGHTS_SCRIPT = REPO_ROOT / "tools" / "blender_autoweights.py"
#: The Blender environment ``make blender-env`` creates.
BLENDER_ENV = REPO_ROOT / ".venv-blender"
#: Environment variable naming another interpreter that can ``import bpy``.
BLENDER_PYTHON_VAR = "AUTOCONNECT_BLENDER_PYTHON"


class BlenderUnavailable(RuntimeError):
    """No Python with ``bpy`` was found (run ``make blender-env``)."""


class BlenderImportError(RuntimeError):
    """Blender's glTF importer rejected a file, or Blender failed while describing it."""


def blender_python() -> Path:
    """The interpreter of the Blender environment.

    ``$AUTOCONNECT_BLENDER_PYTHON`` when set, else ``.venv-blender/bin/python`` under the
    repository.

    Raises
    ------
    BlenderUnavailable
        When that interpreter does not exist or is not executable.
    """
    override = os.environ.get(BLENDER_PYTHON_VAR)
    if override:
        path = Path(override)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise BlenderUnavailable(
                f"${BLENDER_PYTHON_VAR} is {override!r}, which is not an executable file"
            )
        return path
    path = BLENDER_ENV / "bin" / "python"
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise BlenderUnavailable(
            f"the Blender environment {BLENDER_ENV} is missing: run `make blender-env` "
            f"(tools/make_blender_env.sh) to create it, or set ${BLENDER_PYTHON_VAR} to a "
            "Python that can `import bpy`"
        )
    return path


def blender_available() -> str | None:
    """``None`` when a Blender interpreter is there, else the reason it is not."""
    try:
        blender_python()
    except BlenderUnavailable as exc:
        return str(exc)
    return None


def inspect_many_in_blender(
    paths: Iterable[str | os.PathLike],
    *,
    geometry: bool = False,
    pose_frames: Sequence[int] = (),
    timeout: float = 300.0,
) -> list[dict]:
    """Import several glTF files in one Blender process and describe each.

    One process for many files saves Blender's start-up (about a second) per file.

    Parameters
    ----------
    paths : iterable of str or Path
        ``.glb``/``.gltf`` files.
    geometry : bool
        Also return every mesh's vertices and every vertex group's members and weights.
    pose_frames : sequence of int
        Frames at which to report the posed bone heads (and, with ``geometry``, the
        deformed mesh vertices).
    timeout : float
        Seconds before giving up on Blender.

    Returns
    -------
    list of dict
        One description per file, in order (see ``tools/blender_inspect.py``): keys
        ``path``, ``scene_fps``, ``armatures``, ``meshes``, ``actions`` (and ``poses``).

    Raises
    ------
    BlenderUnavailable
        When the Blender environment is missing.
    FileNotFoundError
        When a file does not exist.
    BlenderImportError
        When Blender's importer rejects a file (its message and the file are named), or
        Blender crashes, times out or prints something that is not the expected JSON.
    """
    files = [Path(p).resolve() for p in paths]
    if not files:
        raise ValueError("inspect_many_in_blender needs at least one file")
    for f in files:
        if not f.is_file():
            raise FileNotFoundError(f"{f}: no such file to open in Blender")
    options = ["--geometry"] if geometry else []
    for frame in pose_frames:
        options += ["--pose-frame", str(int(frame))]
    described = _run_script(INSPECT_SCRIPT, options, files, timeout, "inspecting")
    failed = [f"{d['path']}: {d['error']}" for d in described if "error" in d]
    if failed:
        raise BlenderImportError("Blender could not import " + "; ".join(failed))
    return described


def inspect_in_blender(
    path: str | os.PathLike,
    *,
    geometry: bool = False,
    pose_frames: Sequence[int] = (),
    timeout: float = 300.0,
) -> dict:
    """Import one glTF file in Blender and describe what Blender made of it.

    See :func:`inspect_many_in_blender` for the parameters, the returned description and
    the errors.
    """
    return inspect_many_in_blender(
        [path], geometry=geometry, pose_frames=pose_frames, timeout=timeout
    )[0]


def automatic_weights_in_blender(
    path: str | os.PathLike, *, deform: Sequence[str] = (), timeout: float = 300.0
) -> dict:
    """Skin a glTF file's meshes again with Blender's Automatic Weights (bone heat).

    Runs ``tools/blender_autoweights.py``: import (default options), drop the artist's
    weights, Merge by Distance, parent to the file's own armature With Automatic Weights.

    Parameters
    ----------
    path : str or Path
        A skinned ``.glb``/``.gltf`` file.
    deform : sequence of str
        When given, only these bones deform (the others get no weights); every name must
        be a bone of the file's armature.
    timeout : float
        Seconds before giving up on Blender.

    Returns
    -------
    dict
        ``path``, ``armature``, ``bones``, ``meshes`` (per skinned mesh: ``name``,
        world ``vertices`` after the merge, ``groups`` with ``name``, ``indices`` and
        ``weights``) and ``warnings`` (see the script's docstring).

    Raises
    ------
    BlenderUnavailable
        When the Blender environment is missing.
    FileNotFoundError
        When the file does not exist.
    BlenderImportError
        When Blender cannot import or skin the file (its reason is named), crashes,
        times out or prints something that is not the expected JSON.
    """
    file = Path(path).resolve()
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no such file to skin in Blender")
    options = [item for name in deform for item in ("--deform", str(name))]
    (described,) = _run_script(AUTOWEIGHTS_SCRIPT, options, [file], timeout, "skinning")
    if "error" in described:
        raise BlenderImportError(f"Blender could not skin {file}: {described['error']}")
    return described


def _run_script(
    script: Path, options: list[str], files: list[Path], timeout: float, doing: str
) -> list[dict]:
    """Run a tools/ script with Blender's Python on files; its per-file JSON entries."""
    command = [str(blender_python()), str(script), *options, *(str(f) for f in files)]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        raise BlenderImportError(
            f"Blender did not finish {doing} {len(files)} file(s) within {timeout:g} s"
        ) from None
    if done.returncode != 0:
        raise BlenderImportError(
            f"Blender exited with status {done.returncode} while {doing} "
            f"{', '.join(f.name for f in files)}: {_tail(done.stderr)}"
        )
    try:
        return json.loads(done.stdout)["files"]
    except (json.JSONDecodeError, KeyError, TypeError):
        raise BlenderImportError(
            f"{script.name} printed no JSON report: {_tail(done.stdout + done.stderr)}"
        ) from None


def _tail(text: str, lines: int = 5) -> str:
    kept = [line for line in text.strip().splitlines() if line.strip()][-lines:]
    return " | ".join(kept) if kept else "(no output)"
