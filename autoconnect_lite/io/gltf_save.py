"""Saving a character as a skinned glTF 2.0 file (``.glb`` binary or ``.gltf`` text).

The file holds (DESIGN §1, §8):

* node 0, the mesh node (identity transform), with mesh 0 and skin 0;
* nodes ``1 … J``, one per joint in joint order, named after the joints, with
  translation-only local transforms (the rest pose is the bind pose): the root at its
  position, every other joint at ``p_j - p_parent``;
* skin 0: joints ``[1 … J]``, ``skeleton`` = the root's node, inverse bind matrices
  ``T(-p_j)`` (so ``world(j) @ inverseBind(j)`` is the identity for every joint), and
  ``extras = {"complete_skeleton": true}``, telling :mod:`.gltf_load` to keep every joint
  (also weightless leaves) instead of only the deforming ones;
* one triangle primitive: ``POSITION`` (with the min/max the spec requires), ``NORMAL``
  (optional), ``JOINTS_0``/``WEIGHTS_0`` and, when a vertex has more than 4 influences,
  ``JOINTS_1``/``WEIGHTS_1`` … (UNSIGNED_BYTE joints up to 256 joints, else
  UNSIGNED_SHORT; FLOAT weights; a vertex's influences sorted by decreasing weight, unused
  slots joint 0 weight 0);
* optionally one animation: a LINEAR rotation sampler per joint (quaternions), whose
  rotations are the local joint rotations of DESIGN §7 (lbs), since a joint node's local
  transform ``T(p_j - p_parent) R_j`` is exactly the LBS composition; with root positions
  (root motion) also a LINEAR translation sampler on the root joint's node;
* ``asset.generator = "autoconnect-lite"``, and ``asset.extras.family`` when set.

Positions are converted from z up to glTF's y up with (x, y, z) -> (x, z, -y). The
document is built as pygltflib objects and pygltflib writes the container (the GLB
chunks, or the JSON with the buffer as a data URI); what is packed by hand is the binary
buffer of accessors (:class:`_Binary`). The output is byte-deterministic: the same
character gives the same bytes (no timestamps, pygltflib's fixed key order, shortest
float repr).

Explained in lesson 00.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib
from scipy.spatial.transform import Rotation

from ..character import Character
from .frame import rotations_to_gltf, z_up_to_gltf
from .gltf_load import COMPLETE_SKELETON

GENERATOR = "autoconnect-lite"
_FLOAT, _UBYTE, _USHORT, _UINT = 5126, 5121, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_INFLUENCES_PER_SET = 4


class _Binary:
    """Accumulates the binary buffer, its buffer views and accessors (4-byte aligned)."""

    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[pygltflib.BufferView] = []
        self.accessors: list[pygltflib.Accessor] = []

    def add(self, array: np.ndarray, ctype: int, kind: str, target=None, bounds=False) -> int:
        """Append ``array`` (count, n) or (count,) as one accessor; returns its index."""
        data = np.ascontiguousarray(array)
        raw = data.tobytes()
        pad = (-self.size) % 4
        if pad:
            self.chunks.append(b"\x00" * pad)
            self.size += pad
        self.views.append(
            pygltflib.BufferView(buffer=0, byteOffset=self.size, byteLength=len(raw), target=target)
        )
        self.chunks.append(raw)
        self.size += len(raw)
        accessor = pygltflib.Accessor(
            bufferView=len(self.views) - 1,
            componentType=ctype,
            count=int(data.shape[0]),
            type=kind,
        )
        if bounds:
            flat = data.reshape(data.shape[0], -1)
            accessor.min = [_num(x) for x in flat.min(axis=0)]
            accessor.max = [_num(x) for x in flat.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def blob(self) -> bytes:
        data = b"".join(self.chunks)
        return data + b"\x00" * ((-len(data)) % 4)


def _num(x) -> float | int:
    """A JSON number equal to the stored value (float32 values are exact in float64)."""
    return int(x) if np.issubdtype(type(x), np.integer) else float(x)


def gltf_document(
    character: Character,
    *,
    animation: np.ndarray | None = None,
    fps: float = 24.0,
    normals: bool = True,
    root_positions: np.ndarray | None = None,
) -> pygltflib.GLTF2:
    """The glTF asset of a skinned character, as pygltflib objects.

    Parameters
    ----------
    character : Character
        V vertices, J joints, (V, J) weights, z up.
    animation : (T, J, 3, 3) array of float, optional
        Local joint rotations per frame (the ``rotations`` of :mod:`autoconnect_lite.lbs`).
    fps : float
        Frames per second of ``animation``; frame ``t`` is at time ``t / fps``.
    normals : bool
        Whether to store vertex normals.
    root_positions : (T, 3) array of float, optional
        With ``animation``: the root joint's position per frame (z up), as a translation
        channel of its node.

    Returns
    -------
    pygltflib.GLTF2
        Its single buffer has no ``uri``: its bytes are the asset's ``binary_blob()``, as
        for a loaded ``.glb``.
    """
    sk = character.skeleton
    n_joints = sk.n_joints
    binary = _Binary()
    positions = z_up_to_gltf(character.vertices).astype(np.float32)
    attributes = {"POSITION": binary.add(positions, _FLOAT, "VEC3", _ARRAY_BUFFER, bounds=True)}
    if normals:
        attributes["NORMAL"] = binary.add(_unit_normals(character), _FLOAT, "VEC3", _ARRAY_BUFFER)
    if n_joints > 65536:
        raise ValueError(f"glTF JOINTS_n hold at most 65536 joints, this skeleton has {n_joints}")
    joint_type, joint_dtype = (_UBYTE, np.uint8) if n_joints <= 256 else (_USHORT, np.uint16)
    slots, weights = _influence_sets(character.weights)
    for k in range(slots.shape[1] // _INFLUENCES_PER_SET):
        cols = slice(_INFLUENCES_PER_SET * k, _INFLUENCES_PER_SET * (k + 1))
        attributes[f"JOINTS_{k}"] = binary.add(
            slots[:, cols].astype(joint_dtype), joint_type, "VEC4", _ARRAY_BUFFER
        )
        attributes[f"WEIGHTS_{k}"] = binary.add(weights[:, cols], _FLOAT, "VEC4", _ARRAY_BUFFER)
    faces = np.asarray(character.mesh.faces).reshape(-1)
    index_type, index_dtype = (
        (_USHORT, np.uint16) if character.n_vertices <= 65535 else (_UINT, np.uint32)
    )
    indices = binary.add(faces.astype(index_dtype), index_type, "SCALAR", _ELEMENT_ARRAY_BUFFER)

    joints = z_up_to_gltf(sk.joints)
    inverse_binds = np.tile(np.eye(4), (n_joints, 1, 1))
    inverse_binds[:, :3, 3] = -joints
    ibm = binary.add(
        inverse_binds.transpose(0, 2, 1).reshape(n_joints, 16).astype(np.float32), _FLOAT, "MAT4"
    )
    nodes = [pygltflib.Node(name="skinned_mesh", mesh=0, skin=0)]
    for j in range(n_joints):
        p = int(sk.parents[j])
        local = joints[j] - (joints[p] if p >= 0 else 0.0)
        nodes.append(
            pygltflib.Node(
                name=sk.names[j],
                translation=[_num(x) for x in local],
                children=[1 + int(c) for c in sorted(sk.children[j])],
            )
        )
    asset = pygltflib.Asset(version="2.0", generator=GENERATOR)
    if character.family is not None:
        asset.extras = {"family": character.family}
    gltf = pygltflib.GLTF2(
        asset=asset,
        scene=0,
        scenes=[pygltflib.Scene(nodes=[0, 1 + sk.root])],
        nodes=nodes,
        meshes=[
            pygltflib.Mesh(
                name="skinned_mesh",
                primitives=[
                    pygltflib.Primitive(
                        attributes=pygltflib.Attributes(**attributes), indices=indices, mode=4
                    )
                ],
            )
        ],
        skins=[
            pygltflib.Skin(
                name="skeleton",
                inverseBindMatrices=ibm,
                skeleton=1 + sk.root,
                joints=list(range(1, n_joints + 1)),
                extras={COMPLETE_SKELETON: True},
            )
        ],
    )
    if root_positions is not None and animation is None:
        raise ValueError("root_positions need an animation")
    if animation is not None:
        root = None if root_positions is None else (1 + sk.root, root_positions)
        gltf.animations = [_animation(animation, n_joints, fps, binary, root)]
    gltf.accessors = binary.accessors
    gltf.bufferViews = binary.views
    blob = binary.blob()
    gltf.buffers = [pygltflib.Buffer(byteLength=len(blob))]
    gltf.set_binary_blob(blob)
    return gltf


def save_gltf(
    character: Character,
    path: Path,
    *,
    animation: np.ndarray | None = None,
    fps: float = 24.0,
    normals: bool = True,
    root_positions: np.ndarray | None = None,
) -> None:
    """Write ``character`` to ``path`` with pygltflib (``.glb``: binary container;
    ``.gltf``: JSON with the buffer embedded as a base64 data URI). See
    :func:`gltf_document` for the parameters."""
    gltf = gltf_document(
        character, animation=animation, fps=fps, normals=normals, root_positions=root_positions
    )
    if path.suffix.lower() == ".glb":
        gltf.save_binary(path)
    else:
        gltf.convert_buffers(pygltflib.BufferFormat.DATAURI)
        gltf.save_json(path)


def _influence_sets(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, 4k) joint slots and float32 weights: each vertex's nonzero weights sorted by
    decreasing weight (ties by joint index), zero-padded to a multiple of 4 slots."""
    n_used = max(int((weights > 0).sum(axis=1).max()), 1)
    width = _INFLUENCES_PER_SET * -(-n_used // _INFLUENCES_PER_SET)
    order = np.argsort(-weights, axis=1, kind="stable")[:, :width]
    if order.shape[1] < width:
        pad = np.zeros((len(weights), width - order.shape[1]), dtype=order.dtype)
        order = np.concatenate([order, pad], axis=1)
    w = np.take_along_axis(weights, order, axis=1).astype(np.float32)
    w[:, weights.shape[1] :] = 0.0
    used = w > 0
    return np.where(used, order, 0), np.where(used, w, np.float32(0.0))


def _unit_normals(character: Character) -> np.ndarray:
    """(V, 3) float32 unit vertex normals in glTF axes; +y where a normal is undefined."""
    n = z_up_to_gltf(np.asarray(character.mesh.vertex_normals, dtype=np.float64))
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 1e-12, n / np.maximum(length, 1e-12), [0.0, 1.0, 0.0])
    return n.astype(np.float32)


