#!/usr/bin/env bash
# Create the Blender environment .venv-blender: Blender as a Python module (PyPI bpy),
# used by autoconnect_lite.io.blender to import the course's exports with Blender's own glTF
# importer. It is kept apart from .venv because bpy is about 1 GB and pins numpy < 2.
#
#   bash tools/make_blender_env.sh          # create it, or do nothing when it is up to date
#
# It installs exactly the lock requirements/blender.txt (bpy and what it needs, made from
# requirements/blender.in by `make lock`).
# Environment: PYTHON (default python3.11; bpy 5.0 wheels exist for CPython 3.11 only),
# BLENDER_ENV (default <repo>/.venv-blender).
# Idempotent: when the environment was installed from this very lock it returns at once.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LOCK="$ROOT/requirements/blender.txt"
BPY_VERSION="$(sed -n 's/^bpy==\([^ ;]*\).*/\1/p' "$LOCK")"
ENV_DIR="${BLENDER_ENV:-$ROOT/.venv-blender}"
PYTHON="${PYTHON:-python3.11}"
STAMP="$ENV_DIR/.lock-$(sha256sum "$LOCK" | cut -c1-16)"

if [[ -z "$BPY_VERSION" ]]; then
    echo "error: $LOCK pins no bpy==VERSION" >&2
    exit 1
fi
if [[ -f "$STAMP" && -x "$ENV_DIR/bin/python" ]]; then
    echo "$ENV_DIR is up to date (bpy $BPY_VERSION, $(basename "$LOCK"))"
    exit 0
fi

if ! command -v "$PYTHON" >/dev/null 2>&1; then
    echo "error: $PYTHON not found; bpy $BPY_VERSION needs CPython 3.11 (set PYTHON=...)" >&2
    exit 1
fi
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    echo "error: $PYTHON is Python $("$PYTHON" -c 'import platform; print(platform.python_version())');" \
        "bpy $BPY_VERSION needs CPython 3.11 (set PYTHON=...)" >&2
    exit 1
fi

if [[ ! -x "$ENV_DIR/bin/python" ]]; then
    echo "creating $ENV_DIR with $PYTHON"
    "$PYTHON" -m venv "$ENV_DIR"
fi
echo "installing bpy==$BPY_VERSION into $ENV_DIR from $(basename "$LOCK") (about 1 GB)"
rm -f "$ENV_DIR"/.bpy-* "$ENV_DIR"/.lock-*
"$ENV_DIR/bin/python" -m pip install --quiet --disable-pip-version-check -r "$LOCK"

# Check that Blender starts headless and that its bundled glTF importer is there.
"$ENV_DIR/bin/python" - "$BPY_VERSION" <<'EOF'
import sys

import bpy

wanted = sys.argv[1]
if bpy.app.version_string != wanted:
    sys.exit(f"error: bpy reports Blender {bpy.app.version_string}, expected {wanted}")
if not hasattr(bpy.ops.import_scene, "gltf"):
    sys.exit("error: Blender's glTF importer (io_scene_gltf2) is not available")
print(f"Blender {bpy.app.version_string} with its glTF importer is ready")
EOF
touch "$STAMP"
