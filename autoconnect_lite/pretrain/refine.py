"""Joint placement that respects the surface: the refinement stage after decoding.

RigFormer writes each joint as quantized coordinates from the shape latents; nothing in the
loss says that a joint belongs inside the body, and decoded joints of the course model land
outside the mesh often (``outside_rate`` in ``evaluate-rig``). The snap moves every decoded
joint that lies outside the surface, or within ``near`` of it, to the deepest point inside
the mesh within ``radius`` of where the model put it:

    j' = argmin_{x in B(j, radius)} d(x),

``d`` the signed distance of :class:`~autoconnect_lite.scoring.surface.SurfaceField`
(negative inside), minimized over a grid of candidate positions in the ball (a joint too far
out for the ball to reach inside moves the whole radius towards the surface). A joint that
is already deep inside stays where it is, and the tree is kept; the ground truth of a zoo
character is left (almost) alone. It needs no training and about a tenth of a second per character.

The centring goes further, since the model's error across a bone is larger than along it:
each joint moves, within the plane through it perpendicular to its bone (from its parent;
the root's towards its children), to the deepest point of that cross-section it can reach,

    j' = argmin_{x in D(j, n_j, radius), x reachable} d(x),

``D`` the disc at j with normal n_j. Reachable means on a ray from j along which ``d`` falls
at every step: the walk stops at the limb's centre line, where the depth of a cross-section
peaks, and so never crosses the shallower crease into a deeper body part beside it (a hand
hanging against the torso stays in the arm). This puts a limb's joint on the limb's centre
line and keeps where along the limb the model put it. Each move turns the bones next to it,
so the centring repeats (``iterations``, until no joint moves) before the snap follows; over
all the passes a joint the model put inside the mesh stays within ``radius`` of that place
``j_0`` (|x - j_0| <= radius), since the turning bones would otherwise let it drift along
the body, pass by pass, while one put outside, already off its place, walks in as far as the
passes take it. An artist's (and the zoo's) joints sit near the middle of the
limb, so the truth moves little under it. The root (no bone of its own) and a limb's first
joint (one of several children, the top of a leg or an arm) are left where they are: the
deepest point of the body it leaves is the body's middle, where two legs' roots would meet.

Every refinement ends by keeping level the siblings the model wrote at one height
(:func:`level_siblings`): a joint's children are ordered by height first (DESIGN §2), and
moves of a fraction of a bin would otherwise reorder a spider's legs or a pair of hips, which
changes the ordered tree the tree edit distance reads although no bone changed.

Explained in lesson 02; a stage of ``rig`` and ``evaluate-rig`` (``--refine``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scoring.surface import SurfaceField
from ..skeleton import ORDER_BITS, Skeleton, quantize

#: The refinement stages ``rig`` and ``evaluate-rig`` offer (``--refine``): the model's
#: joints, the snap, the centring across each bone followed by the snap, or the centring
#: then the learned offsets (:mod:`.joint_refiner`) then the snap.
REFINEMENTS = ("none", "snap", "center", "learned")


def _check(name: str, value, ok: bool, wanted: str) -> None:
    """A setting's one-line error: ``name must be a number {wanted}, got value``."""
    if not ok:
        raise ValueError(f"{name} must be a number {wanted}, got {value}")


@dataclass(frozen=True)
class SnapOptions:
    """Settings of :func:`snap_joints` (normalized frame: the longest side of the mesh is 1).

    Attributes
    ----------
    radius : float
        How far a joint may move.
    near : float
        Joints whose signed distance is above ``-near`` (outside, or inside but closer to
        the surface than this) are moved.
    grid : int
        Candidate positions per axis of the cube around the ball (those inside the ball
        are tried).
    """

    radius: float = 0.045
    near: float = 0.01
    grid: int = 9

    def __post_init__(self):
        _check("snap radius", self.radius, np.isfinite(self.radius) and self.radius > 0, "> 0")
        _check("snap near", self.near, np.isfinite(self.near) and self.near >= 0, ">= 0")
        _check("snap grid", self.grid, self.grid >= 2, ">= 2")

    def offsets(self) -> np.ndarray:
        """(G, 3) candidate offsets: the grid points inside the ball of ``radius``."""
        axis = np.linspace(-self.radius, self.radius, self.grid)
        cube = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
        return cube[np.linalg.norm(cube, axis=1) <= self.radius + 1e-12]


