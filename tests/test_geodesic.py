"""Vertex-to-handle distances: Euclidean, smoothed, volumetric (DESIGN §7, lesson 05)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from autoconnect_lite import Skeleton
from autoconnect_lite.skeleton import handle_segments
from autoconnect_lite.skinning import geodesic


def u_shape(pitch: float = 0.02):
    """A watertight U: two prongs 0.5 tall, 0.1 wide, 0.2 apart (gap), joined by a base.

    Returns the mesh and the prong centres (x of the left and right prong)."""
    grid = np.zeros((24, 8, 32), dtype=bool)
    grid[2:7, 2:6, 2:30] = True  # left prong, x cells 2..6
    grid[17:22, 2:6, 2:30] = True  # right prong, x cells 17..21
    grid[2:22, 2:6, 2:7] = True  # the base joins them at the bottom
    mesh = trimesh.voxel.ops.matrix_to_marching_cubes(grid, pitch=pitch)
    return mesh, pitch


def test_handles_follow_design_section_7():
    # joint 0 has two children; 1 is a leaf; 2 has one child 3 (a leaf)
    sk = Skeleton([[0, 0, 0], [1, 0, 0], [0, 0, 1], [0, 0, 2]], [-1, 0, 0, 2])
    starts, ends, owner = handle_segments(sk)
    assert sorted(owner.tolist()) == [0, 0, 1, 2, 3]
    leaf = np.flatnonzero(owner == 1)[0]
    np.testing.assert_array_equal(starts[leaf], ends[leaf])  # a leaf's handle is its point
    pts = np.array([[0.5, 0.3, 0.0], [0.0, 0.2, 1.5], [2.0, 0.0, 0.0]])
    d = geodesic.euclidean_distances(pts, sk)
    # by hand: point 0 is 0.3 from bone 0->1; point 1 is 0.2 from bone 2->3; point 2 is 1 from leaf 1
    assert d[0, 0] == pytest.approx(0.3)
    assert d[1, 2] == pytest.approx(0.2)
    assert d[2, 1] == pytest.approx(1.0)
    assert d[2, 0] == pytest.approx(1.0)  # the nearest point of joint 0's handle is joint 1
    assert d[1, 3] == pytest.approx(np.hypot(0.2, 0.5))


def test_a_point_on_a_bone_has_distance_about_zero(tube_character):
    sk = tube_character.skeleton
    on_bone = (sk.joints[0] + sk.joints[1]) / 2 + np.array([0.0, 0.0, 0.01])
    pts = np.array([on_bone])
    eu = geodesic.euclidean_distances(pts, sk)
    vol = geodesic.volumetric_distances(tube_character.mesh, sk, resolution=64, points=pts)
    assert eu[0, 0] == pytest.approx(0.0, abs=1e-12)
    pitch = 1.0 / 64  # the tube is 1 tall
    assert vol[0, 0] <= pitch


def test_a_mesh_vertex_on_a_bone_reads_about_zero():
    # the bone ends exactly at the tube's top vertex
    mesh = trimesh.creation.capsule(height=0.8, radius=0.1, count=[16, 16])
    top = int(np.argmax(mesh.vertices[:, 2]))
    sk = Skeleton([[0, 0, 0], mesh.vertices[top]], [-1, 0])
    vol = geodesic.volumetric_distances(mesh, sk, resolution=64)
    voxel = np.ptp(mesh.vertices, axis=0).max() / 64
    assert vol[top, 0] <= voxel  # ~0: exact up to the voxel grid
    assert vol[top, 1] <= voxel
    assert np.median(vol[:, 0]) > 5 * voxel


def test_volumetric_is_never_shorter_than_euclidean(tube_character):
    rng = np.random.default_rng(3)
    joints = rng.uniform([-0.05, -0.05, 0.1], [0.05, 0.05, 0.9], size=(7, 3))
    sk = Skeleton(joints, [-1, 0, 0, 1, 2, 2, 4])
    eu = geodesic.euclidean_distances(tube_character.vertices, sk)
    vol = geodesic.volumetric_distances(tube_character.mesh, sk)
    assert vol.shape == eu.shape == (tube_character.n_vertices, 7)
    assert np.isfinite(vol).all()
    assert (vol >= eu - 1e-12).all()
    # inside a convex tube the straight line stays inside: the two agree to a few voxels
    assert np.median(vol - eu) < 4 / 64


def test_a_path_cannot_shortcut_through_empty_space():
    mesh, pitch = u_shape()
    assert mesh.is_watertight
    # a leaf handle at the top of the left prong; a query point at the top of the right prong
    left_top = np.array([4.0, 3.5, 27.0]) * pitch
    right_top = np.array([19.0, 3.5, 27.0]) * pitch
    base_top = 7.0 * pitch
    sk = Skeleton([left_top - [0, 0, 0.05], left_top], [-1, 0])
    eu = geodesic.euclidean_distances(right_top[None], sk)[0, 1]
    vol = geodesic.volumetric_distances(mesh, sk, resolution=64, points=right_top[None])[0, 1]
    # any inside path goes down to the base, across the 10-cell gap, and up again
    around = 2 * (right_top[2] - base_top) + 10 * pitch
    assert eu == pytest.approx(15 * pitch)
    assert vol >= 0.95 * around
    assert vol > 2.5 * eu


def test_smoothed_distances(tube_character):
    mesh, sk = tube_character.mesh, tube_character.skeleton
    before = mesh.vertices.copy()
    d0 = geodesic.smoothed_distances(mesh, sk, 0)
    d5 = geodesic.smoothed_distances(mesh, sk, 5)
    d10 = geodesic.smoothed_distances(mesh, sk, 10)
    np.testing.assert_array_equal(mesh.vertices, before)  # the input is not modified
    np.testing.assert_allclose(d0, geodesic.euclidean_distances(mesh.vertices, sk))
    assert not np.allclose(d5, d0) and not np.allclose(d10, d5)
    with pytest.raises(ValueError, match="iterations"):
        geodesic.smoothed_distances(mesh, sk, -1)


def test_surface_distance_walks_around_the_u():
    mesh, pitch = u_shape()
    left_top = np.array([4.0, 3.5, 27.0]) * pitch
    sk = Skeleton([left_top - [0, 0, 0.05], left_top], [-1, 0])
    d = geodesic.surface_distances(mesh, sk)
    eu = geodesic.euclidean_distances(mesh.vertices, sk)
    assert (d >= eu - 1e-12).all()
    right = mesh.vertices[:, 0] > 17 * pitch
    top = mesh.vertices[:, 2] > 25 * pitch
    assert d[right & top, 1].min() > 2 * eu[right & top, 1].max()


def test_voxelization_is_solid(tube_character):
    grid = geodesic.voxelize(tube_character.mesh, 32)
    centre = grid.index_of(np.array([[0.0, 0.0, 0.5]]))[0]
    assert grid.solid[tuple(centre)]  # the inside is filled, not just the surface
    assert not grid.solid[0, 0, 0]  # padding stays empty
    with pytest.raises(ValueError, match="resolution"):
        geodesic.voxelize(tube_character.mesh, 2)


def test_bad_input_is_named(tube_character):
    sk = tube_character.skeleton
    with pytest.raises(ValueError, match="shape"):
        geodesic.euclidean_distances(np.zeros((4, 2)), sk)
    pts = np.zeros((3, 3))
    pts[1, 2] = np.nan
    with pytest.raises(ValueError, match="point 1"):
        geodesic.euclidean_distances(pts, sk)
    with pytest.raises(ValueError, match="trimesh"):
        geodesic.volumetric_distances("mesh.obj", sk)
