"""The colours every drawing of the course shares: levels, the root, prediction vs truth.

The 3D viewers and the 2D tree drawing take their colours from here, so a joint has the same
colour in both.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps

#: Colormap of skeleton levels (level 0 = the root's level at the dark end).
LEVEL_CMAP = "viridis"
#: Colormap of a weight map (0 = white, 1 = dark red).
WEIGHT_CMAP = "Reds"
#: The root joint is drawn larger, in this colour.
ROOT_COLOR = (0.85, 0.1, 0.1)
#: Mesh colour when the mesh is not a weight map.
MESH_COLOR = (0.93, 0.82, 0.70)
#: Overlays: the prediction and the ground truth.
PRED_COLOR = (0.95, 0.50, 0.05)
GT_COLOR = (0.10, 0.45, 0.85)
#: Joint picked in a weight map.
PICKED_COLOR = (1.0, 0.85, 0.0)
#: Background of every 3D view.
BACKGROUND = (1.0, 1.0, 1.0)


def level_colors(levels: np.ndarray, n_levels: int | None = None) -> np.ndarray:
    """RGB colour of every joint from its level.

    Parameters
    ----------
    levels : (J,) array of int
        Level of each joint (``Skeleton.levels``).
    n_levels : int, optional
        Number of levels the colour scale spans; ``max(levels) + 1`` when omitted.

    Returns
    -------
    (J, 3) array of float in [0, 1]
    """
    levels = np.asarray(levels, dtype=np.float64)
    n = int(levels.max()) + 1 if n_levels is None else int(n_levels)
    # stop at 0.9 of viridis: its last yellow is hard to see on white
    t = levels / max(n - 1, 1) * 0.9
    return np.asarray(colormaps[LEVEL_CMAP](t))[:, :3]


def to_uint8(rgb) -> np.ndarray:
    """Float RGB in [0, 1] (..., 3) -> uint8 RGB (..., 3)."""
    return np.clip(np.round(np.asarray(rgb, dtype=np.float64) * 255), 0, 255).astype(np.uint8)
