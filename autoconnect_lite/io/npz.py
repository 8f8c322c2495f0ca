"""MagicArticulate / Articulation-XL2.0 ``.npz`` characters.

Articulation-XL2.0 (Song et al., MagicArticulate, CVPR 2025) ships its data as
``np.savez_compressed(out, data_list)``: one array ``arr_0`` of pickled Python dicts, one
per model, with the keys

    vertices (V, 3), faces (F, 3), normals (V, 3), joints (J, 3), bones (J-1, 2) as
    (parent, child) joint indices, root_index, uuid, pc_w_norm (8192, 6), joint_names (J,),
    skinning_weights_value / skinning_weights_rows / skinning_weights_cols /
    skinning_weights_shape (a scipy COO matrix of shape (V, J); some of their scripts
    spell the index keys ``_row`` / ``_col``).

Such a file can only be read by unpickling, which runs code from the file: it is loaded
only when the caller passes ``allow_pickle=True`` (and ``entry`` picks the model).

The same keys stored as plain arrays, one model per file, need no pickle; that is what
:func:`save_npz` writes (``joint_names`` as a unicode array), and what is read by
default. A dense ``skinning_weights`` (V, J) array is accepted instead of the COO keys.
Coordinates are taken as they are (MagicArticulate normalizes its meshes itself).

Explained in lesson 00.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import trimesh

from ..character import Character, CharacterError
from ..skeleton import Skeleton, SkeletonError
from .errors import CharacterFileError

#: Keys every model needs (plus the skinning weights, dense or COO).
REQUIRED_KEYS = ("vertices", "faces", "joints", "bones", "root_index")
_COO = (
    "skinning_weights_value",
    "skinning_weights_rows",
    "skinning_weights_cols",
    "skinning_weights_shape",
)
_COO_ALIASES = {
    "skinning_weights_rows": "skinning_weights_row",
    "skinning_weights_cols": "skinning_weights_col",
}


def load_npz(path: Path, *, allow_pickle: bool = False, entry: int = 0) -> Character:
    """Load one character from a MagicArticulate / Articulation-XL2.0 ``.npz``.

    Parameters
    ----------
    path : Path
    allow_pickle : bool
        Needed (and only then honoured) for Articulation-XL2.0 collections, whose entries
        are pickled dicts. Unpickling can run arbitrary code: pass True only for files you
        trust.
    entry : int
        Which model of a collection to load.

    Returns
    -------
    Character

    Raises
    ------
    CharacterFileError
        When a key is missing (naming it), the file needs pickle and ``allow_pickle`` is
        false, the arrays disagree in shape, the bones do not form a tree, or weights do
        not sum to 1.
    """
    try:
        data = np.load(path, allow_pickle=allow_pickle)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise CharacterFileError(path, f"not a readable .npz archive ({exc})") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise CharacterFileError(
            path, "this is a single .npy array, not an .npz archive of named arrays"
        )
    with data:
        record = _record(data, path, entry)
    return _character(record, path)


def _record(data, path: Path, entry: int) -> dict:
    keys = list(data.keys())
    try:
        if keys == ["arr_0"]:
            items = data["arr_0"]
            if not 0 <= entry < len(items):
                raise CharacterFileError(
                    path, f"entry {entry} is out of range: the collection holds {len(items)} models"
                )
            record = items[entry]
            if not isinstance(record, dict):
                raise CharacterFileError(
                    path, f"entry {entry} is a {type(record).__name__}, not a dict of arrays"
                )
            return record
        return {k: data[k] for k in keys}
    except ValueError as exc:
        if isinstance(exc, CharacterFileError) or "allow_pickle" not in str(exc):
            raise
        raise CharacterFileError(
            path,
            "this file stores pickled Python objects (an Articulation-XL2.0 collection); "
            "unpickling can run code from the file, so it is refused unless you pass "
            "allow_pickle=True for a file you trust",
        ) from None


def _get(record: dict, key: str, path: Path):
    if key in record:
        return record[key]
    if key in _COO_ALIASES and _COO_ALIASES[key] in record:
        return record[_COO_ALIASES[key]]
    raise CharacterFileError(
        path,
        f"missing key {key!r} (the file has {sorted(record)}); a MagicArticulate npz needs "
        f"{list(REQUIRED_KEYS)} and skinning_weights or {list(_COO)}",
    )


def _character(record: dict, path: Path) -> Character:
    arrays = {k: np.asarray(_get(record, k, path)) for k in REQUIRED_KEYS}
    vertices = arrays["vertices"].astype(np.float64)
    faces = arrays["faces"]
    joints = arrays["joints"].astype(np.float64)
    bones = arrays["bones"].astype(np.int64).reshape(-1, 2)
    root = int(arrays["root_index"])
    n_v, n_j = len(vertices), len(joints)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise CharacterFileError(
            path, f"vertices {vertices.shape} and faces {faces.shape} must be (N, 3)"
        )
    if faces.min() < 0 or faces.max() >= n_v:
        raise CharacterFileError(path, f"a face index is out of range for {n_v} vertices")
    if "skinning_weights" in record:
        weights = np.asarray(record["skinning_weights"], dtype=np.float64)
    else:
        weights = _dense_weights(record, path)
    if weights.shape != (n_v, n_j):
        raise CharacterFileError(
            path, f"skinning weights have shape {weights.shape}, expected (V, J) = ({n_v}, {n_j})"
        )
    if not np.isfinite(weights).all() or (weights < 0).any():
        v = int(np.flatnonzero(~(np.isfinite(weights) & (weights >= 0)).all(axis=1))[0])
        raise CharacterFileError(path, f"vertex {v} has a negative or non-finite weight")
    parents = _parents(bones, root, n_j, path)
    names = record.get("joint_names")
    names = None if names is None else [str(n) for n in np.asarray(names).tolist()]
    family = record.get("family")
    family = str(np.asarray(family)) if family is not None else None
    try:
        skeleton = Skeleton(joints, parents, names)
        mesh = trimesh.Trimesh(vertices, faces.astype(np.int64), process=False)
        return Character(mesh, skeleton, weights, family=family)
    except (SkeletonError, CharacterError) as exc:
        raise CharacterFileError(path, str(exc)) from exc


def _dense_weights(record: dict, path: Path) -> np.ndarray:
    value, rows, cols, shape = (np.asarray(_get(record, k, path)) for k in _COO)
    shape = tuple(int(s) for s in shape)
    if len(shape) != 2 or not (len(value) == len(rows) == len(cols)):
        raise CharacterFileError(path, "skinning_weights_* do not describe a (V, J) sparse matrix")
    rows, cols = rows.astype(np.int64), cols.astype(np.int64)
    if len(rows) and (
        rows.min() < 0 or rows.max() >= shape[0] or cols.min() < 0 or cols.max() >= shape[1]
    ):
        raise CharacterFileError(path, f"a skinning weight index is out of range for shape {shape}")
    dense = np.zeros(shape)
    np.add.at(dense, (rows, cols), value.astype(np.float64))
    return dense


def _parents(bones: np.ndarray, root: int, n_joints: int, path: Path) -> np.ndarray:
    if not 0 <= root < n_joints:
        raise CharacterFileError(path, f"root_index {root} is out of range for {n_joints} joints")
    if len(bones) and (bones.min() < 0 or bones.max() >= n_joints):
        raise CharacterFileError(
            path, f"a bone names a joint index out of range for {n_joints} joints"
        )
    parents = np.full(n_joints, -1, dtype=np.int64)
    for parent, child in bones:
        if parents[child] >= 0:
            raise CharacterFileError(
                path, f"joint {child} has two parents, {parents[child]} and {parent}"
            )
        parents[child] = parent
    if parents[root] >= 0:
        raise CharacterFileError(path, f"the root joint {root} has a parent ({parents[root]})")
    orphans = [j for j in np.flatnonzero(parents < 0) if j != root]
    if orphans:
        raise CharacterFileError(
            path, f"joint {orphans[0]} has no parent (no bone) and is not the root"
        )
    return parents


def save_npz(character: Character, path: Path) -> None:
    """Write ``character`` as a single-model MagicArticulate-style ``.npz`` (no pickle).

    Keys: ``vertices``, ``faces``, ``joints``, ``bones`` (parent, child), ``root_index``,
    ``joint_names``, ``uuid`` (the file stem), ``skinning_weights_value/rows/cols/shape``
    (COO, row-major), and ``family`` when the character has one.
    """
    sk = character.skeleton
    w = character.weights
    rows, cols = np.nonzero(w)
    arrays = {
        "vertices": character.vertices.astype(np.float64),
        "faces": np.asarray(character.mesh.faces, dtype=np.int64),
        "joints": sk.joints.astype(np.float64),
        "bones": sk.bones.astype(np.int64),
        "root_index": np.int64(sk.root),
        "joint_names": np.asarray(sk.names, dtype=str),
        "uuid": np.asarray(path.stem),
        "skinning_weights_value": w[rows, cols],
        "skinning_weights_rows": rows.astype(np.int64),
        "skinning_weights_cols": cols.astype(np.int64),
        "skinning_weights_shape": np.asarray(w.shape, dtype=np.int64),
    }
    if character.family is not None:
        arrays["family"] = np.asarray(character.family)
    with path.open("wb") as f:
        np.savez_compressed(f, **arrays)
