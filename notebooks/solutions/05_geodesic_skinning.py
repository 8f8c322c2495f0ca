"""Solutions of lesson 05's exercises (05_geodesic_skinning.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_segment_distance solutions/05_geodesic_skinning.py``.
"""

import numpy as np


def my_segment_distance(x, a, b):
    """Distance from each point of x (N, 3) to the segment [a, b]."""
    ab = b - a
    length2 = ab @ ab
    t = np.clip((x - a) @ ab / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(x))
    return np.linalg.norm(x - (a + t[:, None] * ab), axis=1)


def my_select_joints(prob, k):
    """The k most probable joints of every vertex (all of them when fewer), most probable first."""
    return np.argsort(-prob, axis=1, kind="stable")[:, :k]


def my_influence_scores(pred, gt):
    """(precision, recall, avg L1) of predicted weights against the ground truth (DESIGN §7)."""
    p, g = pred >= 0.05, gt >= 0.05
    hits = (p & g).sum()
    precision = hits / p.sum() if p.any() else 1.0
    recall = hits / g.sum() if g.any() else 1.0
    avg_l1 = np.abs(pred - gt).sum(axis=1).mean()
    return precision, recall, avg_l1
