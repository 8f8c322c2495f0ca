"""Near contact: where the Euclidean-nearest bone is not the bone that moves a vertex.

Joint ``j``'s handle (DESIGN §7) is the union of its bones, the segments from ``j`` to each
child; a leaf's handle is its own point. A vertex is in **near contact** when the joint
whose handle is nearest to it does not influence it in the ground truth (weight < 0.05):
the torso skin beside an arm that hangs against it, the inner thigh beside the other leg,
body skin under a curled tail or a folded wing. These are the vertices that a
nearest-bone skinning gets wrong, and that the skinning lessons fix.

Explained in lesson 00 and lesson 05.
"""

from __future__ import annotations

import numpy as np

from ..character import INFLUENCE_THRESHOLD, Character
from ..skeleton import handle_distances


def near_contact_mask(character: Character, tolerance: float = 1e-6) -> np.ndarray:
    """Vertices whose Euclidean-nearest handle belongs to a joint that does not move them.

    Parameters
    ----------
    character : Character
        V vertices, J joints, ground-truth weights.
    tolerance : float
        Handles within this distance of the nearest count as nearest too (a vertex beyond
        a limb's tip is equally near the tip joint and the last bone).

    Returns
    -------
    (V,) array of bool
    """
    dist = handle_distances(character.vertices, character.skeleton)
    influences = character.weights >= INFLUENCE_THRESHOLD
    nearest = dist <= dist.min(axis=1, keepdims=True) + tolerance
    return ~(nearest & influences).any(axis=1)


def near_contact_share(character: Character) -> float:
    """Fraction of the vertices in near contact (see :func:`near_contact_mask`)."""
    return float(near_contact_mask(character).mean())


def mass_outside_nearest(character: Character, k: int = 6, tolerance: float = 1e-6) -> np.ndarray:
    """Per vertex, the ground-truth weight held by joints outside its ``k`` nearest handles.

    A skinning method that only looks at the ``k`` Euclidean-nearest handles (DESIGN §7)
    of a vertex cannot give weight to any other joint; this is the weight it must miss.

    Parameters
    ----------
    character : Character
        V vertices, J joints, ground-truth weights (rows summing to 1).
    k : int
        Handles kept per vertex (6, the skinning model's default selection size).
    tolerance : float
        Handles within this distance of the ``k``-th nearest count as among the nearest too
        (ties, e.g. a limb's tip joint and its last bone, never count against a vertex).

    Returns
    -------
    (V,) array of float64
        In ``[0, 1]``; 0 where the ``k`` nearest handles hold all of the vertex's weight.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    dist = handle_distances(character.vertices, character.skeleton)
    n_joints = dist.shape[1]
    if k >= n_joints:
        return np.zeros(len(dist))
    kth = np.partition(dist, k - 1, axis=1)[:, k - 1]
    nearest = dist <= kth[:, None] + tolerance
    inside = (character.weights * nearest).sum(axis=1)
    return np.clip(1.0 - inside, 0.0, 1.0)


def mass_outside_nearest_share(character: Character, k: int = 6) -> float:
    """Share of the ground-truth influence mass outside each vertex's ``k`` nearest handles:
    the mean over vertices of :func:`mass_outside_nearest` (every row of weights sums to 1,
    so this is the missed mass divided by the total)."""
    return float(mass_outside_nearest(character, k).mean())
