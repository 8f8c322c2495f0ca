"""Loading a skinned glTF 2.0 character (``.glb`` or ``.gltf``).

What is read, and how (DESIGN §1, §7, §8):

* **Container.** pygltflib reads the file: the GLB chunks or the ``.gltf`` text, its JSON
  as pygltflib objects, and the buffers (GLB BIN chunk, base64 data URIs, files beside
  the ``.gltf``). Before that a ``.glb`` header and its chunk table are checked (magic,
  version, declared length, chunk bounds), so a truncated file is reported as such.
  Two pygltflib steps are replaced (:class:`_Gltf`): its JSON decoding, 6-15 s on
  ``KayKit_Knight.glb`` (8839 accessors), and its data URI decoding, which knows one
  MIME type only. Accessors are decoded with numpy (:mod:`.accessors`).
* **Skinned geometry.** Every mesh node with a ``skin`` contributes its triangle
  primitives that carry ``JOINTS_0``/``WEIGHTS_0`` (and ``JOINTS_1``/``WEIGHTS_1`` ...).
  They are merged into one mesh (vertex indices offset), keeping the glTF vertex counts
  (no welding: trimesh ``process=False``). Unskinned meshes (props) are ignored.
* **Bind frame.** For each skin, ``A = world(r) @ inverseBind(r)`` of its deforming joint
  ``r`` nearest the root maps the mesh's bind-space vertices into the scene; vertices
  become ``A @ v`` and a skin joint sits at ``A @ inverseBind(j)^-1 @ 0`` (which is its
  node's world position whenever rest pose = bind pose, as in every real rig we ship).
  Joints outside every skin use their node's world position.
* **Joints kept.** Only joints that carry weight (the deforming joints) and the nodes on
  the paths between them; their lowest common ancestor becomes the root. Sockets, IK and
  control helpers that carry no weight are dropped, with their (zero) weight columns.
  Joints are numbered in ascending node index. Names are the node names (``node_<i>``
  for unnamed nodes; a repeated name gets ``.<i>`` appended). A skin whose ``extras``
  say ``{"complete_skeleton": true}`` (as :mod:`.gltf_save` writes) declares that every
  one of its joints belongs to the skeleton, weightless leaves included: all its joints
  are then kept, so the course's own files round-trip exactly.
* **Weights.** Summed per (vertex, joint) over all influence sets; a slot of weight 0
  is ignored whatever its joint index (exporters leave anything there), a slot with
  weight must name one of the skin's joints. A row may miss 1 by ``1e-3`` plus half a
  quantization step per influence slot (for normalized integer weights); it is then
  renormalized. Rows further off raise an error naming the vertex.
* **Frame.** glTF is y up; positions are converted to z up with (x, y, z) -> (x, -z, y).

Explained in lesson 00.
"""

from __future__ import annotations

import base64
import binascii
import dataclasses
import functools
import json
import struct
import typing
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pygltflib
import trimesh
from scipy.spatial.transform import Rotation

from ..character import WEIGHT_SUM_TOL, Character, CharacterError
from ..skeleton import Skeleton, SkeletonError
from .accessors import AccessorReader, load_buffers
from .errors import CharacterFileError
from .frame import gltf_to_z_up

_GLB_MAGIC = b"glTF"
_CHUNK_JSON = b"JSON"
_TRIANGLES, _STRIP, _FAN = 4, 5, 6
#: Skin ``extras`` key declaring that all of the skin's joints form the skeleton.
COMPLETE_SKELETON = "complete_skeleton"
#: Quantization step of normalized integer weights, per componentType (0 for float).
_WEIGHT_QUANTUM = {5121: 1 / 255, 5123: 1 / 65535, 5126: 0.0}


@dataclass
class _Part:
    """One skinned primitive, decoded."""

    node: int
    skin: int
    positions: np.ndarray  # (n, 3) bind-space positions
    faces: np.ndarray  # (f, 3) local vertex indices
    influences: list[tuple[np.ndarray, np.ndarray]]  # [(joint slots (n, 4), weights (n, 4))]
    quantum: float  # total quantization slack of a weight row


class _Malformed(ValueError):
    """JSON that pygltflib cannot hold as a glTF 2.x asset; the message says why."""


