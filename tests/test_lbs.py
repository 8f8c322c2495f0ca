"""Linear blend skinning per DESIGN §7, random poses and animations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from autoconnect_lite import Skeleton
from autoconnect_lite.lbs import (
    animation,
    linear_blend_skinning,
    posed_joints,
    random_rotations,
    skinning_matrices,
    swing_animation,
)


def identity(n):
    return np.tile(np.eye(3), (n, 1, 1))


def test_rest_pose_is_the_identity(tube_character):
    c = tube_character
    out = linear_blend_skinning(c.vertices, c.skeleton, c.weights, identity(4))
    assert np.allclose(out, c.vertices)
    assert np.allclose(skinning_matrices(c.skeleton, identity(4)), np.eye(4))


def test_rotating_the_root_rotates_everything_rigidly(tube_character):
    c = tube_character
    rot = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    r = identity(4)
    r[0] = rot
    out = linear_blend_skinning(c.vertices, c.skeleton, c.weights, r)
    root = c.skeleton.joints[0]
    assert np.allclose(out, (c.vertices - root) @ rot.T + root)


def test_matches_the_formula_on_a_chain():
    # a 3-joint chain along z; bend the middle joint by 90 degrees about x
    sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2]], [-1, 0, 1])
    r = identity(3)
    r[1] = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    # G_1 = T(p1) R1 ; G_2 = G_1 T(p2 - p1) ; M_j = G_j T(-p_j)
    joints = posed_joints(sk, r)
    assert np.allclose(joints[0], [0, 0, 0]) and np.allclose(joints[1], [0, 0, 1])
    assert np.allclose(joints[2], [0, -1, 1])  # rotated about x by +90: z -> -y
    # a vertex bound half to joint 0, half to joint 1
    x = np.array([[0.0, 0.0, 1.5]])
    w = np.array([[0.5, 0.5, 0.0]])
    out = linear_blend_skinning(x, sk, w, r)
    assert np.allclose(out, 0.5 * x + 0.5 * np.array([[0, -0.5, 1]]))


def test_posed_joints_follow_their_parents(tube_character):
    sk = tube_character.skeleton
    rng = np.random.default_rng(3)
    r = random_rotations(sk.n_joints, rng)
    posed = posed_joints(sk, r)
    # bone lengths are preserved by any pose
    for p, c in sk.bones:
        assert np.isclose(
            np.linalg.norm(posed[c] - posed[p]), np.linalg.norm(sk.joints[c] - sk.joints[p])
        )


def test_random_rotations_are_rotations_within_the_angle():
    r = random_rotations(500, np.random.default_rng(0), max_angle_deg=45)
    assert np.allclose(r @ np.transpose(r, (0, 2, 1)), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(r), 1)
    angles = np.degrees(np.linalg.norm(Rotation.from_matrix(r).as_rotvec(), axis=1))
    assert angles.max() <= 45 + 1e-9 and angles.max() > 40
    again = random_rotations(500, np.random.default_rng(0), max_angle_deg=45)
    assert np.array_equal(r, again)


def test_animation_passes_through_its_keys():
    rng = np.random.default_rng(1)
    keys = [random_rotations(5, rng) for _ in range(3)]
    frames = animation(keys, frames_per_key=4, loop=False)
    assert frames.shape == (9, 5, 3, 3)
    assert np.allclose(frames[0], keys[0]) and np.allclose(frames[4], keys[1])
    assert np.allclose(frames[-1], keys[2])
    looped = animation(keys, frames_per_key=4, loop=True)
    assert looped.shape == (12, 5, 3, 3) and np.allclose(looped[8], keys[2])


def test_swing_animation_moves_and_loops(tube_character):
    frames = swing_animation(tube_character.skeleton, n_frames=16, seed=2)
    assert frames.shape == (16, 4, 3, 3)
    posed = [posed_joints(tube_character.skeleton, f) for f in frames]
    assert not np.allclose(posed[0], posed[4])
    assert np.allclose(frames @ np.transpose(frames, (0, 1, 3, 2)), np.eye(3), atol=1e-9)


def test_bad_shapes_are_named(tube_character):
    c = tube_character
    with pytest.raises(ValueError, match=r"rotations must have shape \(J, 3, 3\)"):
        linear_blend_skinning(c.vertices, c.skeleton, c.weights, identity(3))
    with pytest.raises(ValueError, match="weights must have shape"):
        linear_blend_skinning(c.vertices, c.skeleton, c.weights[:, :2], identity(4))
    bad = identity(4)
    bad[1, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        linear_blend_skinning(c.vertices, c.skeleton, c.weights, bad)
    with pytest.raises(ValueError, match="at least one key pose"):
        animation([])
