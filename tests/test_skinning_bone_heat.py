"""Bone heat (autoconnect_lite.skinning.bone_heat) and Blender's Automatic Weights as baselines.

Bone heat's weights are a partition of unity that follows the bone chain, do not change
when the character is moved, turned or scaled, are mirror-symmetric on a mirror-symmetric
character, and source heat only from bones a vertex sees. Against Blender's own bone heat
(``.venv-blender``; skipped without it) on subdivided cylinders with 2-4 bone chains,
they lie within ``BLENDER_BOUND`` avg L1. ``evaluate-skin --baseline`` scores the
baselines on zoo characters and real rigs, and says in one line when Blender is missing.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.cli import main
from autoconnect_lite.io import blender as blender_module
from autoconnect_lite.io import load_character, save_character
from autoconnect_lite.io.blender import blender_available
from autoconnect_lite.skinning.bone_heat import (
    BoneHeatConfig,
    bone_heat_weights,
    heat_limit,
    visible_nearest_handles,
)
from autoconnect_lite.skinning.metrics import avg_l1
from autoconnect_lite.skinning.predict import inverse_distance_weights

#: Largest avg L1 between bone heat's and Blender's weights on the cylinders. Measured with
#: Blender 5.0.1: 0.028 (2 joints), 0.054 (3), 0.028 (4); the bound leaves half again for
#: the float32 glTF round trip and Blender's single-precision solver.
BLENDER_BOUND = 0.08


def cylinder(n_joints: int) -> Character:
    """A unit-long upright cylinder (radius 0.1, edges <= 0.04: 6,050 vertices) with a chain
    of ``n_joints`` joints up its axis (weights: inverse distance, only for saving)."""
    mesh = trimesh.creation.cylinder(radius=0.1, height=1.0, sections=24).subdivide_to_size(0.04)
    mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    z = np.linspace(-0.45, 0.45, n_joints)
    joints = np.stack([np.zeros(n_joints), np.zeros(n_joints), z], axis=1)
    skeleton = Skeleton(joints, [-1] + list(range(n_joints - 1)))
    return Character(mesh, skeleton, inverse_distance_weights(mesh.vertices, skeleton))


def test_bone_heat_is_a_partition_of_unity_that_follows_the_chain():
    c = cylinder(3)
    w = bone_heat_weights(c.mesh, c.skeleton)
    assert w.shape == (c.n_vertices, 3)
    assert (w >= 0).all() and np.allclose(w.sum(axis=1), 1.0)
    z = c.vertices[:, 2]
    # the lower half is the root's, the upper half past the middle joint the middle's
    assert w[z < -0.2, 0].mean() > 0.9
    assert w[(z > 0.1) & (z < 0.35), 1].mean() > 0.8
    # the last joint's share grows up the chain, bin by bin
    bins = np.digitize(z, np.linspace(-0.5, 0.5, 11))
    share = [w[bins == b, 2].mean() for b in np.unique(bins)]
    assert np.all(np.diff(share) >= -1e-9) and share[-1] > 0.4


def test_bone_heat_does_not_change_when_the_character_is_moved_turned_or_scaled():
    c = cylinder(3)
    rotation = Rotation.from_euler("xyz", [0.3, -1.1, 0.7]).as_matrix()

    def move(points):
        return 2.5 * points @ rotation.T + [0.4, -1.0, 3.0]

    moved = trimesh.Trimesh(move(c.vertices), c.mesh.faces, process=False)
    skeleton = Skeleton(move(c.skeleton.joints), c.skeleton.parents)
    w = bone_heat_weights(c.mesh, c.skeleton)
    assert np.abs(bone_heat_weights(moved, skeleton) - w).max() < 1e-6


def test_bone_heat_is_mirror_symmetric_on_a_mirror_symmetric_character():
    # an ellipsoid long in x (the icosphere is symmetric under x -> -x, triangles included),
    # a root at its centre and two leaves, left and right
    mesh = trimesh.creation.icosphere(subdivisions=3)
    mesh = trimesh.Trimesh(mesh.vertices * [1.5, 0.4, 0.4], mesh.faces, process=False)
    skeleton = Skeleton([[0, 0, 0], [-0.9, 0, 0], [0.9, 0, 0]], [-1, 0, 0])
    w = bone_heat_weights(mesh, skeleton)
    gap, mirror = cKDTree(mesh.vertices).query(mesh.vertices * [-1, 1, 1])
    assert gap.max() < 1e-9
    assert np.abs(w[mirror][:, [0, 2, 1]] - w).max() < 1e-6
    assert w[mesh.vertices[:, 0] > 1.2, 2].min() > 0.95  # the right tip is the right leaf's


def test_a_vertex_sees_no_bone_through_the_mesh():
    ball = trimesh.creation.icosphere(subdivisions=3)  # radius 1
    # one bone outside the ball, beyond its +x side, and a leaf at its end
    skeleton = Skeleton([[2.0, -1.0, 0.0], [2.0, 1.0, 0.0]], [-1, 0])
    nearest, distance = visible_nearest_handles(ball, skeleton, leaf_length=0.0)
    v = ball.vertices
    # the segment to the bone's closest point leaves a convex ball at once, or crosses it
    closest = np.stack([np.full(len(v), 2.0), np.clip(v[:, 1], -1, 1), np.zeros(len(v))], 1)
    span = closest - v
    outward = np.einsum("va,va->v", span, v) / np.linalg.norm(span, axis=1)  # cos to the normal
    # (a margin of 0.15, 9 degrees, for the facets, flatter than the sphere at a vertex)
    assert nearest[outward > 0.15].any(axis=1).all()
    assert not nearest[outward < -0.15].any()
    assert (outward < -0.15).sum() > 100
    blind, _ = visible_nearest_handles(ball, skeleton, visibility=False, leaf_length=0.0)
    assert blind.any(axis=1).all()
    assert distance.min() == pytest.approx(1.0, abs=1e-9)  # the vertex (1, 0, 0)


def test_heat_limit_cuts_and_fades_small_weights_as_blender_does():
    w = heat_limit([0.0, 0.02, 0.025, 0.0375, 0.05, 0.3])
    assert np.allclose(w, [0.0, 0.0, 0.0, 0.025, 0.05, 0.3])


def test_triangles_without_area_change_nothing():
    c = cylinder(3)
    n = c.n_vertices
    # a repeated corner, and three collinear vertices of their own
    vertices = np.vstack([c.vertices, [[0.5, 0, 0], [0.6, 0, 0], [0.7, 0, 0]]])
    faces = np.vstack([c.mesh.faces, [[0, 0, 1], [n, n + 1, n + 2]]])
    w = bone_heat_weights(trimesh.Trimesh(vertices, faces, process=False), c.skeleton)
    assert np.isfinite(w).all() and np.allclose(w.sum(axis=1), 1.0)
    assert np.abs(w[:n] - bone_heat_weights(c.mesh, c.skeleton)).max() < 1e-9


def test_bone_heat_refuses_bad_input():
    sk = Skeleton([[0, 0, 0], [0, 0, 1]], [-1, 0])
    with pytest.raises(ValueError, match="vertices and triangles"):
        bone_heat_weights(trimesh.Trimesh(np.zeros((3, 3)), np.zeros((0, 3), int)), sk)
    with pytest.raises(ValueError, match="heat must be > 0"):
        BoneHeatConfig(heat=0.0)
    with pytest.raises(ValueError, match="leaf_length"):
        BoneHeatConfig(leaf_length=-1.0)


def _require_blender() -> None:
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"Blender tests need .venv-blender: {reason}")


@pytest.mark.parametrize("n_joints", [2, 3, 4])
def test_bone_heat_matches_blenders_automatic_weights_on_a_cylinder(n_joints, tmp_path):
    _require_blender()
    from autoconnect_lite.skinning.blender_baseline import blender_automatic_weights

    path = tmp_path / "cylinder.glb"
    save_character(cylinder(n_joints), path)
    loaded = load_character(path)
    blender = blender_automatic_weights(path, loaded)
    assert blender.unweighted == 0
    assert np.allclose(blender.weights.sum(axis=1), 1.0)
    ours = avg_l1(bone_heat_weights(loaded.mesh, loaded.skeleton), blender.weights)
    assert ours < BLENDER_BOUND
    # the paper's c = 1 diffuses further than Blender's solver does
    paper = bone_heat_weights(loaded.mesh, loaded.skeleton, BoneHeatConfig(heat=1.0))
    assert avg_l1(paper, blender.weights) > ours


def test_evaluate_skin_scores_baselines_on_the_zoo(tmp_path, capsys):
    out = tmp_path / "zoo.json"
    rc = main(
        ["evaluate-skin", "--baseline", "bone_heat", "--zoo-seed-start", "900000"]
        + ["--count", "2", "--json", str(out)]
    )
    assert rc == 0
    summary = json.loads(out.read_text())
    assert summary["count"] == 2 and 0 < summary["avg_l1"] < 2
    assert "baseline bone heat" in capsys.readouterr().out


def test_compare_skin_pairs_baselines_with_the_first_checkpoint(tmp_path, capsys):
    from autoconnect_lite.paths import checkpoint_dir

    out = tmp_path / "compare.json"
    args = ["compare-skin", "--checkpoints", str(checkpoint_dir("skinning"))]
    rc = main(
        args
        + ["--baseline", "bone_heat", "--count", "2", "--resamples", "200", "--no-progress"]
        + ["--zoo-seed-start", "900000", "--json", str(out)]
    )
    assert rc == 0
    result = json.loads(out.read_text())["baselines"]
    assert result["baseline"] == "skinning"
    means = result["summaries"]
    change = result["changes"]["bone heat"]["avg_l1"]
    assert change["mean_change"] == pytest.approx(
        means["bone heat"]["avg_l1"] - means["skinning"]["avg_l1"]
    )
    assert change["low"] <= change["mean_change"] <= change["high"]
    assert main(args) == 2  # one checkpoint and no baseline: nothing to compare
    assert "--baseline" in capsys.readouterr().err


def test_evaluate_skin_real_rigs_table_has_every_baseline_with_intervals(
    real_rigs, tmp_path, capsys
):
    out = tmp_path / "table.json"
    rig = real_rigs / "RiggedSimple.glb"
    args = ["evaluate-skin", "--real-rigs", str(rig), "--json", str(out)]
    assert main(args + ["--baseline", "bone_heat", "--baseline", "inverse_distance"]) == 0
    table = json.loads(out.read_text())
    assert set(table["methods"]) == {
        "skinning_heat (geodesic)",
        "skinning (geodesic)",
        "skinning_knn (knn)",
        "bone heat",
        "inverse distance (k=6, power 4)",
    }
    heat = table["methods"]["bone heat"]
    low, high = heat["interval"]["avg_l1"]
    assert low <= heat["mean"]["avg_l1"] <= high
    assert heat["rigs"]["RiggedSimple"]["avg_l1"] == heat["mean"]["avg_l1"]
    assert "change_vs_blender" not in heat


def test_evaluate_skin_says_in_one_line_that_blender_is_missing(
    real_rigs, tmp_path, monkeypatch, capsys
):
    monkeypatch.delenv(blender_module.BLENDER_PYTHON_VAR, raising=False)
    monkeypatch.setattr(blender_module, "BLENDER_ENV", tmp_path / "no-blender")
    rig = str(real_rigs / "RiggedSimple.glb")
    for command in (
        ["evaluate-skin", "--real-rigs", rig, "--baseline", "blender"],
        ["evaluate-skin", "--baseline", "blender", "--count", "1"],
    ):
        assert main(command) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "make blender-env" in err
    # without --baseline, the other methods are scored and Blender's absence is one line
    assert main(["evaluate-skin", "--real-rigs", rig, "--json", str(tmp_path / "t.json")]) == 0
    said = [line for line in capsys.readouterr().out.splitlines() if "make blender-env" in line]
    assert len(said) == 1 and said[0].startswith("Blender's automatic weights left out")
    assert (
        "blender automatic weights" not in json.loads((tmp_path / "t.json").read_text())["methods"]
    )


def test_evaluate_skin_scores_blenders_automatic_weights_on_a_real_rig(real_rigs, tmp_path, capsys):
    _require_blender()
    out = tmp_path / "table.json"
    rig = str(real_rigs / "RiggedSimple.glb")
    assert main(["evaluate-skin", "--real-rigs", rig, "--json", str(out)]) == 0
    methods = json.loads(out.read_text())["methods"]
    blender = methods["blender automatic weights"]
    assert 0 < blender["mean"]["avg_l1"] < 2
    change = methods["bone heat"]["change_vs_blender"]["avg_l1"]
    assert change["mean_change"] == pytest.approx(
        methods["bone heat"]["mean"]["avg_l1"] - blender["mean"]["avg_l1"]
    )


def test_blenders_weights_are_refused_for_a_mesh_that_is_not_the_files(tmp_path):
    _require_blender()
    from autoconnect_lite.io.blender import BlenderImportError
    from autoconnect_lite.skinning.blender_baseline import blender_automatic_weights

    path = tmp_path / "cylinder.glb"
    save_character(cylinder(2), path)
    other = cylinder(3)  # a joint the file's armature does not have
    with pytest.raises(BlenderImportError, match="has no bones"):
        blender_automatic_weights(path, other)
    loaded = load_character(path)
    moved = Character(
        trimesh.Trimesh(loaded.vertices + [0.0, 0.0, 0.3], loaded.mesh.faces, process=False),
        loaded.skeleton,
        loaded.weights,
    )
    with pytest.raises(BlenderImportError, match="away from every vertex Blender skinned"):
        blender_automatic_weights(path, moved)
