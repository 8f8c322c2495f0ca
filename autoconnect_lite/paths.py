"""Where the course's files are: shipped samples and checkpoints, and the shared real rigs."""

from __future__ import annotations

import os
from pathlib import Path

#: The repository root (the folder holding ``pyproject.toml``) for an editable install.
REPO_ROOT = Path(__file__).resolve().parents[1]
#: Small characters and checkpoints the project generated and ships.
DATA_SAMPLES = REPO_ROOT / "data_samples"
#: Shipped model checkpoints, one folder each (``model.safetensors`` + ``config.json``).
CHECKPOINTS = DATA_SAMPLES / "checkpoints"


def shared_dir() -> Path | None:
    """The project's ``shared/`` folder (``$AUTOCONNECT_SHARED``, else ``../shared`` beside
    the repository), or ``None`` when it is absent."""
    env = os.environ.get("AUTOCONNECT_SHARED")
    path = Path(env) if env else REPO_ROOT.parent / "shared"
    return path if path.is_dir() else None


def real_rigs_dir() -> Path | None:
    """``shared/real_rigs``: real rigged characters made by others (glTF), or ``None``."""
    shared = shared_dir()
    if shared is None or not (shared / "real_rigs").is_dir():
        return None
    return shared / "real_rigs"


#: The rigged characters among the real rigs (``SimpleSkin`` is a strip and ``RiggedSimple``
#: a two-bone cylinder), as paths inside :func:`real_rigs_dir`.
REAL_CHARACTERS = (
    "CesiumMan.glb",
    "RiggedFigure/RiggedFigure.gltf",
    "Fox.glb",
    "KayKit_Knight.glb",
)


def checkpoint_dir(name: str) -> Path:
    """The folder of the shipped checkpoint ``name``; ``FileNotFoundError`` when absent."""
    path = CHECKPOINTS / name
    if not (path / "config.json").is_file():
        raise FileNotFoundError(
            f"no shipped checkpoint {name!r} in {CHECKPOINTS} (expected {path}/config.json)"
        )
    return path
