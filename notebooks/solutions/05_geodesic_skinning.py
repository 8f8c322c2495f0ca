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


def my_top_k_binding_error(prob, weights, k):
    """Share of the influences (weight >= 0.05) outside each vertex's k most probable joints."""
    selected = np.argsort(-prob, axis=1)[:, :k]
    chosen = np.zeros(prob.shape, dtype=bool)
    np.put_along_axis(chosen, selected, True, axis=1)
    influences = weights >= 0.05
    if not influences.any():
        return 0.0
    return (influences & ~chosen).sum() / influences.sum()


def my_influence_scores(pred, gt):
    """(precision, recall, avg L1) of predicted weights against the ground truth (DESIGN §7)."""
    p, g = pred >= 0.05, gt >= 0.05
    hits = (p & g).sum()
    precision = hits / p.sum() if p.any() else 1.0
    recall = hits / g.sum() if g.any() else 1.0
    avg_l1 = np.abs(pred - gt).sum(axis=1).mean()
    return precision, recall, avg_l1
