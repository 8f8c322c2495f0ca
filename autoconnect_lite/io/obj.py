"""Reading and writing Wavefront OBJ triangle meshes, keeping the file's vertex order.

RigNet's ``skin`` lines index the OBJ's ``v`` lines, so the order must survive: this
reader keeps every ``v`` line as one vertex (no welding, no splitting at UV seams) and
fan-triangulates polygons. Texture coordinates, normals, groups and materials are ignored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import CharacterFileError


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The vertices and triangles of an OBJ file.

    Parameters
    ----------
    path : Path

    Returns
    -------
    vertices : (V, 3) array of float64
        One row per ``v`` line, in file order (extra colour columns are ignored).
    faces : (F, 3) array of int64
        0-based vertex indices; polygons are split into a fan of triangles. Negative
        (relative) OBJ indices are resolved.

    Raises
    ------
    CharacterFileError
        For a malformed ``v``/``f`` line or an index out of range (naming the line).
    """
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    text = path.read_text(encoding="utf-8", errors="replace")
    for number, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            try:
                vertices.append([float(x) for x in parts[1:4]])
            except ValueError:
                raise CharacterFileError(
                    path, f"line {number}: bad vertex {line.strip()!r}"
                ) from None
            if len(vertices[-1]) != 3:
                raise CharacterFileError(path, f"line {number}: a vertex needs x y z")
        elif parts[0] == "f":
            try:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
            except ValueError:
                raise CharacterFileError(
                    path, f"line {number}: bad face {line.strip()!r}"
                ) from None
            if len(idx) < 3:
                raise CharacterFileError(path, f"line {number}: a face needs 3 or more vertices")
            idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]
            bad = [i for i in idx if not 0 <= i < len(vertices)]
            if bad:
                raise CharacterFileError(
                    path,
                    f"line {number}: face index out of range ({len(vertices)} vertices so far)",
                )
            faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    if not vertices:
        raise CharacterFileError(path, "the OBJ file has no vertices")
    if not faces:
        raise CharacterFileError(path, "the OBJ file has no faces")
    return np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Write ``v`` and ``f`` lines (1-based), floats in shortest round-trip form.

    Parameters
    ----------
    path : Path
    vertices : (V, 3) array of float
    faces : (F, 3) array of int
    """
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in np.asarray(vertices)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(faces, dtype=np.int64)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
