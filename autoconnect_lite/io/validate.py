"""Checking exported files with the Khronos glTF Validator (npm ``gltf-validator``).

The validator runs in node through ``tools/validate_gltf.mjs``; ``make env`` installs it
into ``tools/node_modules``.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

from ..paths import REPO_ROOT

#: The node script that prints the validator's JSON report.
VALIDATOR_SCRIPT = REPO_ROOT / "tools" / "validate_gltf.mjs"
_VALIDATOR_PACKAGE = REPO_ROOT / "tools" / "node_modules" / "gltf-validator"


class ValidatorUnavailable(RuntimeError):
    """node or the gltf-validator package is missing (run ``make env``)."""


def validator_available() -> str | None:
    """``None`` when the validator can run, else the reason it cannot."""
    if shutil.which("node") is None:
        return "node is not on PATH: install Node.js, then run `make env`"
    if not (_VALIDATOR_PACKAGE / "package.json").is_file():
        return f"{_VALIDATOR_PACKAGE} is missing: run `make env` (npm install --prefix tools)"
    return None


def validate_gltf(path, timeout: float = 120.0) -> dict:
    """Validate a ``.glb``/``.gltf`` file with the Khronos glTF Validator.

    Parameters
    ----------
    path : str or Path
        The file.
    timeout : float
        Seconds before giving up.

    Returns
    -------
    dict
        The validator's report; ``report["issues"]["numErrors"]`` (also ``numWarnings``,
        ``numInfos``, ``numHints`` and the ``messages`` list) says how it went.

    Raises
    ------
    ValidatorUnavailable
        When node or ``tools/node_modules/gltf-validator`` is missing (run ``make env``).
    FileNotFoundError
        When ``path`` does not exist.
    RuntimeError
        When the validator cannot read the file at all (its message is included).
    """
    path = Path(path)
    reason = validator_available()
    if reason is not None:
        raise ValidatorUnavailable(f"cannot run the glTF validator: {reason}")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file to validate")
    done = subprocess.run(
        ["node", str(VALIDATOR_SCRIPT), str(path)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"glTF validator failed on {path}: {done.stderr.strip()}")
    return json.loads(done.stdout)