@functools.cache
def _nested(cls: type) -> dict[str, tuple[bool, type] | None]:
    """For each field of a pygltflib class: ``(is_list, class)`` when it holds pygltflib
    objects (``Node``, ``Attributes`` ...), ``None`` when it holds plain JSON values."""
    hints = typing.get_type_hints(cls)
    out: dict[str, tuple[bool, type] | None] = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if typing.get_origin(hint) is typing.Union:  # Optional[X]
            hint = next(a for a in typing.get_args(hint) if a is not type(None))
        is_list = typing.get_origin(hint) is list
        inner = typing.get_args(hint)[0] if is_list else hint
        held = inner is pygltflib.Attributes or dataclasses.is_dataclass(inner)
        out[f.name] = (is_list, inner) if held else None
    return out


def _decode(cls: type, data):
    """A pygltflib object of class ``cls`` from its JSON object (unknown properties are
    dropped, as pygltflib does; absent ones get pygltflib's defaults)."""
    if not isinstance(data, dict):
        raise _Malformed(f"a glTF {cls.__name__} must be a JSON object, got {data!r:.60}")
    if cls is pygltflib.Attributes:
        return pygltflib.Attributes(**data)
    kwargs = {}
    for key, value in data.items():
        if key not in _nested(cls):
            continue
        held = _nested(cls)[key]
        if held is None or value is None:
            kwargs[key] = value
        elif held[0]:
            if not isinstance(value, list):
                raise _Malformed(f"{cls.__name__}.{key} must be a JSON array, got {value!r:.60}")
            kwargs[key] = [_decode(held[1], v) for v in value]
        else:
            kwargs[key] = _decode(held[1], value)
    return cls(**kwargs)


class _Gltf(pygltflib.GLTF2):
    """pygltflib's ``GLTF2``, with two of its steps replaced.

    * ``from_json`` builds the same pygltflib classes without ``dataclasses_json``, which
      takes 6-15 s on ``KayKit_Knight.glb`` (8839 accessors) where this takes a few ms.
      Plain JSON values are kept as parsed (an integer ``max`` is not made a float). It
      also checks that the JSON is a glTF 2.x asset.
    * ``decode_data_uri`` accepts every base64 data URI: pygltflib 1.16 only knows
      ``data:application/octet-stream;base64,`` and fails on the glTF spec's own
      ``data:application/gltf-buffer;base64,`` (as in ``SimpleSkin.gltf``).
    """

    @classmethod
    def from_json(cls, s: str, **kwargs) -> _Gltf:
        try:
            doc = json.loads(s.rstrip(" \x00"))
        except json.JSONDecodeError as exc:
            raise _Malformed(f"the glTF JSON is not valid JSON ({exc})") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("asset"), dict):
            raise _Malformed("the JSON is not a glTF asset (no 'asset' object)")
        version = str(doc["asset"].get("version", ""))
        if not version.startswith("2."):
            raise _Malformed(f"only glTF 2.x is supported, asset.version is {version!r}")
        return _decode(cls, doc)

    @staticmethod
    def decode_data_uri(uri: str) -> bytes:
        head, _, payload = uri.partition(",")
        if not head.endswith(";base64"):
            raise _Malformed("a data URI that is not base64")
        try:
            return base64.b64decode(payload, validate=True)
        except binascii.Error as exc:
            raise _Malformed(f"invalid base64 data ({exc})") from None


