"""The flat skeleton drawing of lessons 03 and 04: what it draws is the skeleton projected
on the chosen plane, and the plane it picks is the one the joints spread wider in."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from autoconnect_lite import Skeleton, viz

#: A 'Y' wider along y than along x: a trunk forking into two arms.
Y_SKELETON = Skeleton(
    [[0.0, 0, 0], [0, 0, 0.2], [0.05, -0.3, 0.4], [-0.05, 0.3, 0.4]],
    [-1, 0, 1, 1],
    ["hips", "chest", "arm_l", "arm_r"],
)


@pytest.mark.parametrize("plane", [(0, 2), (1, 2), (0, 1)])
def test_bones_and_joints_are_the_projection_on_the_plane(plane):
    fig, ax = plt.subplots()
    try:
        viz.draw_skeleton_flat(ax, Y_SKELETON, "tab:blue", label="gt", plane=plane)
        drawn = sorted(tuple(map(tuple, line.get_xydata())) for line in ax.lines)
        expected = sorted(
            tuple(map(tuple, Y_SKELETON.joints[[a, b]][:, list(plane)]))
            for a, b in Y_SKELETON.bones
        )
        assert np.allclose(drawn, expected)
        (dots,) = ax.collections
        assert np.allclose(dots.get_offsets(), Y_SKELETON.joints[:, list(plane)])
        assert dots.get_label() == "gt" and ax.get_aspect() == 1.0
    finally:
        plt.close(fig)


def test_side_plane_shows_the_wider_spread():
    assert viz.side_plane(Y_SKELETON) == (1, 2)
    turned = Y_SKELETON.with_joints(Y_SKELETON.joints[:, [1, 0, 2]])
    assert viz.side_plane(turned) == (0, 2)


def test_bad_input_is_named():
    fig, ax = plt.subplots()
    try:
        with pytest.raises(ValueError, match="plane must be two different axes"):
            viz.draw_skeleton_flat(ax, Y_SKELETON, "k", plane=(2, 2))
        with pytest.raises(TypeError, match="Skeleton"):
            viz.draw_skeleton_flat(ax, Y_SKELETON.joints, "k")
        with pytest.raises(TypeError, match="Skeleton"):
            viz.side_plane(Y_SKELETON.joints)
    finally:
        plt.close(fig)