def snap_joints(
    skeleton: Skeleton, field: SurfaceField, options: SnapOptions | None = None
) -> tuple[Skeleton, np.ndarray]:
    """Move joints outside or near the surface to the deepest point nearby.

    Parameters
    ----------
    skeleton : Skeleton
        J joints in the field's frame.
    field : SurfaceField
        The character's surface.
    options : SnapOptions, optional

    Returns
    -------
    skeleton : Skeleton
        The same tree with the moved joints' new positions.
    moved : (J,) bool array
        Which joints moved.
    """
    options = options or SnapOptions()
    joints = np.array(skeleton.joints, dtype=np.float64)
    depth = field.signed_distance(joints)
    movable = np.flatnonzero(depth > -options.near)
    moved = np.zeros(len(joints), dtype=bool)
    if len(movable):
        offsets = options.offsets()
        candidates = joints[movable, None, :] + offsets[None]  # (M, G, 3)
        d = field.signed_distance(candidates.reshape(-1, 3)).reshape(len(movable), -1)
        best = d.argmin(axis=1)
        better = d[np.arange(len(movable)), best] < depth[movable]
        joints[movable[better]] = candidates[better, best[better]]
        moved[movable[better]] = True
    return skeleton.with_joints(joints), moved


@dataclass(frozen=True)
class CenterOptions:
    """Settings of :func:`center_joints` (normalized frame: the longest side of the mesh is 1).

    Attributes
    ----------
    radius : float
        How far a joint may move within its cross-section in one pass, and, for a joint the
        model put inside the mesh, from where the model put it over all the passes (a joint
        put outside is already off its place: it may travel on until it is inside).
    rings : int
        Candidate positions on each ray of the disc (evenly spaced out to ``radius``).
    rays : int
        Rays of the disc, at even angles.
    iterations : int
        Passes at most; they stop early when no joint moves.
    """

    radius: float = 0.03
    rings: int = 4
    rays: int = 24
    iterations: int = 10

    def __post_init__(self):
        _check("centre radius", self.radius, np.isfinite(self.radius) and self.radius > 0, "> 0")
        _check("centre rings", self.rings, self.rings >= 1, ">= 1")
        _check("centre rays", self.rays, self.rays >= 3, ">= 3")
        _check("centre iterations", self.iterations, self.iterations >= 1, ">= 1")

    def disc(self) -> np.ndarray:
        """(rays, rings, 2) candidate offsets in the disc's plane, ray by ray from the centre
        (the joint itself, not among them) outwards."""
        angles = np.linspace(0.0, 2.0 * np.pi, self.rays, endpoint=False)
        r = self.radius * np.arange(1, self.rings + 1) / self.rings
        return np.stack([np.cos(angles)[:, None] * r, np.sin(angles)[:, None] * r], axis=-1)


def bone_directions(skeleton: Skeleton) -> np.ndarray:
    """(J, 3) unit direction of each joint's bone: from its parent, the root's towards the
    mean of its children (zero where the joint sits on its parent or has neither)."""
    joints = np.asarray(skeleton.joints, dtype=np.float64)
    out = np.zeros_like(joints)
    for j, parent in enumerate(skeleton.parents):
        if parent >= 0:
            d = joints[j] - joints[parent]
        elif skeleton.children[j]:
            d = joints[list(skeleton.children[j])].mean(axis=0) - joints[j]
        else:
            continue
        norm = np.linalg.norm(d)
        if norm > 1e-9:
            out[j] = d / norm
    return out


