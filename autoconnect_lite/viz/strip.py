"""A frame strip: an animation's frames side by side, as a matplotlib figure.

The rendered course (a static page, a PDF) cannot play :func:`~.widgets.pose_player`; a row
of frames shows the motion instead. Each panel is the character posed by linear blend
skinning (:mod:`autoconnect_lite.lbs`), moved by its root motion when given, its vertices
drawn as points seen from the side (the horizontal axis is the character's forward
direction), with the skeleton's bones on top. All panels share one scale and one ground.

Explained in lesson 06.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..character import Character
from ..lbs import MatricesFunction, linear_blend_skinning, posed_joints, skinning_matrices


def frame_strip(
    character: Character,
    rotations: np.ndarray,
    frames,
    *,
    root_positions: np.ndarray | None = None,
    forward=(0.0, -1.0, 0.0),
    title: str | None = None,
    panel_size: float = 1.8,
    max_points: int = 4000,
    matrices: MatricesFunction = skinning_matrices,
):
    """Draw some frames of an animation in a row, seen from the side.

    Parameters
    ----------
    character : Character
        V vertices, J joints, z up.
    rotations : (T, J, 3, 3) array of float
        Local joint rotations per frame.
    frames : sequence of int
        The frames to draw, left to right.
    root_positions : (T, 3) array of float, optional
        The root joint's position per frame (root motion).
    forward : (3,) array_like of float
        The character's forward direction, drawn left to right.
    title : str, optional
    panel_size : float
        Inches per panel.
    max_points : int
        Vertices drawn per panel (an even subsample of larger meshes).
    matrices : callable
        ``matrices(skeleton, rotations) -> (J, 4, 4)``, the skinning matrices that pose
        each frame; :func:`~autoconnect_lite.lbs.skinning_matrices` by default.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sk = character.skeleton
    frames = [int(f) for f in frames]
    if not frames or min(frames) < 0 or max(frames) >= len(rotations):
        raise ValueError(f"frames must lie in 0..{len(rotations) - 1}, got {frames}")
    ahead = np.asarray(forward, dtype=np.float64)
    ahead = ahead / np.linalg.norm(ahead)
    keep = np.linspace(0, character.n_vertices - 1, min(max_points, character.n_vertices))
    keep = keep.astype(int)
    posed = []
    for f in frames:
        shift = 0.0 if root_positions is None else root_positions[f] - sk.joints[sk.root]
        verts = linear_blend_skinning(
            character.vertices, sk, character.weights, rotations[f], matrices
        )
        joints = posed_joints(sk, rotations[f], matrices)
        posed.append((verts[keep] + shift, joints + shift))
    every = np.concatenate([np.concatenate([v, j]) for v, j in posed])
    across, up = every @ ahead, every[:, 2]
    pad = 0.05 * (up.max() - up.min())
    fig, axes = plt.subplots(
        1, len(frames), figsize=(panel_size * len(frames), panel_size * 1.3), squeeze=False
    )
    for ax, f, (verts, joints) in zip(axes[0], frames, posed, strict=True):
        ax.scatter(verts @ ahead, verts[:, 2], s=0.3, c="0.6", linewidths=0)
        for p, c in sk.bones:
            ax.plot(joints[[p, c]] @ ahead, joints[[p, c], 2], c="C3", lw=1)
        ax.axhline(character.vertices[:, 2].min(), c="0.3", lw=0.5)
        ax.set_xlim(across.min() - pad, across.max() + pad)
        ax.set_ylim(up.min() - pad, up.max() + pad)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"frame {f}", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
