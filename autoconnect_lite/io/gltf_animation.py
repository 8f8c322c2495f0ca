"""Reading an animation clip of a rigged glTF file: how its joints move, frame by frame.

A glTF animation drives nodes' translation, rotation and scale with samplers (key times
and values, ``LINEAR``, ``STEP`` or ``CUBICSPLINE``). :func:`load_clip` samples one
animation at a fixed frame rate from its first key to its last, composes the nodes' local
transforms into world transforms, and gives, for every joint of the character
:func:`~.gltf_load.load_gltf` reads from the same file (same joints, same order):

* ``rotations`` (T, J, 3, 3): the joint's rotation relative to its bind pose, in world
  axes: ``rot(world_t(j)) @ rot(bind(j))^-1``, so that a vertex bound to joint ``j``
  alone turns by it. Scale is removed (the nearest rotation, by SVD).
* ``positions`` (T, J, 3): the joint's world position.

The bind pose of a skin joint is ``A @ inverseBind(j)^-1`` with ``A`` the skin's bind
frame as the loader uses it (its joint nearest the root); other joints use their node's
rest transform. Everything is converted to the course's z-up frame (DESIGN §1). Morph
target weights are not read.

Explained in lesson 06.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from ..character import Character
from .accessors import AccessorReader, load_buffers
from .errors import CharacterFileError
from .frame import GLTF_TO_Z_UP
from .gltf_load import _depths, _inverse_binds, _node_parents, load_gltf, parse_gltf_file

#: Frames per second :func:`load_clip` samples at unless told.
CLIP_FPS = 30.0
_PATHS = ("translation", "rotation", "scale")


@dataclass(frozen=True)
class Clip:
    """One animation of a rigged file, sampled at a fixed rate (z up).

    Attributes
    ----------
    name : str
        The animation's name (``animation_<i>`` when the file gives none).
    fps : float
        Frames per second.
    rotations : (T, J, 3, 3) array of float
        Each joint's world rotation relative to its bind pose.
    positions : (T, J, 3) array of float
        Each joint's world position.
    """

    name: str
    fps: float
    rotations: np.ndarray
    positions: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.rotations)

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
        return (self.n_frames - 1) / self.fps


def animation_names(path) -> list[str]:
    """The names of a glTF file's animations, in file order (``animation_<i>`` if unnamed)."""
    gltf = parse_gltf_file(Path(path))
    return _names(gltf)


def _names(gltf) -> list[str]:
    return [a.name or f"animation_{i}" for i, a in enumerate(gltf.animations or [])]


def load_clip(path, animation: str | None = None, fps: float = CLIP_FPS) -> tuple[Character, Clip]:
    """A rigged character and one of its animations, sampled at ``fps``.

    Parameters
    ----------
    path : str or Path
        A skinned ``.glb``/``.gltf`` with at least one animation.
    animation : str, optional
        The animation's name; the file's first animation by default.
    fps : float
        Frames per second to sample at.

    Returns
    -------
    character : Character
        As :func:`~.gltf_load.load_gltf` reads it (J joints, bind pose).
    clip : Clip
        T frames, ``T = round(duration * fps) + 1``.

    Raises
    ------
    CharacterFileError
        No animation, an unknown animation name (the message lists the file's), a
        sampler that is malformed.
    """
    path = Path(path)
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    character = load_gltf(path)
    gltf = parse_gltf_file(path)
    names = _names(gltf)
    if not names:
        raise CharacterFileError(path, "has no animation to take a clip from")
    if animation is None:
        index = 0
    elif animation in names:
        index = names.index(animation)
    else:
        raise CharacterFileError(
            path, f"has no animation {animation!r}; its animations are: {', '.join(names)}"
        )
    reader = AccessorReader(gltf, load_buffers(gltf, path), path)
    try:
        clip = _sample(gltf, reader, index, names[index], character, fps, path)
    except (TypeError, AttributeError, KeyError, IndexError, ValueError) as exc:
        if isinstance(exc, CharacterFileError):
            raise
        raise CharacterFileError(
            path, f"malformed animation {names[index]!r} ({type(exc).__name__}: {exc})"
        ) from None
    return character, clip


def _sample(gltf, reader, index, name, character, fps, path) -> Clip:
    nodes = gltf.nodes
    parents = _node_parents(gltf, path)
    depth = _depths(parents)
    channels = _channels(gltf, reader, index, path)
    keys = np.concatenate([t for t, _, _ in channels.values()])
    start, stop = float(keys.min()), float(keys.max())
    times = start + np.arange(round((stop - start) * fps) + 1) / fps
    n_frames = len(times)
    local = np.empty((len(nodes), n_frames, 4, 4))
    for n, node in enumerate(nodes):
        t, r, s = _rest_trs(node)
        t = np.tile(t, (n_frames, 1))
        r = np.tile(r, (n_frames, 1))
        s = np.tile(s, (n_frames, 1))
        parts = {"translation": t, "rotation": r, "scale": s}
        for p in _PATHS:
            if (n, p) in channels:
                parts[p] = _evaluate(*channels[(n, p)], times, p)
        local[n] = _compose(parts["translation"], parts["rotation"], parts["scale"])
    world = np.full_like(local, np.nan)
    rest = np.full((len(nodes), 4, 4), np.nan)
    for n in np.argsort(depth, kind="stable"):
        if depth[n] < 0:
            continue
        p = int(parents[n])
        r = _compose(*[x[None] for x in _rest_trs(nodes[n])])[0]
        world[n] = local[n] if p < 0 else world[p] @ local[n]
        rest[n] = r if p < 0 else rest[p] @ r
    joint_nodes = [_node_of(name_, gltf) for name_ in character.skeleton.names]
    bind = _bind_matrices(gltf, reader, joint_nodes, rest, depth, path)
    moving = world[joint_nodes].transpose(1, 0, 2, 3)  # (T, J, 4, 4)
    delta = _nearest_rotation(moving[..., :3, :3] @ np.linalg.inv(bind[:, :3, :3]))
    to_z = GLTF_TO_Z_UP
    return Clip(
        name=name,
        fps=float(fps),
        rotations=to_z @ delta @ to_z.T,
        positions=moving[..., :3, 3] @ to_z.T,
    )