def center_joints(
    skeleton: Skeleton, field: SurfaceField, options: CenterOptions | None = None
) -> Skeleton:
    """Move every joint to the deepest point of its cross-section across its bone that it
    reaches by getting deeper, within ``options.radius`` of where the model put it when that
    was inside the mesh.

    Parameters
    ----------
    skeleton : Skeleton
        J joints in the field's frame.
    field : SurfaceField
        The character's surface.
    options : CenterOptions, optional

    Returns
    -------
    Skeleton
        The same tree; in each pass every joint with a bone direction moves within the plane
        through it perpendicular to that direction (never along it) to the reachable
        candidate of least signed distance, itself included; no joint that was inside the
        mesh (signed distance <= 0) in ``skeleton`` ends farther than ``options.radius`` from
        its place there.
    """
    options = options or CenterOptions()
    origin = np.asarray(skeleton.joints, dtype=np.float64)
    bounded = field.signed_distance(origin) <= 0  # (J,) decoded inside: kept near its place
    for _ in range(options.iterations):
        moved = _center_pass(skeleton, field, options, origin, bounded)
        if np.array_equal(moved.joints, skeleton.joints):
            break
        skeleton = moved
    return skeleton


def _center_pass(
    skeleton: Skeleton,
    field: SurfaceField,
    options: CenterOptions,
    origin: np.ndarray,
    bounded: np.ndarray,
) -> Skeleton:
    """One pass of :func:`center_joints`: each joint to the deepest reachable point of its
    disc, which for a ``bounded`` joint ((J,) bool) lies within ``options.radius`` of its
    ``origin`` ((J, 3))."""
    joints = np.array(skeleton.joints, dtype=np.float64)
    normal = bone_directions(skeleton)
    # a limb's first joint (one of several children) stays: the middle of the body it leaves
    # is not its place (two legs' roots would meet there)
    # and the root stays: it has no bone of its own to be centred across
    siblings = np.array([len(skeleton.children[p]) if p >= 0 else 0 for p in skeleton.parents])
    has = np.flatnonzero((np.linalg.norm(normal, axis=1) > 0) & (siblings == 1))
    if len(has) == 0:
        return skeleton
    n = normal[has]
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(n, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(n, u)
    disc = options.disc()  # (A, K, 2): A rays of K candidates, from the centre outwards
    candidates = (
        joints[has, None, None, :]
        + disc[None, ..., :1] * u[:, None, None, :]
        + disc[None, ..., 1:] * v[:, None, None, :]
    )  # (M, A, K, 3)
    here = field.signed_distance(joints[has])  # (M,)
    d = field.signed_distance(candidates.reshape(-1, 3)).reshape(candidates.shape[:3])
    before = np.concatenate(
        [np.broadcast_to(here[:, None, None], d.shape[:2] + (1,)), d[..., :-1]], 2
    )
    # reachable: deeper at every step out along the ray; and, for a joint decoded inside,
    # within the radius of where it was decoded
    reachable = np.cumprod(d < before, axis=2).astype(bool)
    near = (
        np.linalg.norm(candidates - origin[has, None, None, :], axis=-1) <= options.radius + 1e-12
    )
    reachable &= near | ~bounded[has, None, None]
    d = np.where(reachable, d, np.inf).reshape(len(has), -1)
    best = d.argmin(axis=1)
    deeper = d[np.arange(len(has)), best] < here
    joints[has[deeper]] = candidates.reshape(len(has), -1, 3)[deeper, best[deeper]]
    return skeleton.with_joints(joints)


def place_joints(
    skeleton: Skeleton, field: SurfaceField, refine: str, points=None, refiner=None
) -> Skeleton:
    """The moves of one of :data:`REFINEMENTS` against a surface ``field``, before
    :func:`level_siblings` (what the learned refiner is trained to follow and what
    :func:`refine_with_field` levels).

    Parameters
    ----------
    skeleton : Skeleton
    field : SurfaceField
    refine : str
    points : (N, 6) float array, optional
        The shape condition the skeleton was generated from (``"learned"`` reads it).
    refiner : JointRefiner, optional
        For ``"learned"``; the shipped one when not given.
    """
    if refine not in REFINEMENTS:
        raise ValueError(f"refine must be one of {REFINEMENTS}, got {refine!r}")
    if refine == "none":
        return skeleton
    if refine == "learned":
        if points is None:
            raise ValueError("the learned refinement reads the shape's surface points: pass points")
        from .joint_refiner import shipped_refiner

        centred = place_joints(skeleton, field, "center")
        skeleton = (refiner if refiner is not None else shipped_refiner()).refine(centred, points)
    elif refine == "center":
        skeleton = center_joints(skeleton, field)
    return snap_joints(skeleton, field)[0]


def level_siblings(
    written: Skeleton, moved: Skeleton, bits: int = ORDER_BITS, keep: np.ndarray | None = None
) -> Skeleton:
    """Keep level the children that the model wrote at one height.

    Siblings whose written heights fall in one bin of the canonical order (DESIGN §2: a
    joint's children sorted by quantized (z, y, x)) were written level: a left and a right
    hip, a spider's legs around its body. The refinement moves each of them by its own
    fraction of a bin, which reorders them by height and so changes the ordered tree that the
    tree edit distance and the reward read, though no bone changed. Each such group gets the
    mean of its members' moved heights, so it stays one height and keeps the written order
    (by y, then x); the other coordinates, and every other joint, stay where they were moved.

    Parameters
    ----------
    written : Skeleton
        The decoded skeleton (J joints).
    moved : Skeleton
        The same tree after the refinement's moves.
    bits : int
        Bits of the canonical order's quantization.
    keep : (J,) bool array, optional
        Joints that keep their moved height and take no part in their group's mean.

    Returns
    -------
    Skeleton
        ``moved`` with each written-level group of siblings at its mean height.
    """
    if not np.array_equal(written.parents, moved.parents):
        raise ValueError("level_siblings needs the same tree before and after the moves")
    keep = np.zeros(written.n_joints, bool) if keep is None else np.asarray(keep, bool)
    if keep.shape != (written.n_joints,):
        raise ValueError(f"keep must be ({written.n_joints},) bool, got shape {keep.shape}")
    height = quantize(written.joints, bits)[:, 2]
    joints = np.array(moved.joints, dtype=np.float64)
    for children in written.children:
        kids = np.asarray([c for c in children if not keep[c]], dtype=np.int64)
        for level in np.unique(height[kids]):
            group = kids[height[kids] == level]
            if len(group) > 1:
                joints[group, 2] = joints[group, 2].mean()
    return moved.with_joints(joints)


def refine_with_field(
    skeleton: Skeleton, field: SurfaceField, refine: str, points=None, refiner=None
) -> Skeleton:
    """One of :data:`REFINEMENTS` applied to ``skeleton`` against a surface ``field``:
    :func:`place_joints` (the same parameters), then :func:`level_siblings`, where a joint
    that its group's mean height would take out of the mesh keeps its own (``"none"``
    returns the skeleton)."""
    moved = place_joints(skeleton, field, refine, points, refiner)
    if refine == "none":
        return moved
    leveled = level_siblings(skeleton, moved)
    # a joint that its group's mean height would take out of the mesh keeps its own height
    taken_out = field.outside(leveled.joints) & ~field.outside(moved.joints)
    return level_siblings(skeleton, moved, keep=taken_out) if taken_out.any() else leveled


def refine_skeleton(
    skeleton: Skeleton, mesh, refine: str = "snap", points=None, refiner=None
) -> Skeleton:
    """The refinement stage of ``rig``: ``"none"`` returns the skeleton, ``"snap"``
    :func:`snap_joints`, ``"center"`` :func:`center_joints` then the snap and ``"learned"``
    the centring, the refiner's offsets (from ``points``, the shape condition) and the snap,
    against the mesh's :class:`SurfaceField` (seeded, so repeatable)."""
    if refine not in REFINEMENTS:
        raise ValueError(f"refine must be one of {REFINEMENTS}, got {refine!r}")
    if refine == "none":
        return skeleton
    return refine_with_field(skeleton, SurfaceField.from_mesh(mesh), refine, points, refiner)