def _animation(
    animation, n_joints: int, fps: float, binary: _Binary, root=None
) -> pygltflib.Animation:
    rot = np.asarray(animation, dtype=np.float64)
    if rot.ndim != 4 or rot.shape[1:] != (n_joints, 3, 3) or len(rot) == 0:
        raise ValueError(
            f"animation must have shape (T, J, 3, 3) = (T, {n_joints}, 3, 3) with T >= 1, "
            f"got {rot.shape}"
        )
    if not np.isfinite(rot).all():
        raise ValueError("animation rotations contain NaN or inf")
    gram = np.einsum("tjab,tjac->tjbc", rot, rot)
    if not np.allclose(gram, np.eye(3), atol=1e-5) or (np.linalg.det(rot) < 0).any():
        raise ValueError("animation must hold rotation matrices (orthonormal, determinant +1)")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    t = np.arange(len(rot), dtype=np.float64) / float(fps)
    times = binary.add(t.astype(np.float32), _FLOAT, "SCALAR", bounds=True)
    quats = Rotation.from_matrix(rotations_to_gltf(rot).reshape(-1, 3, 3)).as_quat()
    quats = quats.reshape(len(rot), n_joints, 4)  # (x, y, z, w), glTF's order
    quats[0] *= np.where(quats[0, :, 3:] < 0, -1.0, 1.0)
    for f in range(1, len(quats)):  # shortest path between consecutive keys
        flip = (quats[f] * quats[f - 1]).sum(axis=1, keepdims=True) < 0
        quats[f] *= np.where(flip, -1.0, 1.0)
    samplers, channels = [], []
    for j in range(n_joints):
        out = binary.add(quats[:, j].astype(np.float32), _FLOAT, "VEC4")
        samplers.append(pygltflib.AnimationSampler(input=times, interpolation="LINEAR", output=out))
        channels.append(
            pygltflib.AnimationChannel(
                sampler=j, target=pygltflib.AnimationChannelTarget(node=1 + j, path="rotation")
            )
        )
    if root is not None:
        node, positions = root
        positions = np.asarray(positions, dtype=np.float64)
        if positions.shape != (len(rot), 3) or not np.isfinite(positions).all():
            raise ValueError(
                f"root_positions must be finite with shape (T, 3) = ({len(rot)}, 3), "
                f"got {positions.shape}"
            )
        out = binary.add(z_up_to_gltf(positions).astype(np.float32), _FLOAT, "VEC3")
        samplers.append(pygltflib.AnimationSampler(input=times, interpolation="LINEAR", output=out))
        channels.append(
            pygltflib.AnimationChannel(
                sampler=len(samplers) - 1,
                target=pygltflib.AnimationChannelTarget(node=node, path="translation"),
            )
        )
    return pygltflib.Animation(name="animation", channels=channels, samplers=samplers)
