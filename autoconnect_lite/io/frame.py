"""The glTF (y up) <-> canonical (z up) change of axes (DESIGN §1).

glTF is right-handed with +y up; the course works z up. Loading maps
``(x, y, z) -> (x, -z, y)`` and saving maps back with ``(x, y, z) -> (x, z, -y)``; both are
rotations (determinant +1), so handedness and triangle winding are preserved.
"""

from __future__ import annotations

import numpy as np

#: Rotation taking glTF (y-up) coordinates to the canonical z-up frame: (x, y, z) -> (x, -z, y).
GLTF_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
#: Its inverse, used when saving: (x, y, z) -> (x, z, -y).
Z_UP_TO_GLTF = GLTF_TO_Z_UP.T.copy()


def gltf_to_z_up(points: np.ndarray) -> np.ndarray:
    """(..., 3) glTF-frame points -> (..., 3) canonical z-up points."""
    return np.asarray(points, dtype=np.float64) @ GLTF_TO_Z_UP.T


def z_up_to_gltf(points: np.ndarray) -> np.ndarray:
    """(..., 3) canonical z-up points -> (..., 3) glTF-frame (y-up) points."""
    return np.asarray(points, dtype=np.float64) @ Z_UP_TO_GLTF.T


def rotations_to_gltf(rotations: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations expressed in the z-up frame -> the same rotations in glTF axes."""
    r = np.asarray(rotations, dtype=np.float64)
    return Z_UP_TO_GLTF @ r @ GLTF_TO_Z_UP
