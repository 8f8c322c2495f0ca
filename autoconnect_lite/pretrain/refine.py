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

Explained in lesson 02; a stage of ``rig`` and ``evaluate-rig`` (``--refine``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scoring.surface import SurfaceField
from ..skeleton import Skeleton

#: The refinement stages ``rig`` and ``evaluate-rig`` offer (``--refine``).
REFINEMENTS = ("none", "snap")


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
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"snap radius must be a positive number, got {self.radius}")
        if not (np.isfinite(self.near) and self.near >= 0):
            raise ValueError(f"snap near must be a number >= 0, got {self.near}")
        if self.grid < 2:
            raise ValueError(f"snap grid must be >= 2, got {self.grid}")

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


def refine_skeleton(
    skeleton: Skeleton, mesh, refine: str = "snap", options: SnapOptions | None = None
) -> Skeleton:
    """The refinement stage of ``rig``: ``"none"`` returns the skeleton, ``"snap"``
    :func:`snap_joints` against the mesh's :class:`SurfaceField` (seeded, so repeatable)."""
    if refine not in REFINEMENTS:
        raise ValueError(f"refine must be one of {REFINEMENTS}, got {refine!r}")
    if refine == "none":
        return skeleton
    return snap_joints(skeleton, SurfaceField.from_mesh(mesh), options)[0]
