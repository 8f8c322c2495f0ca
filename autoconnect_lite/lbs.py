"""Linear blend skinning: posing and animating a character (DESIGN §7).

A pose gives every joint ``j`` a rotation ``R_j`` about its own rest position ``p_j``.
World transforms compose from the root to the leaves,

    G_root = T(p_root) R_root,        G_j = G_parent(j) T(p_j - p_parent(j)) R_j,

the skinning matrix of joint ``j`` is ``M_j = G_j T(-p_j)`` (the identity in the rest pose),
and a vertex moves to the weight-blended ``x' = sum_j W_vj M_j x``.

Posing takes the function that computes the ``M_j`` as an argument (``matrices=``, by
default :func:`skinning_matrices`), so that lesson 00 can pose its character with the
student's own.

Explained in lessons 00 and 05.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from .skeleton import Skeleton


def _check_rotations(rotations: np.ndarray, n_joints: int) -> np.ndarray:
    r = np.asarray(rotations, dtype=np.float64)
    if r.shape != (n_joints, 3, 3):
        raise ValueError(f"rotations must have shape (J, 3, 3) = ({n_joints}, 3, 3), got {r.shape}")
    if not np.isfinite(r).all():
        raise ValueError("rotations contain NaN or inf")
    return r


def skinning_matrices(skeleton: Skeleton, rotations: np.ndarray) -> np.ndarray:
    """Per-joint skinning matrices ``M_j = G_j T(-p_j)`` for a pose.

    Parameters
    ----------
    skeleton : Skeleton
        J joints in their rest positions.
    rotations : (J, 3, 3) array of float
        Local rotation of every joint about its own rest position.

    Returns
    -------
    (J, 4, 4) array of float64
        Homogeneous matrices mapping rest-pose points to posed points.
    """
    r = _check_rotations(rotations, skeleton.n_joints)
    p = skeleton.joints
    world = np.empty((skeleton.n_joints, 4, 4))
    for j in skeleton.bfs_order:  # parents before children
        local = np.eye(4)
        local[:3, :3] = r[j]
        parent = skeleton.parents[j]
        if parent < 0:
            local[:3, 3] = p[j]
            world[j] = local
        else:
            local[:3, 3] = p[j] - p[parent]
            world[j] = world[parent] @ local
    to_rest = np.tile(np.eye(4), (skeleton.n_joints, 1, 1))
    to_rest[:, :3, 3] = -p
    return world @ to_rest


#: ``matrices(skeleton, rotations) -> (J, 4, 4)``: the skinning matrices of a pose.
MatricesFunction = Callable[[Skeleton, np.ndarray], np.ndarray]


def pose_matrices(
    skeleton: Skeleton, rotations: np.ndarray, matrices: MatricesFunction = skinning_matrices
) -> np.ndarray:
    """The skinning matrices of a pose, computed by ``matrices`` and checked.

    Parameters
    ----------
    skeleton : Skeleton
        J joints in their rest positions.
    rotations : (J, 3, 3) array of float
        Local rotation of every joint about its own rest position.
    matrices : callable
        ``matrices(skeleton, rotations) -> (J, 4, 4)``; :func:`skinning_matrices` by default
        (lesson 00 passes the student's).

    Returns
    -------
    (J, 4, 4) array of float64

    Raises
    ------
    ValueError
        When ``matrices`` returns another shape, or NaN or inf.
    """
    r = _check_rotations(rotations, skeleton.n_joints)
    m = np.asarray(matrices(skeleton, r), dtype=np.float64)
    name = getattr(matrices, "__name__", "matrices")
    if m.shape != (skeleton.n_joints, 4, 4):
        raise ValueError(
            f"{name} returned shape {m.shape}, expected (J, 4, 4) = ({skeleton.n_joints}, 4, 4)"
        )
    if not np.isfinite(m).all():
        raise ValueError(f"{name} returned NaN or inf")
    return m


def posed_joints(
    skeleton: Skeleton, rotations: np.ndarray, matrices: MatricesFunction = skinning_matrices
) -> np.ndarray:
    """(J, 3) joint positions in the pose (each joint moves with its own matrix, computed
    by ``matrices``: see :func:`pose_matrices`)."""
    m = pose_matrices(skeleton, rotations, matrices)
    return np.einsum("jab,jb->ja", m[:, :3, :3], skeleton.joints) + m[:, :3, 3]


def linear_blend_skinning(
    vertices: np.ndarray,
    skeleton: Skeleton,
    weights: np.ndarray,
    rotations: np.ndarray,
    matrices: MatricesFunction = skinning_matrices,
) -> np.ndarray:
    """Pose a mesh by linear blend skinning (DESIGN §7).

    Parameters
    ----------
    vertices : (V, 3) array of float
        Rest-pose vertices.
    skeleton : Skeleton
        J joints in the rest pose.
    weights : (V, J) array of float
        Skinning weights, rows summing to 1.
    rotations : (J, 3, 3) array of float
        Local rotation of every joint about its own rest position.
    matrices : callable
        ``matrices(skeleton, rotations) -> (J, 4, 4)``, the ``M_j``;
        :func:`skinning_matrices` by default (see :func:`pose_matrices`).

    Returns
    -------
    (V, 3) array of float64
        Posed vertices ``x' = sum_j W_vj M_j x``.
    """
    x = np.asarray(vertices, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {x.shape}")
    if w.shape != (len(x), skeleton.n_joints):
        raise ValueError(
            f"weights must have shape (V, J) = ({len(x)}, {skeleton.n_joints}), got {w.shape}"
        )
    m = pose_matrices(skeleton, rotations, matrices)
    blended = np.einsum("vj,jab->vab", w, m[:, :3, :])  # (V, 3, 4)
    return np.einsum("vab,vb->va", blended[:, :, :3], x) + blended[:, :, 3]


def random_rotations(
    n_joints: int, rng: np.random.Generator, max_angle_deg: float = 45.0
) -> np.ndarray:
    """Random pose: each joint turns about a uniformly random axis by an angle drawn
    uniformly from ``[-max_angle, max_angle]`` (the pose of DESIGN §7's avg dist).

    Parameters
    ----------
    n_joints : int
    rng : numpy.random.Generator
    max_angle_deg : float

    Returns
    -------
    (J, 3, 3) array of float64
    """
    axes = rng.normal(size=(n_joints, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.deg2rad(rng.uniform(-max_angle_deg, max_angle_deg, size=n_joints))
    return Rotation.from_rotvec(axes * angles[:, None]).as_matrix()


def animation(
    key_poses: list[np.ndarray], frames_per_key: int = 12, loop: bool = True
) -> np.ndarray:
    """A sequence of poses that moves smoothly through key poses (per-joint slerp).

    Parameters
    ----------
    key_poses : list of (J, 3, 3) arrays
        At least one key pose; the rest pose is ``identity`` for every joint.
    frames_per_key : int
        Frames between consecutive keys.
    loop : bool
        When true the animation returns from the last key to the first.

    Returns
    -------
    (T, J, 3, 3) array of float64
        ``T = frames_per_key * (K if loop else K - 1) + (0 if loop else 1)`` frames.
    """
    keys = [np.asarray(k, dtype=np.float64) for k in key_poses]
    if not keys:
        raise ValueError("an animation needs at least one key pose")
    n_joints = keys[0].shape[0]
    for k in keys:
        _check_rotations(k, n_joints)
    if loop:
        keys = keys + [keys[0]]
    if len(keys) == 1:
        return keys[0][None].copy()
    times = np.arange(len(keys), dtype=np.float64)
    steps = frames_per_key * (len(keys) - 1)
    t = (
        np.linspace(0, len(keys) - 1, steps, endpoint=False)
        if loop
        else np.linspace(0, len(keys) - 1, steps + 1)
    )
    out = np.empty((len(t), n_joints, 3, 3))
    for j in range(n_joints):
        rots = Rotation.from_matrix(np.stack([k[j] for k in keys]))
        out[:, j] = Slerp(times, rots)(t).as_matrix()
    return out


def swing_animation(
    skeleton: Skeleton, amplitude_deg: float = 30.0, n_frames: int = 24, seed: int = 0
) -> np.ndarray:
    """A simple looping animation: every joint swings back and forth about a random axis.

    Parameters
    ----------
    skeleton : Skeleton
    amplitude_deg : float
        Peak angle of each joint's swing.
    n_frames : int
        Frames in one loop.
    seed : int
        Seed of the swing axes and phases.

    Returns
    -------
    (n_frames, J, 3, 3) array of float64
    """
    rng = np.random.default_rng(seed)
    n = skeleton.n_joints
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    phases = rng.uniform(0, 2 * np.pi, size=n)
    t = np.arange(n_frames) / n_frames * 2 * np.pi
    angles = np.deg2rad(amplitude_deg) * np.sin(t[:, None] + phases[None, :])  # (T, J)
    rotvec = angles[:, :, None] * axes[None, :, :]
    return Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix().reshape(n_frames, n, 3, 3)
