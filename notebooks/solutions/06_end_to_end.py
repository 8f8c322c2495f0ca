"""Solutions of lesson 06's exercises (06_end_to_end.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_lbs_vertex solutions/06_end_to_end.py``.
"""

import numpy as np


def my_to_input_frame(points, vertices):
    """Invert x' = s (x - c): x = x' / s + c, c the centre of the vertices' box, s = 1 / its
    longest side."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    center, scale = (lo + hi) / 2, 1.0 / (hi - lo).max()
    return points / scale + center


def my_lbs_vertex(x, w, matrices):
    """x' = sum_j w_j M_j x, in homogeneous coordinates."""
    blended = np.einsum("j,jab->ab", w, matrices)  # (4, 4): the weighted sum of the M_j
    return blended[:3, :3] @ x + blended[:3, 3]
