"""Where the course's files are: shipped samples and checkpoints, and the real rigs (in the
shared folder, or fetched into a cache)."""

from __future__ import annotations

import json
import os
from pathlib import Path

#: The repository root (the folder holding ``pyproject.toml``) for an editable install.
REPO_ROOT = Path(__file__).resolve().parents[1]
#: Small characters and checkpoints the project generated and ships.
DATA_SAMPLES = REPO_ROOT / "data_samples"
#: Shipped model checkpoints, one folder each (``model.safetensors`` + ``config.json``).
CHECKPOINTS = DATA_SAMPLES / "checkpoints"
#: Overrides where ``autoconnect-lite fetch-real-rigs`` puts the real rigs.
REAL_RIGS_VAR = "AUTOCONNECT_REAL_RIGS"


def shared_dir() -> Path | None:
    """The project's ``shared/`` folder (``$AUTOCONNECT_SHARED``, else ``../shared`` beside
    the repository), or ``None`` when it is absent."""
    env = os.environ.get("AUTOCONNECT_SHARED")
    path = Path(env) if env else REPO_ROOT.parent / "shared"
    return path if path.is_dir() else None


def real_rigs_cache_dir() -> Path:
    """Where ``autoconnect-lite fetch-real-rigs`` puts the real rigs by default:
    ``$AUTOCONNECT_REAL_RIGS``, else ``$XDG_CACHE_HOME/autoconnect-lite/real_rigs``, else
    ``~/.cache/autoconnect-lite/real_rigs``."""
    env = os.environ.get(REAL_RIGS_VAR)
    if env:
        return Path(env).expanduser()
    cache = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(cache) / "autoconnect-lite" / "real_rigs"


def real_rigs_dir() -> Path | None:
    """The real rigged characters made by others (glTF, with ``manifest.json``), or ``None``.

    Looked for in this order:

    1. ``shared/real_rigs`` in the project's shared folder (:func:`shared_dir`);
    2. the folder ``autoconnect-lite fetch-real-rigs`` downloads them to
       (:func:`real_rigs_cache_dir`), once complete: its ``manifest.json``, written after
       every file was verified, is there and so is every file it lists.
    """
    shared = shared_dir()
    if shared is not None and (shared / "real_rigs").is_dir():
        return shared / "real_rigs"
    cache = real_rigs_cache_dir()
    try:
        items = json.loads((cache / "manifest.json").read_text())["items"]
        files = [name for item in items for name in item["sha256"]]
    except (OSError, ValueError, KeyError, TypeError):  # not fetched, or not completely
        return None
    return cache if all((cache / name).is_file() for name in files) else None


#: The rigged characters among the real rigs, as paths inside :func:`real_rigs_dir`: what
#: the rigger is scored on and the zoo is compared with (``RiggedSimple``, a bent two-bone
#: cylinder, and ``SimpleSkin``, a strip, are not characters).
RIGGED_CHARACTERS = (
    "CesiumMan.glb",
    "RiggedFigure/RiggedFigure.gltf",
    "Fox.glb",
    "KayKit_Knight.glb",
)
#: The real rigs whose artists' weights the skinning is scored on: the characters and
#: ``RiggedSimple`` (``SimpleSkin.gltf``, 10 vertices and 2 joints, is left out).
REAL_RIGS = (*RIGGED_CHARACTERS, "RiggedSimple.glb")


def shown_path(path) -> str:
    """``path`` relative to the repository when it lies inside it, else as given: what logs
    and result files record, so they read the same on every clone."""
    resolved = Path(path).resolve()
    return (
        resolved.relative_to(REPO_ROOT).as_posix()
        if resolved.is_relative_to(REPO_ROOT)
        else str(path)
    )


def checkpoint_dir(name: str) -> Path:
    """The folder of the shipped checkpoint ``name``; ``FileNotFoundError`` when absent."""
    path = CHECKPOINTS / name
    if not (path / "config.json").is_file():
        raise FileNotFoundError(
            f"no shipped checkpoint {name!r} in {CHECKPOINTS} (expected {path}/config.json)"
        )
    return path


def real_rig_files(files, names, what: str) -> tuple[list, list[str]]:
    """The files a ``--real-rigs [FILE ...]`` option names, and how to show them.

    Parameters
    ----------
    files : list of Path
        The files given; none: ``names`` in the real rigs' folder
        (:func:`real_rigs_dir`).
    names : sequence of str
        The default files, relative to that folder.
    what : str
        What the command does with them, for the error when the folder is absent
        (``"scores the artists' weights of"``).

    Returns
    -------
    paths : list of Path
    shown : list of str
        As JSON and tables name them (``real_rigs/NAME`` for the defaults).

    Raises
    ------
    FileNotFoundError
        Without files, when the real rigs' folder is absent.
    """
    if files:
        return list(files), [str(f) for f in files]
    root = real_rigs_dir()
    if root is None:
        raise FileNotFoundError(
            f"--real-rigs without files {what} ../shared/real_rigs, which is absent "
            "(run autoconnect-lite fetch-real-rigs, or name the files)"
        )
    return [root / name for name in names], [f"real_rigs/{name}" for name in names]
