"""``load_character`` / ``save_character``: pick the format from the file's suffix.

=============  ==========================================================
suffix         format
=============  ==========================================================
``.glb``       skinned glTF 2.0, binary (:mod:`.gltf_load`, :mod:`.gltf_save`)
``.gltf``      skinned glTF 2.0, JSON (buffers embedded on save)
``.txt``       RigNet rig_info + its ``.obj`` (:mod:`.rignet`)
``.npz``       MagicArticulate / Articulation-XL2.0 arrays (:mod:`.npz`)
``.fbx``       saving only: FBX through Blender's exporter (:mod:`.fbx`)
=============  ==========================================================

Explained in lesson 00.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..character import Character
from .errors import CharacterFileError
from .fbx import save_fbx
from .gltf_load import load_gltf
from .gltf_save import save_gltf
from .npz import load_npz, save_npz
from .rignet import load_rignet, save_rignet

#: Suffixes :func:`load_character` and :func:`save_character` understand.
SUPPORTED_SUFFIXES = (".glb", ".gltf", ".txt", ".npz")
#: Suffixes :func:`save_character` writes: those, and FBX (through Blender).
SAVE_SUFFIXES = SUPPORTED_SUFFIXES + (".fbx",)


def _suffix(path: Path, suffixes: tuple[str, ...] = SUPPORTED_SUFFIXES) -> str:
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise CharacterFileError(
            path,
            f"unsupported file type {suffix or '(no suffix)'!r}: use one of {', '.join(suffixes)}",
        )
    return suffix


def load_character(path, *, allow_pickle: bool = False, obj_path=None, entry: int = 0) -> Character:
    """Load a rigged character, choosing the format by suffix.

    Parameters
    ----------
    path : str or Path
        ``.glb``/``.gltf`` (converted from y up to z up), ``.txt`` (RigNet rig_info) or
        ``.npz`` (MagicArticulate / Articulation-XL2.0).
    allow_pickle : bool
        ``.npz`` only: allow unpickling, which Articulation-XL2.0 collections need. Only
        for files you trust; never needed for files this library writes.
    obj_path : str or Path, optional
        ``.txt`` only: the OBJ mesh, when it is not ``<stem>.obj`` beside the text file
        or in RigNet's ``../obj/`` folder.
    entry : int
        ``.npz`` collections only: which model to load.

    Returns
    -------
    Character
        Mesh (V vertices, glTF vertex counts kept), skeleton (J joints), (V, J) weights.

    Raises
    ------
    CharacterFileError
        (a ``ValueError``) naming the file and the problem: missing file, unsupported
        suffix, truncated or malformed content, no skin, NaN, cyclic hierarchy, weights
        that do not sum to 1, an index out of range.
    """
    path = Path(path)
    suffix = _suffix(path)
    if not path.exists():
        raise CharacterFileError(path, "no such file")
    if not path.is_file():
        raise CharacterFileError(path, "not a file")
    if obj_path is not None and suffix != ".txt":
        raise ValueError("obj_path is only used for RigNet .txt files")
    try:
        if suffix in (".glb", ".gltf"):
            return load_gltf(path)
        if suffix == ".txt":
            return load_rignet(path, obj_path)
        return load_npz(path, allow_pickle=allow_pickle, entry=entry)
    except (OSError, UnicodeError) as exc:
        raise CharacterFileError(path, f"cannot read the file ({exc})") from None


def save_character(
    character: Character,
    path,
    *,
    animation: np.ndarray | None = None,
    fps: float = 24.0,
    normals: bool = True,
    obj_path=None,
    root_positions: np.ndarray | None = None,
) -> Path:
    """Save a rigged character, choosing the format by suffix (parent folders are created).

    Parameters
    ----------
    character : Character
    path : str or Path
        ``.glb``/``.gltf`` (skinned glTF 2.0, y up, byte-deterministic), ``.txt`` (RigNet
        rig_info, with the OBJ beside it), ``.npz`` (MagicArticulate keys, no pickle) or
        ``.fbx`` (through Blender, :func:`~.fbx.save_fbx`; needs ``.venv-blender``).
    animation : (T, J, 3, 3) array of float, optional
        glTF and FBX only: local joint rotations per frame, as in :mod:`autoconnect_lite.lbs`,
        stored as one LINEAR quaternion sampler per joint.
    fps : float
        glTF only: frames per second of ``animation``.
    normals : bool
        glTF only: store vertex normals.
    obj_path : str or Path, optional
        ``.txt`` only: where the OBJ goes (default ``<stem>.obj`` beside it).
    root_positions : (T, 3) array of float, optional
        glTF only, with ``animation``: the root joint's position per frame (root motion).

    Returns
    -------
    Path
        ``path``.
    """
    if not isinstance(character, Character):
        raise TypeError(f"save_character needs a Character, got {type(character).__name__}")
    path = Path(path)
    suffix = _suffix(path, SAVE_SUFFIXES)
    if animation is not None and suffix not in (".glb", ".gltf", ".fbx"):
        raise ValueError(f"animations can only be saved to .glb/.gltf/.fbx, not {suffix}")
    if obj_path is not None and suffix != ".txt":
        raise ValueError("obj_path is only used for RigNet .txt files")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".fbx":
        save_fbx(character, path, animation=animation, fps=fps, root_positions=root_positions)
    elif suffix in (".glb", ".gltf"):
        save_gltf(
            character,
            path,
            animation=animation,
            fps=fps,
            normals=normals,
            root_positions=root_positions,
        )
    elif suffix == ".txt":
        save_rignet(character, path, obj_path)
    else:
        save_npz(character, path)
    return path
