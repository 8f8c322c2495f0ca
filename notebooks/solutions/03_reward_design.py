"""Solutions of lesson 03's exercises (03_reward_design.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_reward solutions/03_reward_design.py``.
"""

import numpy as np

from autoconnect_lite import metrics


def my_cd_j2b(pred, gt):
    """1/2 [one_way(J_P, S_G) + one_way(J_G, S_P)], S the bone samples."""

    def one_way(a, b):  # mean distance from each point of a to its nearest point of b
        return np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2).min(axis=1).mean()

    return 0.5 * (
        one_way(pred.joints, metrics.bone_samples(gt))
        + one_way(gt.joints, metrics.bone_samples(pred))
    )


def my_reward(pred, gt):
    """R_CD + R_TED + R_HJS (DESIGN §5); 0 for a prediction that failed to decode."""
    if pred is None:
        return 0.0
    r_cd = sum(
        max(1 - cd / 0.10, 0.0)
        for cd in (metrics.cd_j2j(pred, gt), metrics.cd_j2b(pred, gt), metrics.cd_b2b(pred, gt))
    )
    ted = metrics.tree_edit_distance(pred, gt)
    r_ted = max(0.0, 1 - ted / (pred.n_joints + gt.n_joints))
    return r_cd + r_ted + metrics.hierarchical_jaccard(pred, gt)


def my_preference_pairs(rewards, threshold=3.0, margin=0.5):
    """(better, worse) for every i < j unless both are below threshold or |r_i - r_j| <= margin."""
    pairs = []
    for i in range(len(rewards)):
        for j in range(i + 1, len(rewards)):
            if rewards[i] < threshold and rewards[j] < threshold:
                continue
            if abs(rewards[i] - rewards[j]) <= margin:
                continue
            pairs.append((i, j) if rewards[i] > rewards[j] else (j, i))
    return pairs