def parse_gltf_file(path: Path) -> pygltflib.GLTF2:
    """Read a ``.glb`` or ``.gltf`` file with pygltflib.

    A GLB's header and chunk table are checked first, since pygltflib reads past a cut
    end without noticing. The GLB BIN chunk is the result's ``binary_blob()``; external
    buffer files are looked up beside ``path``.

    Raises
    ------
    CharacterFileError
        For a truncated or corrupt GLB container, or JSON that is not a glTF 2.x asset.
    """
    data = path.read_bytes()
    try:
        if path.suffix.lower() == ".glb" or data[:4] == _GLB_MAGIC:
            _check_glb(data, path)
            gltf = _Gltf.load_from_bytes(data)
        else:
            gltf = _Gltf.gltf_from_json(data.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise CharacterFileError(path, "not a glTF file: neither GLB nor UTF-8 JSON") from None
    except _Malformed as exc:
        raise CharacterFileError(path, str(exc)) from None
    gltf._path = path.parent  # where pygltflib's get_data_from_buffer_uri finds .bin files
    return gltf


def _check_glb(data: bytes, path: Path) -> None:
    """Check a GLB container's header and chunk lengths (glTF 2.0 §4.4)."""
    if len(data) < 12:
        raise CharacterFileError(path, f"truncated GLB: {len(data)} bytes, the header needs 12")
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != _GLB_MAGIC:
        raise CharacterFileError(path, f"not a GLB file (magic {magic!r}, expected b'glTF')")
    if version != 2:
        raise CharacterFileError(path, f"unsupported GLB version {version} (expected 2)")
    if length > len(data):
        raise CharacterFileError(
            path, f"truncated GLB: the header declares {length} bytes but the file has {len(data)}"
        )
    pos, kinds = 12, []
    while pos < length:
        if pos + 8 > length:
            raise CharacterFileError(path, f"corrupt GLB: chunk header at byte {pos} is cut off")
        size, kind = struct.unpack_from("<I4s", data, pos)
        if pos + 8 + size > length:
            raise CharacterFileError(
                path,
                f"truncated GLB: chunk {len(kinds)} ({kind!r}) needs {size} bytes at byte "
                f"{pos + 8}, the file ends at {length}",
            )
        kinds.append(kind)
        pos += 8 + size
    if not kinds or kinds[0] != _CHUNK_JSON:
        raise CharacterFileError(path, "corrupt GLB: the first chunk is not JSON")


def load_gltf(path: Path) -> Character:
    """Load a skinned glTF character (see the module docstring for what is kept).

    Parameters
    ----------
    path : Path
        A ``.glb`` or ``.gltf`` file.

    Returns
    -------
    Character
        V merged skinned vertices (z up), the kept joints, (V, J) weights.

    Raises
    ------
    CharacterFileError
        Truncated or corrupt file, no skinned mesh, NaN positions, an index out of range,
        weights that do not sum to 1, a node graph that is not a forest, ...
    """
    gltf = parse_gltf_file(path)
    try:
        return _build_character(gltf, path)
    except CharacterFileError:
        raise
    except (TypeError, AttributeError, KeyError, IndexError, ValueError) as exc:
        # wrong JSON types or dangling indices deep in the document
        raise CharacterFileError(
            path, f"malformed glTF JSON ({type(exc).__name__}: {exc})"
        ) from None


def _build_character(gltf: pygltflib.GLTF2, path: Path) -> Character:
    reader = AccessorReader(gltf, load_buffers(gltf, path), path)
    parents = _node_parents(gltf, path)
    depth = _depths(parents)
    world = _world_matrices(gltf, parents, depth)
    parts = _skinned_parts(gltf, reader, path)
    if not parts:
        raise CharacterFileError(
            path, "no skinned mesh: no mesh node has a skin with JOINTS_0/WEIGHTS_0 primitives"
        )
    skins = gltf.skins
    columns = sorted({int(j) for p in parts for j in skins[p.skin].joints})
    col_of = {n: c for c, n in enumerate(columns)}
    weights = _gather_weights(parts, skins, col_of, path)
    deforming = [columns[c] for c in np.flatnonzero(weights.max(axis=0) > 0)]
    skeletal = columns if all(_is_complete(skins[p.skin]) for p in parts) else deforming
    kept = _kept_nodes(skeletal, parents, depth, gltf, path)
    inverse_binds = {s: _inverse_binds(gltf, reader, s, path) for s in {p.skin for p in parts}}
    bind = {
        s: _bind_frame(skins[s], inverse_binds[s], world, depth, set(deforming))
        for s in inverse_binds
    }

    vertices = np.concatenate([_apply(bind[p.skin], p.positions) for p in parts])
    offsets = np.cumsum([0] + [len(p.positions) for p in parts])
    faces = np.concatenate([p.faces + offsets[i] for i, p in enumerate(parts)])
    joints = np.stack([_joint_position(n, skins, inverse_binds, bind, world) for n in kept])
    kept_index = {n: i for i, n in enumerate(kept)}
    root = _lca(skeletal, parents, depth)
    joint_parents = [-1 if n == root else kept_index[int(parents[n])] for n in kept]
    kept_weights = np.zeros((len(vertices), len(kept)))
    for n in kept:
        if n in col_of:
            kept_weights[:, kept_index[n]] = weights[:, col_of[n]]

    names = _unique_names([gltf.nodes[n].name for n in kept], kept)
    family = _family(gltf)
    try:
        skeleton = Skeleton(gltf_to_z_up(joints), joint_parents, names)
        mesh = trimesh.Trimesh(gltf_to_z_up(vertices), faces, process=False)
        return Character(mesh, skeleton, kept_weights, family=family)
    except (SkeletonError, CharacterError) as exc:
        raise CharacterFileError(path, str(exc)) from exc


# ---------------------------------------------------------------------- node graph
def _node_parents(gltf, path: Path) -> np.ndarray:
    """(N,) parent node of every node (-1 for roots); the graph must be a forest."""
    nodes = gltf.nodes or []
    parents = np.full(len(nodes), -1, dtype=np.int64)
    for i, node in enumerate(nodes):
        for c in node.children or []:
            if not 0 <= c < len(nodes):
                raise CharacterFileError(path, f"node {i} has child {c}, which is not a node")
            if c == i:
                raise CharacterFileError(path, f"node {i} ({node.name!r}) is its own child")
            if parents[c] >= 0:
                raise CharacterFileError(
                    path, f"node {c} ({nodes[c].name!r}) has two parents, {parents[c]} and {i}"
                )
            parents[c] = i
    return parents


def _depths(parents: np.ndarray) -> np.ndarray:
    """(N,) depth of every node below its scene root; -1 for a node whose chain of
    parents runs into a cycle instead of a root (reported by :func:`_kept_nodes`)."""
    depth = np.full(len(parents), -1, dtype=np.int64)
    for start in range(len(parents)):
        path, n = [], start
        while n >= 0 and depth[n] < 0 and n not in path:
            path.append(n)
            n = int(parents[n])
        if n >= 0 and depth[n] < 0:  # came back onto the path: a cycle
            continue
        base = -1 if n < 0 else depth[n]
        for k, m in enumerate(reversed(path)):
            depth[m] = base + 1 + k
    return depth


def _world_matrices(gltf, parents: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(N, 4, 4) world transform of every node in the rest pose (NaN for nodes on a cycle)."""
    nodes = gltf.nodes or []
    world = np.full((len(nodes), 4, 4), np.nan)
    for n in np.argsort(depth, kind="stable"):
        if depth[n] < 0:
            continue
        local = _local_matrix(nodes[n])
        p = int(parents[n])
        world[n] = local if p < 0 else world[p] @ local
    return world


def _local_matrix(node) -> np.ndarray:
    if node.matrix is not None and len(node.matrix) == 16:
        return np.asarray(node.matrix, dtype=np.float64).reshape(4, 4).T  # column-major
    m = np.eye(4)
    if node.scale is not None:
        m[:3, :3] = np.diag(np.asarray(node.scale, dtype=np.float64))
    if node.rotation is not None:
        m[:3, :3] = Rotation.from_quat(np.asarray(node.rotation, float)).as_matrix() @ m[:3, :3]
    if node.translation is not None:
        m[:3, 3] = node.translation
    return m


def _lca(nodes: list[int], parents: np.ndarray, depth: np.ndarray) -> int:
    """Lowest common ancestor of ``nodes`` (-1 when they lie in different trees)."""
    chain = _chain(nodes[0], parents)
    common = set(chain)
    for n in nodes[1:]:
        common &= set(_chain(n, parents))
    return max(common, key=lambda m: depth[m]) if common else -1


def _chain(n: int, parents: np.ndarray) -> list[int]:
    out = [n]
    while parents[out[-1]] >= 0:
        out.append(int(parents[out[-1]]))
    return out


def _kept_nodes(deforming, parents, depth, gltf, path: Path) -> list[int]:
    """``deforming`` joints plus the nodes between them, ascending node index."""
    detached = [n for n in deforming if depth[n] < 0]
    if detached:
        n = detached[0]
        raise CharacterFileError(
            path,
            f"cyclic hierarchy: joint node {n} ({gltf.nodes[n].name!r}) never reaches a scene "
            "root because its ancestors form a cycle of node children",
        )
    root = _lca(deforming, parents, depth)
    if root < 0:
        raise CharacterFileError(
            path, "the deforming joints do not share an ancestor: they lie in separate trees"
        )
    kept = {root}
    for d in deforming:
        n = d
        while n != root:
            kept.add(n)
            n = int(parents[n])
    return sorted(kept)


def _is_complete(skin) -> bool:
    extras = skin.extras
    return isinstance(extras, dict) and extras.get(COMPLETE_SKELETON) is True


def _unique_names(raw: list[str | None], kept: list[int]) -> list[str]:
    names = [r if r else f"node_{n}" for r, n in zip(raw, kept, strict=True)]
    counts: dict[str, int] = {}
    for name in names:
        counts[name] = counts.get(name, 0) + 1
    return [
        f"{name}.{n}" if counts[name] > 1 else name for name, n in zip(names, kept, strict=True)
    ]


def _family(gltf) -> str | None:
    extras = gltf.asset.extras
    family = extras.get("family") if isinstance(extras, dict) else None
    return family if isinstance(family, str) else None


# ---------------------------------------------------------------------- geometry
def _skinned_parts(gltf, reader: AccessorReader, path: Path) -> list[_Part]:
    parts = []
    for n, node in enumerate(gltf.nodes or []):
        if node.mesh is None or node.skin is None:
            continue
        if not 0 <= node.skin < len(gltf.skins or []):
            raise CharacterFileError(path, f"node {n} uses skin {node.skin}, which does not exist")
        if not 0 <= node.mesh < len(gltf.meshes or []):
            raise CharacterFileError(path, f"node {n} uses mesh {node.mesh}, which does not exist")
        for k, prim in enumerate(gltf.meshes[node.mesh].primitives):
            part = _read_primitive(
                prim, n, node.skin, reader, path, f"mesh {node.mesh} primitive {k}"
            )
            if part is not None:
                parts.append(part)
    return parts


def _read_primitive(prim, node, skin, reader, path, where) -> _Part | None:
    attrs = prim.attributes
    if getattr(attrs, "JOINTS_0", None) is None or getattr(attrs, "WEIGHTS_0", None) is None:
        return None  # not skinned: a prop riding on the skinned node
    if attrs.POSITION is None:
        raise CharacterFileError(path, f"{where} has no POSITION attribute")
    positions = reader.read(attrs.POSITION)
    if positions.shape[1] != 3:
        raise CharacterFileError(path, f"{where}: POSITION must be VEC3")
    bad = np.flatnonzero(~np.isfinite(positions).all(axis=1))
    if len(bad):
        raise CharacterFileError(
            path, f"{where}: vertex {bad[0]} has a non-finite position {positions[bad[0]].tolist()}"
        )
    faces = _faces(prim, reader, len(positions), path, where)
    influences = []
    quantum = 0.0
    k = 0
    while getattr(attrs, f"JOINTS_{k}", None) is not None:
        w_acc = getattr(attrs, f"WEIGHTS_{k}", None)
        if w_acc is None:
            raise CharacterFileError(path, f"{where} has JOINTS_{k} but no WEIGHTS_{k}")
        slots, w = reader.read(getattr(attrs, f"JOINTS_{k}")), reader.read(w_acc)
        if slots.shape != (len(positions), 4) or w.shape != (len(positions), 4):
            raise CharacterFileError(
                path, f"{where}: JOINTS_{k}/WEIGHTS_{k} must be VEC4 with one row per vertex"
            )
        quantum += 4 * 0.5 * _WEIGHT_QUANTUM.get(reader.accessors[w_acc].componentType, 0.0)
        influences.append((slots, w))
        k += 1
    return _Part(node, skin, positions, faces, influences, quantum)


def _faces(prim, reader, n_vertices, path, where) -> np.ndarray:
    mode = _TRIANGLES if prim.mode is None else prim.mode
    if mode not in (_TRIANGLES, _STRIP, _FAN):
        raise CharacterFileError(path, f"{where} has mode {mode}: only triangles are supported")
    if prim.indices is None:
        idx = np.arange(n_vertices, dtype=np.int64)
    else:
        idx = reader.read(prim.indices)[:, 0]
    if len(idx) and (idx.max() >= n_vertices or idx.min() < 0):
        bad = int(np.flatnonzero((idx >= n_vertices) | (idx < 0))[0])
        raise CharacterFileError(
            path, f"{where}: index {bad} is {idx[bad]}, out of range for {n_vertices} vertices"
        )
    if mode == _TRIANGLES:
        if len(idx) % 3:
            raise CharacterFileError(path, f"{where}: {len(idx)} indices is not a multiple of 3")
        return idx.reshape(-1, 3)
    k = np.arange(max(len(idx) - 2, 0))
    if mode == _STRIP:
        tri = np.stack([idx[k], idx[k + 1 + (k % 2)], idx[k + 2 - (k % 2)]], axis=1)
    else:
        tri = np.stack([np.full_like(k, idx[0]), idx[k + 1], idx[k + 2]], axis=1)
    return tri.reshape(-1, 3)


def _gather_weights(parts, skins, col_of, path: Path) -> np.ndarray:
    """(V, C) weights over the skin-joint nodes; checks ranges, signs and row sums."""
    n_total = sum(len(p.positions) for p in parts)
    weights = np.zeros((n_total, len(col_of)))
    slack = np.zeros(n_total)
    offset = 0
    for p in parts:
        joint_nodes = np.asarray(skins[p.skin].joints, dtype=np.int64)
        cols = np.asarray([col_of[int(j)] for j in joint_nodes], dtype=np.int64)
        n = len(p.positions)
        rows = np.arange(n)[:, None].repeat(4, axis=1)
        for k, (slots, w) in enumerate(p.influences):
            if not np.isfinite(w).all():
                v = int(np.flatnonzero(~np.isfinite(w).all(axis=1))[0])
                raise CharacterFileError(path, f"vertex {offset + v}: WEIGHTS_{k} is not finite")
            if (w < 0).any():
                v = int(np.argwhere(w < 0)[0, 0])
                raise CharacterFileError(
                    path, f"vertex {offset + v}: negative weight {w[v].min():.4g} in WEIGHTS_{k}"
                )
            used = w > 0
            out = used & ((slots < 0) | (slots >= len(joint_nodes)))
            if out.any():
                v, c = np.argwhere(out)[0]
                raise CharacterFileError(
                    path,
                    f"vertex {offset + v}: JOINTS_{k} index {slots[v, c]} is out of range for "
                    f"skin {p.skin} with {len(joint_nodes)} joints",
                )
            np.add.at(weights, (offset + rows[used], cols[slots[used]]), w[used])
        slack[offset : offset + n] = p.quantum
        offset += n
    sums = weights.sum(axis=1)
    off = np.abs(sums - 1.0) > WEIGHT_SUM_TOL + slack
    if off.any():
        v = int(np.flatnonzero(off)[0])
        raise CharacterFileError(
            path,
            f"weights of vertex {v} sum to {sums[v]:.6g}, not 1 ({int(off.sum())} vertices "
            f"off by more than {WEIGHT_SUM_TOL} plus the quantization step)",
        )
    return weights / sums[:, None]


# ---------------------------------------------------------------------- bind frame
def _inverse_binds(gltf, reader, skin_index: int, path: Path) -> np.ndarray:
    skin = gltf.skins[skin_index]
    n = len(skin.joints)
    if skin.inverseBindMatrices is None:
        return np.tile(np.eye(4), (n, 1, 1))
    raw = reader.read(skin.inverseBindMatrices)
    if raw.shape != (n, 16):
        raise CharacterFileError(
            path, f"skin {skin_index}: inverseBindMatrices must be {n} MAT4, got {raw.shape}"
        )
    mats = raw.reshape(n, 4, 4).transpose(0, 2, 1)  # column-major
    if not np.isfinite(mats).all():
        raise CharacterFileError(path, f"skin {skin_index}: inverseBindMatrices are not finite")
    return mats


def _bind_frame(skin, inverse_binds, world, depth, deforming: set[int]) -> np.ndarray:
    """``A = world(r) @ inverseBind(r)`` for the skin's deforming joint r nearest the root."""
    slots = [k for k, j in enumerate(skin.joints) if j in deforming] or list(
        range(len(skin.joints))
    )
    ref = min(slots, key=lambda k: (depth[skin.joints[k]], skin.joints[k]))
    return world[skin.joints[ref]] @ inverse_binds[ref]


def _joint_position(node, skins, inverse_binds, bind, world) -> np.ndarray:
    for s in sorted(inverse_binds):
        if node in skins[s].joints:
            k = list(skins[s].joints).index(node)
            return (bind[s] @ np.linalg.inv(inverse_binds[s][k]))[:3, 3]
    return world[node][:3, 3]


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ matrix[:3, :3].T + matrix[:3, 3]
