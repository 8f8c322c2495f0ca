"""Medial points of a mesh, the medial distance of a skeleton, and the chooser that uses it."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from autoconnect_lite import Skeleton
from autoconnect_lite.pretrain.sample import CHOOSERS, choose_candidate
from autoconnect_lite.scoring.medial import medial_distance, medial_points
from autoconnect_lite.zoo import make_character

RADIUS, HEIGHT = 0.05, 0.8


@pytest.fixture(scope="module")
def tube():
    return trimesh.creation.cylinder(radius=RADIUS, height=HEIGHT, sections=32)


def _column(x: float) -> Skeleton:
    return Skeleton(np.array([[x, 0, -0.4], [x, 0, 0.0], [x, 0, 0.4]]), [-1, 0, 1])


def test_the_medial_points_of_a_tube_lie_on_its_axis(tube):
    points = medial_points(tube, samples=2000, seed=0)
    assert 0 < len(points) <= 2000
    off_axis = np.linalg.norm(points[:, :2], axis=1)
    assert np.median(off_axis) < 0.1 * RADIUS  # the wall's rays meet the opposite wall
    assert np.abs(points[:, 2]).max() <= HEIGHT / 2 + 1e-9
    np.testing.assert_array_equal(points, medial_points(tube, samples=2000, seed=0))


def test_a_bone_down_the_middle_is_closer_than_one_beside_it(tube):
    points = medial_points(tube)
    middle, beside = medial_distance(_column(0.0), points), medial_distance(_column(0.03), points)
    assert middle < 0.2 * beside
    # a skeleton that leaves half of the tube without a bone is farther, though on the axis
    half = Skeleton(np.array([[0, 0, 0.0], [0, 0, 0.4]]), [-1, 0])
    assert medial_distance(half, points) > 3 * middle


def test_a_sheet_has_no_medial_axis_and_bad_points_are_named():
    sheet = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(ValueError, match="encloses no volume"):
        medial_points(sheet, samples=50)
    with pytest.raises(ValueError, match="samples must be"):
        medial_points(sheet, samples=0)
    with pytest.raises(ValueError, match=r"medial points must be \(M, 3\)"):
        medial_distance(_column(0.0), np.zeros((0, 3)))


def test_the_medial_chooser_keeps_the_candidate_down_the_middle(tube):
    assert "medial" in CHOOSERS
    points = medial_points(tube)
    candidates = [_column(0.03), None, _column(0.0), _column(-0.02)]
    # the model is not consulted: the mesh alone judges (no model, no tokens needed)
    chosen, scores = choose_candidate(None, np.zeros((1, 6)), [[]] * 4, candidates, medial=points)
    assert chosen == 2 and scores[1] == -np.inf
    np.testing.assert_allclose(
        -scores[[0, 2, 3]], [medial_distance(c, points) for c in candidates if c]
    )
    with pytest.raises(ValueError, match="not both"):
        choose_candidate(
            None, np.zeros((1, 6)), [[]] * 4, candidates, reference=object(), medial=points
        )


def test_a_zoo_characters_true_skeleton_is_closer_to_its_medial_axis_than_a_shifted_one():
    character = make_character("quadruped", 3)
    points = medial_points(character.mesh)
    truth = character.skeleton
    shifted = truth.with_joints(truth.joints + [0.0, 0.0, 0.05])
    assert medial_distance(truth, points) < medial_distance(shifted, points)
