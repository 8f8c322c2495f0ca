"""RigNet ``rig_info`` text files with their OBJ mesh.

A rig_info file has one record per line (RigNet, Xu et al. 2020; also the rig files of
MagicArticulate / Articulation-XL2.0)::

    joints NAME X Y Z                 a joint and its position
    root NAME                         the root joint
    hier PARENT CHILD                 a bone
    skin V NAME W NAME W ...          weights of OBJ vertex V (0-based)

The mesh is a separate OBJ whose ``v`` lines the ``skin`` records index. Coordinates are
taken as they are (no change of axes). Names may not contain whitespace.

Where the OBJ is looked for, in order (the first that exists is used):

1. ``obj_path`` when given;
2. ``<folder>/<stem>.obj`` beside the text file;
3. ``<folder>/../obj/<stem>.obj``, RigNet's dataset layout (``rig_info/`` beside ``obj/``).

:func:`load_rignet_skeleton` reads the skeleton alone (no OBJ needed, ``skin`` lines not
used), for ``autoconnect-lite skin``, which finds the rig_info of a mesh by
:func:`rig_candidates`.

Explained in lesson 00.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from ..character import Character, CharacterError
from ..skeleton import Skeleton, SkeletonError
from .errors import CharacterFileError
from .obj import read_obj, write_obj


def obj_candidates(path: Path, obj_path=None) -> list[Path]:
    """The places where the OBJ of rig_info ``path`` is looked for, in order."""
    if obj_path is not None:
        return [Path(obj_path)]
    return [path.with_suffix(".obj"), path.parent.parent / "obj" / f"{path.stem}.obj"]


def load_rignet(path: Path, obj_path=None) -> Character:
    """Load a RigNet rig_info ``.txt`` and its OBJ (see the module docstring for the lookup).

    Parameters
    ----------
    path : Path
        The rig_info text file.
    obj_path : str or Path, optional
        The OBJ mesh; looked up beside ``path`` when omitted.

    Returns
    -------
    Character
        The OBJ's vertices in file order, the joints in file order, (V, J) weights.

    Raises
    ------
    CharacterFileError
        Missing OBJ, unknown record, unknown joint name, a joint with two parents or none,
        a cyclic hierarchy, a vertex without weights or whose weights do not sum to 1.
    """
    candidates = obj_candidates(path, obj_path)
    mesh_file = next((c for c in candidates if c.is_file()), None)
    if mesh_file is None:
        looked = ", ".join(str(c) for c in candidates)
        raise CharacterFileError(path, f"no OBJ mesh found for this rig (looked for {looked})")
    vertices, faces = read_obj(mesh_file)
    names, joints, root, bones, skin = _parse(path)
    index = {n: i for i, n in enumerate(names)}
    parents = _parents(path, names, root, bones)
    weights = np.zeros((len(vertices), len(names)))
    seen = np.zeros(len(vertices), dtype=bool)
    for number, v, pairs in skin:
        if not 0 <= v < len(vertices):
            raise CharacterFileError(
                path,
                f"line {number}: skin vertex {v} is out of range for {len(vertices)} OBJ vertices",
            )
        for name, w in pairs:
            if name not in index:
                raise CharacterFileError(path, f"line {number}: skin names unknown joint {name!r}")
            if not np.isfinite(w) or w < 0:
                raise CharacterFileError(
                    path, f"line {number}: vertex {v} has weight {w} on {name!r}"
                )
            weights[v, index[name]] += w
        seen[v] = True
    if not seen.all():
        v = int(np.flatnonzero(~seen)[0])
        raise CharacterFileError(
            path, f"vertex {v} has no skin line ({int((~seen).sum())} such vertices)"
        )
    try:
        skeleton = Skeleton(joints, parents, names)
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        return Character(mesh, skeleton, weights)
    except (SkeletonError, CharacterError) as exc:
        raise CharacterFileError(path, str(exc)) from exc


def _parents(path: Path, names: list[str], root, bones) -> np.ndarray:
    """(J,) parent of every joint from the ``root`` and ``hier`` records (-1 for the root)."""
    index = {n: i for i, n in enumerate(names)}
    parents = np.full(len(names), -1, dtype=np.int64)
    for number, parent, child in bones:
        for name in (parent, child):
            if name not in index:
                raise CharacterFileError(path, f"line {number}: hier names unknown joint {name!r}")
        if parents[index[child]] >= 0:
            raise CharacterFileError(
                path,
                f"line {number}: joint {child!r} gets a second parent {parent!r} "
                f"(already under {names[parents[index[child]]]!r})",
            )
        parents[index[child]] = index[parent]
    if root is None:
        raise CharacterFileError(path, "no 'root' line")
    if root not in index:
        raise CharacterFileError(path, f"the root {root!r} is not a joint")
    if parents[index[root]] >= 0:
        raise CharacterFileError(
            path, f"the root {root!r} has a parent ({names[parents[index[root]]]!r})"
        )
    orphans = [names[i] for i in np.flatnonzero(parents < 0) if i != index[root]]
    if orphans:
        raise CharacterFileError(path, f"joint {orphans[0]!r} has no parent and is not the root")
    return parents


def load_rignet_skeleton(path) -> Skeleton:
    """The skeleton of a RigNet rig_info ``.txt``, without its mesh or weights.

    Its ``skin`` lines, if any, are read (so a malformed one is still reported) but not
    used; no OBJ is needed.

    Parameters
    ----------
    path : str or Path
        The rig_info text file.

    Returns
    -------
    Skeleton
        The joints in file order, with their names; coordinates as written.

    Raises
    ------
    CharacterFileError
        Missing or unreadable file, unknown record, unknown joint name, a joint with two
        parents or none, a cyclic hierarchy, non-finite coordinates.
    """
    path = Path(path)
    if not path.is_file():
        raise CharacterFileError(path, "no such file" if not path.exists() else "not a file")
    try:
        names, joints, root, bones, _ = _parse(path)
    except OSError as exc:
        raise CharacterFileError(path, f"cannot read the file ({exc})") from None
    parents = _parents(path, names, root, bones)
    try:
        return Skeleton(joints, parents, names)
    except SkeletonError as exc:
        raise CharacterFileError(path, str(exc)) from exc


def rig_candidates(mesh_path) -> list[Path]:
    """Where the rig_info of the mesh ``<folder>/<stem>.<ext>`` is looked for, in order:
    ``<stem>_rig.txt`` and ``<stem>.txt`` beside it, then ``<folder>/../rig_info/<stem>.txt``
    (RigNet's dataset layout, the mirror of :func:`obj_candidates`)."""
    mesh_path = Path(mesh_path)
    folder, stem = mesh_path.parent, mesh_path.stem
    return [
        folder / f"{stem}_rig.txt",
        folder / f"{stem}.txt",
        folder.parent / "rig_info" / f"{stem}.txt",
    ]


def _parse(path: Path):
    names: list[str] = []
    joints: list[list[float]] = []
    root = None
    bones: list[tuple[int, str, str]] = []
    skin: list[tuple[int, int, list[tuple[str, float]]]] = []
    text = path.read_text(encoding="utf-8", errors="replace")
    for number, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        key, what = parts[0], line.strip()[:60]
        if key == "joints" and len(parts) == 5:
            if parts[1] in names:
                raise CharacterFileError(
                    path, f"line {number}: joint {parts[1]!r} is defined twice"
                )
            names.append(parts[1])
            joints.append([_number(x, float, path, number, what) for x in parts[2:5]])
        elif key == "root" and len(parts) == 2:
            root = parts[1]
        elif key == "hier" and len(parts) == 3:
            bones.append((number, parts[1], parts[2]))
        elif key == "skin" and len(parts) >= 4 and len(parts) % 2 == 0:
            pairs = [
                (parts[k], _number(parts[k + 1], float, path, number, what))
                for k in range(2, len(parts), 2)
            ]
            skin.append((number, _number(parts[1], int, path, number, what), pairs))
        else:
            raise CharacterFileError(path, f"line {number}: cannot read {what!r}")
    if not names:
        raise CharacterFileError(path, "no 'joints' lines: not a RigNet rig_info file")
    return names, joints, root, bones, skin


def _number(text: str, kind, path: Path, number: int, what: str):
    try:
        return kind(text)
    except ValueError:
        raise CharacterFileError(path, f"line {number}: bad number {text!r} in {what!r}") from None


def save_rignet(character: Character, path: Path, obj_path=None) -> Path:
    """Write ``character`` as a rig_info ``.txt`` plus its OBJ.

    Parameters
    ----------
    character : Character
    path : Path
        The text file.
    obj_path : str or Path, optional
        Where the OBJ goes; ``<path stem>.obj`` beside the text file when omitted.

    Returns
    -------
    Path
        The OBJ that was written.
    """
    sk = character.skeleton
    spaced = [n for n in sk.names if any(ch.isspace() for ch in n)]
    if spaced:
        raise CharacterFileError(
            path, f"joint name {spaced[0]!r} contains whitespace, which rig_info cannot hold"
        )
    lines = [
        f"joints {n} {float(x)!r} {float(y)!r} {float(z)!r}"
        for n, (x, y, z) in zip(sk.names, sk.joints, strict=True)
    ]
    lines.append(f"root {sk.names[sk.root]}")
    w = character.weights
    for v in range(len(w)):
        cols = np.flatnonzero(w[v] > 0)
        lines.append(f"skin {v} " + " ".join(f"{sk.names[j]} {float(w[v, j])!r}" for j in cols))
    lines += [f"hier {sk.names[p]} {sk.names[c]}" for p, c in sk.bones]
    mesh_file = Path(obj_path) if obj_path is not None else path.with_suffix(".obj")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    write_obj(mesh_file, character.vertices, character.mesh.faces)
    return mesh_file
