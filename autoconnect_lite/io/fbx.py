"""Saving a character as FBX for Unity, Unreal or Blender, through Blender's own exporter.

FBX is a closed format with no well-kept Python writer, so the character goes through
Blender (the ``bpy`` module of ``.venv-blender``, :mod:`.blender`): it is saved as a
``.glb`` in a temporary folder (:mod:`.gltf_save`, with its animation when there is one),
and ``tools/blender_fbx.py`` imports that with Blender's glTF importer and writes the FBX
with Blender's FBX exporter in game-engine settings (-z forward, y up, FBX units scale,
no leaf bones, the action baked on every frame; the script's docstring lists them all).
Bone names, the hierarchy, the bind pose and the weights are the glTF file's.

Explained in lesson 06.
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ..character import Character
from ..paths import REPO_ROOT
from .blender import _tail, blender_python
from .gltf_save import save_gltf

#: The script Blender's Python runs to convert a glTF file to FBX.
FBX_SCRIPT = REPO_ROOT / "tools" / "blender_fbx.py"


class FbxExportError(OSError):
    """Blender failed to write the FBX file (its reason is in the message); an ``OSError``,
    as a failed write is."""


def save_fbx(
    character: Character,
    path,
    *,
    animation: np.ndarray | None = None,
    fps: float = 24.0,
    root_positions: np.ndarray | None = None,
    timeout: float = 300.0,
) -> Path:
    """Write ``character`` (and its animation) to an FBX file with Blender.

    Parameters
    ----------
    character : Character
    path : str or Path
        The ``.fbx`` to write.
    animation : (T, J, 3, 3) array of float, optional
        Local joint rotations per frame (:mod:`autoconnect_lite.lbs`).
    fps : float
        Frames per second of ``animation``.
    root_positions : (T, 3) array of float, optional
        The root joint's position per frame (root motion).
    timeout : float
        Seconds before giving up on Blender.

    Returns
    -------
    Path

    Raises
    ------
    BlenderUnavailable
        Without ``.venv-blender`` (the message says ``make blender-env``).
    FbxExportError
        When Blender fails or times out.
    """
    path = Path(path)
    python = blender_python()
    with tempfile.TemporaryDirectory(prefix="autoconnect-fbx-") as folder:
        glb = Path(folder) / f"{path.stem or 'character'}.glb"
        save_gltf(character, glb, animation=animation, fps=fps, root_positions=root_positions)
        try:
            done = subprocess.run(
                [str(python), str(FBX_SCRIPT), str(glb), str(path.resolve())],
                capture_output=True,
                text=True,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired:
            raise FbxExportError(f"Blender did not write {path} within {timeout:g} s") from None
    if done.returncode != 0 or not path.is_file():
        raise FbxExportError(f"Blender could not write {path}: {_tail(done.stderr, 1)}")
    return path