def _channels(gltf, reader, index, path) -> dict[tuple[int, str], tuple]:
    animation = gltf.animations[index]
    out = {}
    for channel in animation.channels:
        target = channel.target
        if target.node is None or target.path not in _PATHS:
            continue  # morph target weights, or an extension's target
        sampler = animation.samplers[channel.sampler]
        times = reader.read(sampler.input).reshape(-1)
        values = reader.read(sampler.output)
        mode = sampler.interpolation or "LINEAR"
        per_key = 3 if mode == "CUBICSPLINE" else 1
        if len(values) != per_key * len(times) or len(times) == 0:
            raise CharacterFileError(
                path,
                f"animation {index}: a sampler has {len(times)} key times and {len(values)} values",
            )
        if mode not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise CharacterFileError(path, f"animation {index}: unknown interpolation {mode!r}")
        out[(int(target.node), target.path)] = (times, values, mode)
    if not out:
        raise CharacterFileError(path, f"animation {index} moves no node")
    return out


def _evaluate(times, values, mode, at, kind) -> np.ndarray:
    """(len(at), n) values of one sampler, clamped outside its key times."""
    if len(times) == 1:
        v = values[1] if mode == "CUBICSPLINE" else values[0]
        return np.tile(v, (len(at), 1))
    clamped = np.clip(at, times[0], times[-1])
    k = np.clip(np.searchsorted(times, clamped, side="right") - 1, 0, len(times) - 2)
    span = times[k + 1] - times[k]
    u = np.where(span > 0, (clamped - times[k]) / np.where(span > 0, span, 1), 0.0)[:, None]
    if mode == "STEP":
        return np.where(u >= 1, values[k + 1], values[k])
    if mode == "CUBICSPLINE":
        v = values.reshape(len(times), 3, -1)
        p0, m0 = v[k, 1], v[k, 2] * span[:, None]
        p1, m1 = v[k + 1, 1], v[k + 1, 0] * span[:, None]
        u2, u3 = u**2, u**3
        out = (
            (2 * u3 - 3 * u2 + 1) * p0
            + (u3 - 2 * u2 + u) * m0
            + (-2 * u3 + 3 * u2) * p1
            + (u3 - u2) * m1
        )
        if kind == "rotation":
            out /= np.linalg.norm(out, axis=1, keepdims=True)
        return out
    if kind == "rotation":
        q = values / np.linalg.norm(values, axis=1, keepdims=True)
        return Slerp(times, Rotation.from_quat(q))(clamped).as_quat()
    return values[k] + u * (values[k + 1] - values[k])


def _rest_trs(node) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A node's rest (translation, quaternion xyzw, scale)."""
    if node.matrix is not None and len(node.matrix) == 16:
        m = np.asarray(node.matrix, dtype=np.float64).reshape(4, 4).T
        scale = np.linalg.norm(m[:3, :3], axis=0)
        rot = Rotation.from_matrix(_nearest_rotation(m[:3, :3] / scale)).as_quat()
        return m[:3, 3], rot, scale
    t = np.asarray(node.translation if node.translation is not None else [0, 0, 0], float)
    r = np.asarray(node.rotation if node.rotation is not None else [0, 0, 0, 1], float)
    s = np.asarray(node.scale if node.scale is not None else [1, 1, 1], float)
    return t, r, s


def _compose(t, r, s) -> np.ndarray:
    """(T, 4, 4) ``T @ R @ S`` from (T, 3), (T, 4) xyzw and (T, 3)."""
    m = np.tile(np.eye(4), (len(t), 1, 1))
    m[:, :3, :3] = Rotation.from_quat(r).as_matrix() * s[:, None, :]
    m[:, :3, 3] = t
    return m


def _nearest_rotation(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) the rotation nearest each matrix (its polar factor)."""
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    u[..., :, -1] *= d[..., None]
    return u @ vt


def _node_of(name: str, gltf) -> int:
    """The node a loaded joint's name came from (the loader's naming rule)."""
    nodes = gltf.nodes
    match = re.fullmatch(r"(.*)\.(\d+)", name)
    if match and int(match[2]) < len(nodes) and (nodes[int(match[2])].name or "") == match[1]:
        return int(match[2])
    match = re.fullmatch(r"node_(\d+)", name)
    if match and int(match[1]) < len(nodes) and not nodes[int(match[1])].name:
        return int(match[1])
    in_skins = {j for skin in gltf.skins or [] for j in skin.joints}
    named = [i for i, n in enumerate(nodes) if n.name == name]
    return min(named, key=lambda i: (i not in in_skins, i))


def _bind_matrices(gltf, reader, joint_nodes, rest, depth, path) -> np.ndarray:
    """(J, 4, 4) each joint's bind transform in the scene."""
    bind = rest[joint_nodes].copy()
    for s, skin in enumerate(gltf.skins or []):
        inverse = _inverse_binds(gltf, reader, s, path)
        ref = min(range(len(skin.joints)), key=lambda k: (depth[skin.joints[k]], skin.joints[k]))
        frame = rest[skin.joints[ref]] @ inverse[ref]
        for k, node in enumerate(skin.joints):
            if node in joint_nodes:
                bind[joint_nodes.index(node)] = frame @ np.linalg.inv(inverse[k])
    return bind
