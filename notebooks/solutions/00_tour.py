"""Solutions of lesson 00's exercises (00_tour.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_levels solutions/00_tour.py``.
"""

import numpy as np


def my_levels(parents):
    """Level of every joint: the number of steps from it up to the root."""
    parents = np.asarray(parents)
    levels = np.zeros(len(parents), dtype=int)
    for j in range(len(parents)):
        k = j
        while parents[k] >= 0:  # walk up to the root, counting the steps
            k = parents[k]
            levels[j] += 1
    return levels


def my_skinning_matrices(skeleton, rotations):
    """M_j = G_j T(-p_j), with G_root = T(p_root) R_root and G_j = G_parent T(p_j - p_parent) R_j."""
    p = skeleton.joints
    world = np.zeros((skeleton.n_joints, 4, 4))
    for j in skeleton.bfs_order:  # parents before children
        local = np.eye(4)
        local[:3, :3] = rotations[j]
        parent = skeleton.parents[j]
        if parent < 0:
            local[:3, 3] = p[j]
            world[j] = local
        else:
            local[:3, 3] = p[j] - p[parent]
            world[j] = world[parent] @ local
    to_rest = np.tile(np.eye(4), (skeleton.n_joints, 1, 1))
    to_rest[:, :3, 3] = -p
    return world @ to_rest
