"""The surface field (inside/outside from surface samples) and the snap refinement."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from autoconnect_lite import Skeleton
from autoconnect_lite.pretrain.refine import (
    CenterOptions,
    SnapOptions,
    _center_pass,
    bone_directions,
    center_joints,
    level_siblings,
    place_joints,
    refine_skeleton,
    refine_with_field,
    snap_joints,
)
from autoconnect_lite.scoring.metrics import cd_j2j, tree_edit_distance
from autoconnect_lite.scoring.surface import SurfaceField, closed_pieces, outside_rate
from autoconnect_lite.skeleton import dequantize, quantize
from autoconnect_lite.zoo import FAMILIES, make_character


@pytest.fixture(scope="module")
def sphere_field():
    return SurfaceField.from_mesh(trimesh.creation.icosphere(subdivisions=4, radius=0.3))


def test_the_signed_distance_of_a_sphere(sphere_field):
    x = np.array([[0.0, 0, 0], [0.1, 0, 0], [0, 0.5, 0], [0, 0, -0.4]])
    d = sphere_field.signed_distance(x)
    np.testing.assert_allclose(d, [-0.3, -0.2, 0.2, 0.1], atol=0.01)
    assert sphere_field.outside(x).tolist() == [False, False, True, True]
    assert outside_rate(x, sphere_field) == 0.5


def test_an_open_mesh_still_has_an_inside():
    # a cylinder without its caps: the inside is still the side its normals point away from
    tube = trimesh.creation.cylinder(radius=0.1, height=0.8, sections=32)
    keep = np.abs(tube.face_normals[:, 2]) < 0.5
    open_tube = trimesh.Trimesh(tube.vertices, tube.faces[keep], process=False)
    assert not open_tube.is_watertight
    field = SurfaceField.from_mesh(open_tube)
    assert field.outside(np.array([[0.0, 0, 0.2], [0.2, 0, 0.0]])).tolist() == [False, True]


def test_bad_queries_and_samples_are_named(sphere_field):
    with pytest.raises(ValueError, match="finite"):
        sphere_field.signed_distance(np.array([[np.nan, 0, 0]]))
    with pytest.raises(ValueError, match=r"\(Q, 3\)"):
        sphere_field.signed_distance(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="normals"):
        SurfaceField(np.zeros((4, 3)), np.zeros((3, 3)))


def _box(extents, centre=(0.0, 0.0, 0.0)):
    return trimesh.creation.box(extents=extents).apply_translation(centre)


def test_inside_a_torso_near_a_plate_pushed_into_it_is_inside():
    # a plate pushed halfway into a torso: just behind the plate's inner face the nearest
    # samples are the plate's, whose vote says "outside"; the union of the two solids does not
    torso, plate = _box((0.4, 0.2, 0.6)), _box((0.3, 0.06, 0.3), (0.0, -0.1, 0.0))
    mesh = trimesh.util.concatenate([torso, plate])
    behind = np.array([[0.0, -0.06, 0.0], [0.05, -0.055, 0.05]])  # in the torso, off the plate
    away = np.array([[0.0, -0.3, 0.0], [0.35, 0.0, 0.0]])  # outside both
    one_surface = SurfaceField.from_mesh(mesh, solids=False)
    assert one_surface.outside(behind).all()
    field = SurfaceField.from_mesh(mesh)
    assert not field.outside(behind).any()
    assert field.outside(away).all()
    np.testing.assert_allclose(field.signed_distance(behind), [-0.04, -0.045], atol=0.01)


def test_an_open_piece_does_not_claim_the_space_behind_it():
    # an open dome over a ball: a point just outside the ball is behind the dome's faces and
    # within its box; the dome is no solid, so the point stays outside
    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.2)
    shell = trimesh.creation.icosphere(subdivisions=3, radius=0.5)
    dome = trimesh.Trimesh(shell.vertices, shell.faces[shell.triangles_center[:, 2] > 0.1])
    field = SurfaceField.from_mesh(trimesh.util.concatenate([ball, dome]))
    assert field.outside(np.array([[0.0, 0.0, 0.24]])).tolist() == [True]
    assert field.outside(np.array([[0.0, 0.0, 0.15]])).tolist() == [False]


def test_closed_pieces_are_found_through_split_vertices_and_by_their_winding():
    a, b = _box((0.2, 0.2, 0.2)), _box((0.2, 0.2, 0.2), (0.5, 0.0, 0.0))
    inverted = _box((0.2, 0.2, 0.2), (-0.5, 0.0, 0.0))
    inverted.invert()
    sheet = trimesh.Trimesh([[0, 0, 1.0], [1, 0, 1], [0, 1, 1]], [[0, 1, 2]])
    mesh = trimesh.util.concatenate([a, b, inverted, sheet])
    # every face on its own three vertices, as a glTF splits them along UV seams
    soup = trimesh.Trimesh(
        mesh.triangles.reshape(-1, 3), np.arange(3 * len(mesh.faces)).reshape(-1, 3), process=False
    )
    label = closed_pieces(soup)
    n = len(a.faces)
    assert set(label[:n]) == {0} and set(label[n : 2 * n]) == {1}
    assert set(label[2 * n :]) == {-1}  # the inverted box and the sheet


@pytest.mark.parametrize("family", ["biped", "octopus"])
def test_a_character_of_one_closed_surface_reads_the_same_either_way(family):
    mesh = make_character(family, 3).mesh
    assert set(closed_pieces(mesh)) == {0}
    x = np.random.default_rng(0).uniform(-0.5, 0.5, size=(500, 3))
    np.testing.assert_array_equal(
        SurfaceField.from_mesh(mesh).signed_distance(x),
        SurfaceField.from_mesh(mesh, solids=False).signed_distance(x),
    )


@pytest.mark.parametrize("shape", ["base", "varied"])
@pytest.mark.parametrize("family", FAMILIES)
def test_no_ground_truth_joint_of_the_zoo_lies_outside(family, shape):
    # varied characters are bodies with plates, belts and helmets pushed into them: read as
    # one surface, up to a tenth of their joints seemed outside
    for seed in (900_000, 900_001):
        character = make_character(family, seed, shape=shape)
        field = SurfaceField.from_mesh(character.mesh)
        assert outside_rate(character.skeleton.joints, field) == 0.0


def test_the_snap_pulls_outside_joints_in_and_leaves_deep_ones(sphere_field):
    skeleton = Skeleton(np.array([[0.0, 0, 0], [0.0, 0.32, 0], [0.0, 0.0, 0.295]]), [-1, 0, 0])
    snapped, moved = snap_joints(skeleton, sphere_field)
    assert moved.tolist() == [False, True, True]
    assert np.array_equal(snapped.parents, skeleton.parents)
    np.testing.assert_array_equal(snapped.joints[0], skeleton.joints[0])
    d = sphere_field.signed_distance(snapped.joints)
    assert (d[1:] < -0.01).all()  # now inside, deeper than the near band
    assert (np.linalg.norm(snapped.joints - skeleton.joints, axis=1) <= 0.045 + 1e-9).all()
    # too far out for the ball to reach inside: the joint moves the whole radius towards it
    far = Skeleton(np.array([[0.0, 0, 0], [0.0, 0.6, 0]]), [-1, 0])
    snapped, moved = snap_joints(far, sphere_field)
    assert moved.tolist() == [False, True]
    np.testing.assert_allclose(snapped.joints[1], [0.0, 0.6 - 0.045, 0.0], atol=1e-9)


def test_the_snap_leaves_the_zoos_ground_truth_almost_alone():
    for family in FAMILIES[:4]:
        character = make_character(family, 900_010)
        refined = refine_skeleton(character.skeleton, character.mesh, "snap")
        assert cd_j2j(refined, character.skeleton) < 0.001
        assert refine_skeleton(character.skeleton, character.mesh, "none") is character.skeleton
    with pytest.raises(ValueError, match="refine must be one of"):
        refine_skeleton(character.skeleton, character.mesh, "sharpen")
    with pytest.raises(ValueError, match="radius"):
        SnapOptions(radius=0)


def test_centring_moves_a_joint_to_its_limbs_centre_line_and_never_along_it():
    # a tube along z of radius 0.1; a chain along it whose middle joint is off the axis
    tube = trimesh.creation.cylinder(radius=0.1, height=0.8, sections=48)
    field = SurfaceField.from_mesh(tube, samples=60_000)
    joints = np.array([[0.0, 0, -0.3], [0.02, 0.015, 0.0], [0.0, 0.0, 0.3]])
    skeleton = Skeleton(joints, [-1, 0, 1])
    centred = center_joints(skeleton, field, CenterOptions(iterations=1))
    assert np.array_equal(centred.parents, skeleton.parents)
    # every move is perpendicular to the joint's bone
    moves = centred.joints - skeleton.joints
    dirs = bone_directions(skeleton)
    np.testing.assert_allclose(np.einsum("jd,jd->j", moves, dirs), 0.0, atol=1e-12)
    # one pass moves within the radius, deeper; the passes bring the joint to the axis
    assert (np.linalg.norm(moves, axis=1) <= CenterOptions().radius + 1e-9).all()
    assert field.signed_distance(centred.joints[1:2])[0] < field.signed_distance(joints[1:2])[0]
    step = CenterOptions().radius / CenterOptions().rings
    assert np.linalg.norm(center_joints(skeleton, field).joints[1, :2]) < step


def test_centring_keeps_every_joint_within_its_radius_of_where_the_model_put_it():
    # a joint 0.06 off the axis of a thick tube: the passes turn its bones and would carry it
    # pass by pass towards the axis; the bound keeps it within the radius
    tube = trimesh.creation.cylinder(radius=0.15, height=0.8, sections=48)
    field = SurfaceField.from_mesh(tube, samples=60_000)
    joints = np.array([[0.0, 0, -0.3], [0.06, 0.0, -0.1], [0.05, 0.02, 0.1], [0.0, 0.0, 0.3]])
    skeleton = Skeleton(joints, [-1, 0, 1, 2])
    options = CenterOptions()
    centred = center_joints(skeleton, field, options)
    assert (np.linalg.norm(centred.joints - joints, axis=1) <= options.radius + 1e-9).all()
    assert np.linalg.norm(centred.joints[1, :2]) < np.linalg.norm(joints[1, :2])


def test_a_joint_decoded_outside_is_carried_in_beyond_the_radius():
    # a joint 0.03 outside a tube of radius 0.1: its decoded place is wrong anyway, so the
    # bound on the total move does not hold it; pass by pass it walks in to the axis
    tube = trimesh.creation.cylinder(radius=0.1, height=0.8, sections=48)
    field = SurfaceField.from_mesh(tube, samples=60_000)
    joints = np.array([[0.0, 0, -0.3], [0.13, 0.0, 0.0], [0.0, 0.0, 0.3]])
    assert field.signed_distance(joints[1:2])[0] > 0
    options = CenterOptions()
    centred = center_joints(Skeleton(joints, [-1, 0, 1]), field, options)
    assert np.linalg.norm(centred.joints[1] - joints[1]) > options.radius
    assert np.linalg.norm(centred.joints[1, :2]) < options.radius / options.rings


def test_a_hand_hanging_beside_the_torso_stays_in_the_arm():
    # a thin arm (radius 0.015) hanging 0.004 from a deep torso's side (x = 0.15); the decoded
    # hand sits in the arm, off its centre line towards the torso. The deepest point of the
    # hand's cross-section lies in the torso; the centring walks only while it gets deeper,
    # so it stops on the arm's centre line instead of crossing the gap into the torso
    torso = trimesh.creation.box(extents=(0.3, 0.3, 0.6))
    arm = trimesh.creation.cylinder(radius=0.015, height=0.5, sections=32)
    arm.apply_translation([0.169, 0.0, 0.0])
    field = SurfaceField.from_mesh(trimesh.util.concatenate([torso, arm]), samples=80_000)
    joints = np.array([[0.169, 0.0, 0.2], [0.169, 0.0, 0.0], [0.16, 0.0, -0.2]])
    skeleton = Skeleton(joints, [-1, 0, 1])
    in_torso, arm_centre = [[0.13, 0.0, -0.2]], [[0.169, 0.0, -0.2]]
    assert field.signed_distance(in_torso)[0] < field.signed_distance(arm_centre)[0]
    hand = center_joints(skeleton, field).joints[2]
    assert abs(hand[0] - 0.169) < CenterOptions().radius / CenterOptions().rings
    assert field.signed_distance(hand[None])[0] < field.signed_distance(joints[2:3])[0]


def test_bone_directions_of_the_root_point_to_its_children():
    skeleton = Skeleton(np.array([[0.0, 0, 0], [0, 0, 1.0], [0, 0, 1.0]]), [-1, 0, 1])
    np.testing.assert_allclose(bone_directions(skeleton), [[0, 0, 1], [0, 0, 1], [0, 0, 0]])
    lone = Skeleton(np.zeros((1, 3)), [-1])
    assert center_joints(lone, SurfaceField(np.eye(3), np.eye(3))) is lone


def test_the_centre_refinement_moves_the_zoos_ground_truth_little():
    for family in FAMILIES[:4]:
        character = make_character(family, 900_011)
        refined = refine_skeleton(character.skeleton, character.mesh, "center")
        assert np.array_equal(refined.parents, character.skeleton.parents)
        assert cd_j2j(refined, character.skeleton) < 0.012
    with pytest.raises(ValueError, match="radius"):
        CenterOptions(radius=-1)
    with pytest.raises(ValueError, match="iterations"):
        CenterOptions(iterations=0)


def test_repeated_passes_stop_where_no_joint_moves():
    tube = trimesh.creation.cylinder(radius=0.1, height=0.8, sections=48)
    field = SurfaceField.from_mesh(tube, samples=60_000)
    bent = Skeleton(np.array([[0.0, 0, -0.3], [0.06, 0.0, -0.1], [0.05, 0.02, 0.1]]), [-1, 0, 1])
    once = center_joints(bent, field, CenterOptions(iterations=1))
    settled = center_joints(bent, field)
    assert (
        np.linalg.norm(settled.joints[1:, :2], axis=1).max()
        <= np.linalg.norm(once.joints[1:, :2], axis=1).max()
    )
    # one more pass from where the model put the joints moves none of them
    again = _center_pass(settled, field, CenterOptions(), bent.joints, np.ones(3, bool))
    np.testing.assert_array_equal(again.joints, settled.joints)


def test_a_limbs_first_joint_keeps_its_place_beside_its_sibling():
    # a box-shaped body, two legs hanging from a hip joint above them: each leg's first joint
    # hangs almost straight down from the hip, so its cross-section is nearly horizontal and
    # its deepest point is the body's middle line, where both legs' roots would meet
    body = trimesh.creation.box(extents=(0.6, 0.3, 0.2))
    field = SurfaceField.from_mesh(body, samples=60_000)
    hip, left, right = [0.2, 0.0, 0.09], [0.2, 0.12, 0.0], [0.2, -0.12, 0.0]
    joints = np.array([hip, left, right, [0.2, 0.12, -0.3], [0.2, -0.12, -0.3]])
    skeleton = Skeleton(joints, [-1, 0, 0, 1, 2])
    centred = center_joints(skeleton, field)
    np.testing.assert_array_equal(centred.joints[:3], joints[:3])  # the root and the limb roots
    # the rule is what keeps them: one pass of the disc search alone would pull them inwards
    chain = Skeleton(joints[[0, 1]], [-1, 0])
    moved = _center_pass(chain, field, CenterOptions(), chain.joints, np.ones(2, bool))
    assert abs(moved.joints[1, 1]) < abs(joints[1, 1])


def test_siblings_written_at_one_height_stay_level_and_keep_their_order():
    # a root whose two lower children were written in one height bin: a leg (two joints) and
    # a leaf, the leg first (ties go by y, then x); the refinement lifts the leg's top and
    # drops the leaf by 0.6 of a bin, which puts the leaf first (the order is by height first)
    bin_ = 1.0 / 128
    written = Skeleton(
        dequantize(
            np.array([[64, 64, 80], [60, 64, 50], [68, 64, 50], [60, 64, 30], [64, 64, 90]])
        ),
        [-1, 0, 0, 1, 0],
    )
    assert quantize(written.joints)[1, 2] == quantize(written.joints)[2, 2]
    moved_joints = written.joints.copy()
    moved_joints[1, 2] += 0.6 * bin_
    moved_joints[2, 2] -= 0.6 * bin_
    moved_joints[1, 0] += 0.004  # a move across the bone, kept
    moved = written.with_joints(moved_joints)
    assert tree_edit_distance(moved, written) > 0  # the moves alone reorder the tree
    leveled = level_siblings(written, moved)
    assert leveled.joints[1, 2] == leveled.joints[2, 2] == pytest.approx(written.joints[1, 2])
    np.testing.assert_array_equal(leveled.joints[:, :2], moved.joints[:, :2])
    np.testing.assert_array_equal(leveled.joints[[0, 3, 4]], moved.joints[[0, 3, 4]])
    assert tree_edit_distance(leveled, written) == 0


def test_a_spiders_legs_written_level_keep_their_tree_under_small_moves():
    # the legs start at the thorax's height, in one bin; moves of up to 0.6 of a bin reorder them
    truth = make_character("spider", 5).skeleton
    written = truth.with_joints(dequantize(quantize(truth.joints)))
    rng = np.random.default_rng(0)
    moved = written.with_joints(written.joints + rng.uniform(-0.6, 0.6, truth.joints.shape) / 128)
    assert tree_edit_distance(moved, written) > 0
    leveled = level_siblings(written, moved)
    assert tree_edit_distance(leveled, written) == 0
    assert np.abs(leveled.joints - written.joints).max() <= 0.6 / 128  # no further than moved


def test_leveling_needs_the_same_tree():
    a = Skeleton(np.zeros((3, 3)) + [[0, 0, 0], [0, 0, 0.1], [0, 0, 0.2]], [-1, 0, 1])
    b = Skeleton(a.joints, [-1, 0, 0])
    with pytest.raises(ValueError, match="same tree"):
        level_siblings(a, b)


def test_a_joint_kept_out_of_the_mean_keeps_its_height():
    written = Skeleton(
        np.array([[0, 0, 0.1], [0.1, 0, 0], [-0.1, 0, 0], [0, 0.1, 0]]), [-1, 0, 0, 0]
    )
    moved = written.with_joints(
        written.joints + [[0, 0, 0], [0, 0, 0.003], [0, 0, -0.003], [0, 0, 0.006]]
    )
    keep = np.array([False, False, False, True])
    leveled = level_siblings(written, moved, keep=keep)
    assert leveled.joints[1, 2] == leveled.joints[2, 2] == pytest.approx(0.0)
    assert leveled.joints[3, 2] == moved.joints[3, 2]
    with pytest.raises(ValueError, match="keep must be"):
        level_siblings(written, moved, keep=keep[:2])


def test_the_refinement_levels_its_moves_and_takes_no_joint_out_of_the_mesh():
    character = make_character("spider", 5)
    field = SurfaceField.from_mesh(character.mesh)
    written = character.skeleton.with_joints(dequantize(quantize(character.skeleton.joints)))
    rng = np.random.default_rng(1)
    decoded = written.with_joints(
        written.joints + rng.uniform(-0.6, 0.6, written.joints.shape) / 128
    )
    moved = place_joints(decoded, field, "center")
    refined = refine_with_field(decoded, field, "center")
    assert not (field.outside(refined.joints) & ~field.outside(moved.joints)).any()
    height = quantize(decoded.joints)[:, 2]
    legs = [
        c
        for c in decoded.children[decoded.root]
        if height[c] == height[decoded.children[decoded.root][0]]
    ]
    assert len(legs) > 1
    kept = field.outside(level_siblings(decoded, moved).joints) & ~field.outside(moved.joints)
    level = [c for c in legs if not kept[c]]
    assert np.ptp(refined.joints[level, 2]) < 1e-12
