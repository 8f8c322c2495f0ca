"""A skeleton drawn flat (matplotlib): bones as lines and joints as dots, projected on a plane.

The quick 2D view of the course's comparisons: a prediction drawn over its ground truth on
the same axes, z up. :func:`side_plane` picks the projection that shows a character best.

Explained in lesson 03; reused in lesson 04.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..skeleton import Skeleton


def side_plane(skeleton: Skeleton) -> tuple[int, int]:
    """The axes to project on: z up, and x or y across, whichever the joints spread wider.

    Parameters
    ----------
    skeleton : Skeleton
        J joints.

    Returns
    -------
    (int, int)
        ``(0, 2)`` (the front view, x to the right) or ``(1, 2)`` (the side view).
    """
    if not isinstance(skeleton, Skeleton):
        raise TypeError(f"expected an autoconnect_lite.Skeleton, got {type(skeleton).__name__}")
    spread = np.ptp(skeleton.joints, axis=0)
    return (0, 2) if spread[0] >= spread[1] else (1, 2)


def draw_skeleton_flat(
    ax,
    skeleton: Skeleton,
    color,
    label: str | None = None,
    lw: float = 2.0,
    size: float = 18,
    plane: Sequence[int] = (0, 2),
):
    """Draw a skeleton's bones and joints on a matplotlib axes, projected on ``plane``.

    The axes get an equal aspect ratio and no ticks, so several skeletons drawn on it
    compare by position.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    skeleton : Skeleton
        J joints, (J, 3) positions.
    color : matplotlib colour
    label : str, optional
        The legend entry of the joints.
    lw : float
        Bone line width.
    size : float
        Joint marker size (points squared).
    plane : (int, int)
        The two coordinates drawn across and up: ``(0, 2)`` is the front view (x to the
        right, z up), :func:`side_plane` picks one.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    if not isinstance(skeleton, Skeleton):
        raise TypeError(f"expected an autoconnect_lite.Skeleton, got {type(skeleton).__name__}")
    axes = [int(a) for a in plane]
    if len(axes) != 2 or not all(0 <= a <= 2 for a in axes) or axes[0] == axes[1]:
        raise ValueError(f"plane must be two different axes among 0, 1, 2, got {tuple(plane)}")
    for a, b in skeleton.bones:
        ax.plot(*skeleton.joints[[a, b]][:, axes].T, color=color, lw=lw, alpha=0.75)
    ax.scatter(*skeleton.joints[:, axes].T, s=size, color=color, label=label, zorder=3)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return ax
