"""A motion clip of one rigged character played by another, through their bone maps.

The source clip (:class:`~autoconnect_lite.io.gltf_animation.Clip`) says how each source
joint turns relative to its bind pose, in world axes; the bone maps
(:mod:`.naming`) say which source joint is which target joint. The transfer (DESIGN §10):

* **Facing.** The source's forward is turned onto the target's (a rotation ``Y`` about the
  vertical), so a clip made facing -y plays on a character facing +x.
* **Rotations, in each bone's rest frame.** A target joint mapped to a source joint turns,
  relative to its own rest pose, by the source joint's turn: world rotation
  ``A_j = Y D_j Y^T`` (``D_j`` the source joint's rotation relative to its bind pose). An
  unmapped joint keeps its rest relative to its parent (``A_j = A_parent``), and so does a
  mapped one whose source bone the clip leaves unmapped. The local rotations of linear
  blend skinning (DESIGN §7) follow: ``R_j = A_parent^T A_j``, ``R_root = A_root``.
* **Root motion.** The source hips' displacement from their bind position, turned by ``Y``
  and scaled by the ratio of hip heights (hips above the lowest vertex: the legs' length),
  moves the target's root: a short character takes short steps.

Explained in lesson 06.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..character import Character
from ..io.gltf_animation import Clip
from ..lbs import posed_joints
from .naming import BoneMap


class RetargetError(ValueError):
    """The clip cannot be played by the character (maps of different kinds, no hips)."""


@dataclass(frozen=True)
class Retargeted:
    """A clip as the target character plays it.

    Attributes
    ----------
    rotations : (T, J, 3, 3) array of float
        Local joint rotations per frame (the ``rotations`` of :mod:`autoconnect_lite.lbs`).
    root_positions : (T, 3) array of float
        The root joint's position per frame.
    fps : float
        Frames per second.
    bones : tuple of str
        The bones whose rotations were transferred.
    """

    rotations: np.ndarray
    root_positions: np.ndarray
    fps: float
    bones: tuple[str, ...]

    @property
    def n_frames(self) -> int:
        return len(self.rotations)

    def posed_joints(self, character: Character, frame: int) -> np.ndarray:
        """(J, 3) the character's joints at ``frame``."""
        sk = character.skeleton
        shift = self.root_positions[frame] - sk.joints[sk.root]
        return posed_joints(sk, self.rotations[frame]) + shift


def retarget(
    target: Character,
    target_map: BoneMap,
    source: Character,
    source_map: BoneMap,
    clip: Clip,
) -> Retargeted:
    """Transfer ``clip`` (of ``source``) onto ``target`` (the module docstring says how).

    Parameters
    ----------
    target, source : Character
        z up; ``clip`` has one column per joint of ``source``.
    target_map, source_map : BoneMap
        Bone maps of the two skeletons, of the same kind.
    clip : Clip
        T frames.

    Returns
    -------
    Retargeted

    Raises
    ------
    RetargetError
        Maps of different kinds, or no bone in common.
    """
    if target_map.kind != source_map.kind:
        raise RetargetError(
            f"the character has a {target_map.kind} map and the clip's rig a "
            f"{source_map.kind} map: a clip plays only on a character of its own kind"
        )
    if clip.rotations.shape[1] != source.skeleton.n_joints:
        raise RetargetError(
            f"the clip moves {clip.rotations.shape[1]} joints, its rig has "
            f"{source.skeleton.n_joints}"
        )
    shared = [b for b in target_map.bones if b in source_map.bones]
    if "hips" not in shared:
        raise RetargetError("the character and the clip's rig share no hips")
    yaw = _yaw(source_map.forward, target_map.forward)
    sk = target.skeleton
    n_frames = clip.n_frames
    by_joint = {target_map.bones[b]: source_map.bones[b] for b in shared}
    world = np.empty((n_frames, sk.n_joints, 3, 3))
    local = np.empty_like(world)
    for j in sk.bfs_order:
        p = int(sk.parents[j])
        if j in by_joint:
            world[:, j] = yaw @ clip.rotations[:, by_joint[j]] @ yaw.T
        else:
            world[:, j] = world[:, p] if p >= 0 else np.eye(3)
        local[:, j] = world[:, j] if p < 0 else np.swapaxes(world[:, p], 1, 2) @ world[:, j]
    src_hips = source_map.bones["hips"]
    scale = _hip_height(target, target_map) / _hip_height(source, source_map)
    moved = clip.positions[:, src_hips] - source.skeleton.joints[src_hips]
    root = sk.joints[sk.root] + scale * moved @ yaw.T
    return Retargeted(local, root, clip.fps, tuple(shared))


def _yaw(source_forward: np.ndarray, target_forward: np.ndarray) -> np.ndarray:
    """(3, 3) the rotation about z taking one horizontal direction onto another."""
    a = np.arctan2(target_forward[1], target_forward[0]) - np.arctan2(
        source_forward[1], source_forward[0]
    )
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _hip_height(character: Character, bone_map: BoneMap) -> float:
    hips = character.skeleton.joints[bone_map.bones["hips"], 2]
    height = float(hips - character.vertices[:, 2].min())
    if height <= 0:
        raise RetargetError("the hips are not above the character's lowest vertex")
    return height
