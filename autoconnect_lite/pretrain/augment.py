"""The paper's data augmentations (§4 "Data augmentation"), applied to one training example.

With the settings of :class:`~autoconnect_lite.model.config.Augmentation` (part of a
RigFormer config), :func:`augment` applies, in this order:

1. bone perturbation: one random non-root, non-leaf joint rotates its subtree about itself
   by an angle from N(0, 25 deg) about a random axis, posing the points by linear blend
   skinning with the character's own weights (DESIGN §7) so mesh and skeleton stay bound;
2. random axial rotation about the z (up) axis;
3. non-uniform scaling along each axis (normals follow by the inverse transpose);
4. random translation in ``[-0.3, 0.3]^3``;

and re-normalizes: the bounding box of the points is centred and the longest side scaled to 1
(DESIGN §1), the translation is then added and the result shrunk about the origin until it
fits ``[-0.5, 0.5]^3`` again, so an augmented shape is an off-centre, smaller one that still
quantizes without clipping. With every augmentation off, an example is exactly the
normalized character.

Explained in lesson 02.
"""

from __future__ import annotations

import numpy as np

from ..lbs import skinning_matrices
from ..model.config import Augmentation
from ..skeleton import Skeleton


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def augment(
    points,
    normals,
    skeleton: Skeleton,
    influence_idx,
    influence_val,
    aug: Augmentation,
    rng: np.random.Generator,
):
    """Apply :class:`Augmentation` consistently to a point cloud and its skeleton.

    Parameters
    ----------
    points, normals : (N, 3) arrays
    skeleton : Skeleton
    influence_idx : (N, K) int array and influence_val : (N, K) float array
        Skinning weights at the points (used by the bone perturbation).
    aug : Augmentation
    rng : numpy Generator

    Returns
    -------
    points : (N, 3), normals : (N, 3) unit, skeleton : Skeleton
        Re-normalized as the module docstring says; the inputs themselves when every
        augmentation is off.
    """
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    if not aug.enabled:
        return p, n, skeleton
    joints = skeleton.joints.copy()
    if aug.bone_sigma_deg > 0:
        movable = [
            j for j in range(skeleton.n_joints) if skeleton.children[j] and j != skeleton.root
        ]
        if movable:
            j = int(rng.choice(movable))
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            rot = np.tile(np.eye(3), (skeleton.n_joints, 1, 1))
            rot[j] = _axis_angle(axis, np.deg2rad(rng.normal(0.0, aug.bone_sigma_deg)))
            m = skinning_matrices(skeleton, rot)  # (J, 4, 4)
            blend = np.einsum("nk,nkab->nab", influence_val, m[influence_idx])  # (N, 4, 4)
            p = np.einsum("nab,nb->na", blend[:, :3, :3], p) + blend[:, :3, 3]
            n = np.einsum("nab,nb->na", blend[:, :3, :3], n)
            joints = np.einsum("jab,jb->ja", m[:, :3, :3], joints) + m[:, :3, 3]
    linear = np.eye(3)
    if aug.rotate_z_deg > 0:
        a = np.deg2rad(rng.uniform(-aug.rotate_z_deg, aug.rotate_z_deg))
        linear = _axis_angle(np.array([0.0, 0.0, 1.0]), a) @ linear
    if aug.scale > 0:
        linear = np.diag(rng.uniform(1 - aug.scale, 1 + aug.scale, size=3)) @ linear
    p, joints = p @ linear.T, joints @ linear.T
    n = n @ np.linalg.inv(linear)  # normals transform by the inverse transpose
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    # re-normalization (DESIGN §1 on the points), then translation and a fit into the cube
    lo, hi = p.min(axis=0), p.max(axis=0)
    center, extent = (lo + hi) / 2, float((hi - lo).max())
    p, joints = (p - center) / extent, (joints - center) / extent
    if aug.translate > 0:
        t = rng.uniform(-aug.translate, aug.translate, size=3)
        p, joints = p + t, joints + t
        shrink = 0.5 / max(float(np.abs(p).max()), 0.5)
        p, joints = p * shrink, joints * shrink
    return p, n, skeleton.with_joints(joints)
