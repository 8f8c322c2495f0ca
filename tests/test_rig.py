"""Rigging any mesh: ``rig_mesh`` and ``autoconnect-lite rig``.

One run of the real console script rigs a zoo mesh that was scaled by 100 and moved, and
writes a .glb and RigNet text; the output must come back in that frame and units, pass the
Khronos validator and import in Blender as one armature with one bone per joint. Every kind
of bad input must fail with one line, exit code 2 and no file left behind.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import make_tube_character

from autoconnect_lite.cli import main
from autoconnect_lite.io import load_character, save_character, validate_gltf, validator_available
from autoconnect_lite.io.blender import blender_available, inspect_in_blender
from autoconnect_lite.model import load_checkpoint
from autoconnect_lite.model.likelihood import sequence_log_likelihoods
from autoconnect_lite.paths import checkpoint_dir
from autoconnect_lite.rigging import (
    DEFAULT_RIGFORMER,
    RIG_STAGES,
    RigInputError,
    RigOptions,
    load_mesh,
    prepare_mesh,
    rig_mesh,
)
from autoconnect_lite.zoo import make_character

#: The zoo mesh rigged end to end, and the similarity applied to it (units and frame).
FAMILY, SEED = "biped", 7
SCALE, SHIFT = 100.0, np.array([3.0, -20.0, 150.0])
CANDIDATES = 2


@pytest.fixture(scope="module")
def zoo_mesh() -> trimesh.Trimesh:
    return make_character(FAMILY, SEED).mesh


@pytest.fixture(scope="module")
def command_run(tmp_path_factory, zoo_mesh):
    """``autoconnect-lite rig`` on the scaled and moved zoo mesh, as a user runs it."""
    folder = tmp_path_factory.mktemp("rig")
    mesh_in = trimesh.Trimesh(zoo_mesh.vertices * SCALE + SHIFT, zoo_mesh.faces, process=False)
    source = folder / "creature.obj"
    mesh_in.export(source)
    out, rignet = folder / "creature_rigged.glb", folder / "creature_rig.txt"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "autoconnect_lite",
            "rig",
            str(source),
            "-o",
            str(out),
            "--rignet",
            str(rignet),
            "--candidates",
            str(CANDIDATES),
            "--seed",
            "0",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    return {"folder": folder, "source": source, "out": out, "rignet": rignet, "done": done}


@pytest.fixture(scope="module")
def unit_result(zoo_mesh):
    """The same mesh rigged in memory in its unit-size frame, with the same settings."""
    return rig_mesh(zoo_mesh, candidates=CANDIDATES, seed=0, progress=False)


def _assert_in_the_normalized_cube(joints, vertices):
    """Tokens live in [-0.5, 0.5]^3 of the normalized frame, so joints mapped back to the
    input frame lie in the cube of side `longest` around the mesh's box centre (a wrong
    inverse map puts them elsewhere, whatever the model predicts)."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre, longest = (lo + hi) / 2, (hi - lo).max()
    assert (np.abs(joints - centre) <= longest / 2 * (1 + 1e-6)).all()


# ---------------------------------------------------------------------------- end to end
def test_command_succeeds_and_summarizes(command_run):
    done = command_run["done"]
    assert done.returncode == 0, done.stderr
    for word in ("joints", "levels", "seconds", "candidates"):
        assert word in done.stdout
    for stage in RIG_STAGES:
        assert stage in done.stdout
    assert command_run["out"].is_file() and command_run["rignet"].is_file()
    assert command_run["rignet"].with_suffix(".obj").is_file()
    left = sorted(p.name for p in command_run["folder"].iterdir() if p.name.startswith("."))
    assert left == []  # no temporary files


def test_output_is_in_the_inputs_frame_and_units(command_run, unit_result, zoo_mesh):
    character = load_character(command_run["out"])
    np.testing.assert_allclose(
        character.vertices, zoo_mesh.vertices * SCALE + SHIFT, rtol=0, atol=1e-4 * SCALE
    )
    sk, unit = character.skeleton, unit_result.character.skeleton
    assert sk.n_joints > 1 and sk.n_joints == unit.n_joints
    np.testing.assert_array_equal(sk.parents, unit.parents)
    # the same skeleton the unit-size mesh gets, scaled and moved with the mesh
    np.testing.assert_allclose(sk.joints, unit.joints * SCALE + SHIFT, rtol=0, atol=1e-4 * SCALE)
    _assert_in_the_normalized_cube(sk.joints, character.vertices)
    np.testing.assert_allclose(character.weights, unit_result.character.weights, atol=1e-4)


def test_rignet_text_holds_the_same_rig(command_run):
    glb, txt = load_character(command_run["out"]), load_character(command_run["rignet"])
    assert txt.skeleton.names == glb.skeleton.names
    np.testing.assert_array_equal(txt.skeleton.parents, glb.skeleton.parents)
    np.testing.assert_allclose(txt.skeleton.joints, glb.skeleton.joints, atol=1e-4)
    np.testing.assert_allclose(txt.weights, glb.weights, atol=1e-5)


def test_khronos_validator_reports_no_errors(command_run):
    reason = validator_available()
    if reason is not None:
        pytest.skip(f"Khronos glTF validator unavailable: {reason}")
    issues = validate_gltf(command_run["out"])["issues"]
    assert issues["numErrors"] == 0, issues["messages"]


def test_blender_imports_one_armature_with_one_bone_per_joint(command_run):
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"Blender tests need .venv-blender: {reason}")
    character = load_character(command_run["out"])
    sk = character.skeleton
    report = inspect_in_blender(command_run["out"], geometry=True)
    assert len(report["armatures"]) == 1 and len(report["meshes"]) == 1
    armature, mesh = report["armatures"][0], report["meshes"][0]
    assert mesh["armature"] == armature["name"]
    bones = {b["name"]: b for b in armature["bones"]}
    assert sorted(bones) == sorted(sk.names)
    assert [bones[n]["parent"] for n in sk.names] == [
        sk.names[p] if p >= 0 else None for p in sk.parents
    ]
    heads = np.array([bones[n]["head"] for n in sk.names])
    np.testing.assert_allclose(heads, sk.joints, rtol=1e-6, atol=1e-4)
    weighted = {sk.names[j] for j in np.flatnonzero((character.weights > 0).any(axis=0))}
    assert {g["name"] for g in mesh["vertex_groups"] if g["n_weighted"] > 0} == weighted
    assert mesh["vertex_count"] == character.n_vertices


def test_the_chosen_candidate_is_the_models_most_likely(unit_result):
    r = unit_result
    assert len(r.candidates) == len(r.tokens) == len(r.log_likelihoods) == CANDIDATES
    model = load_checkpoint(checkpoint_dir(DEFAULT_RIGFORMER))
    from autoconnect_lite.pretrain.sample import shape_points

    points = shape_points(r.normalized.mesh, model.config.n_points, 0)
    again = sequence_log_likelihoods(model, points, r.tokens, per_token=True)
    np.testing.assert_allclose(r.log_likelihoods, again, rtol=1e-5)
    assert r.chosen == int(np.argmax(again))
    # the chosen candidate's tree, its joints refined against the surface (centred, moved by
    # the refiner trained on this model's errors from the points the model read, snapped)
    from autoconnect_lite.pretrain.joint_refiner import refiner_for
    from autoconnect_lite.pretrain.refine import refine_skeleton

    chosen = r.candidates[r.chosen]
    assert np.array_equal(r.normalized.skeleton.parents, chosen.parents)
    refined = refine_skeleton(chosen, r.normalized.mesh, "learned", points, refiner_for(model))
    assert r.normalized.skeleton.allclose(refined)
    assert not refined.allclose(refine_skeleton(chosen, r.normalized.mesh, "center"))
    np.testing.assert_allclose(
        r.transform.apply(r.character.skeleton.joints), r.normalized.skeleton.joints, atol=1e-9
    )
    assert set(r.seconds) == set(RIG_STAGES) and all(s >= 0 for s in r.seconds.values())
    np.testing.assert_allclose(r.character.weights.sum(axis=1), 1.0, atol=1e-9)


def test_rig_mesh_leaves_its_input_mesh_alone(unit_result, zoo_mesh):
    fresh = make_character(FAMILY, SEED).mesh
    np.testing.assert_array_equal(zoo_mesh.vertices, fresh.vertices)
    np.testing.assert_array_equal(zoo_mesh.faces, fresh.faces)
    assert unit_result.character.mesh is not zoo_mesh


def test_a_rigged_gltf_input_is_rigged_afresh_in_its_own_frame(tmp_path):
    tube = make_tube_character()
    source = tmp_path / "tube.glb"
    save_character(tube, source)  # y-up on disk, with a rig of 4 joints that is ignored
    result = rig_mesh(source, candidates=1, progress=False)
    np.testing.assert_allclose(
        result.character.vertices, load_character(source).vertices, atol=1e-6
    )
    _assert_in_the_normalized_cube(result.character.skeleton.joints, tube.vertices)


def test_a_scene_is_merged_into_one_mesh(tmp_path):
    a = trimesh.creation.box()
    b = trimesh.creation.icosphere(subdivisions=1)
    b.apply_translation([3.0, 0.0, 0.0])
    path = tmp_path / "two.glb"
    trimesh.Scene([a, b]).export(path)
    mesh = load_mesh(path)
    assert len(mesh.faces) == len(a.faces) + len(b.faces)
    # glTF is y up on disk: the sphere's +x offset stays on x, z up is the file's y
    assert mesh.bounds[1, 0] == pytest.approx(4.0, abs=1e-6)


def test_a_mesh_above_the_limit_is_decimated_with_a_note(tmp_path, capsys):
    tube = make_tube_character()
    source = tmp_path / "tube.ply"
    tube.mesh.export(source)
    out = tmp_path / "tube.glb"
    assert (
        main(
            [
                "rig",
                str(source),
                "-o",
                str(out),
                "--max-vertices",
                "150",
                "--candidates",
                "1",
                "--quiet",
            ]
        )
        == 0
    )
    assert "decimated 258 -> " in capsys.readouterr().out
    character = load_character(out)
    assert 50 < character.n_vertices <= 150
    extent = np.ptp(character.vertices, axis=0)
    np.testing.assert_allclose(extent, np.ptp(tube.vertices, axis=0), rtol=0.1)


def test_a_large_mesh_is_decimated_quickly_and_keeps_its_thin_parts():
    # clustering first, then edge collapse: the spider keeps its legs (edge collapse alone
    # lost them: mean distance 2.6e-3 of the longest side instead of 5e-5)
    from autoconnect_lite.rigging.mesh import CLUSTER_TARGET, decimate

    spider = make_character("spider", 1_000_001).mesh
    while len(spider.vertices) <= 2 * CLUSTER_TARGET * 20_000:
        spider = spider.subdivide()
    out = decimate(spider, 20_000)
    assert 10_000 < len(out.vertices) <= 20_000
    samples = trimesh.sample.sample_surface(spider, 5000, seed=0)[0]
    distance = trimesh.proximity.closest_point(out, samples)[1]
    assert distance.mean() < 2e-4 * np.ptp(spider.vertices, axis=0).max()


def test_prepare_merges_duplicates_and_drops_unused_vertices():
    tube = make_tube_character()
    split = tube.mesh.vertices[tube.mesh.faces].reshape(-1, 3)  # every face its own vertices
    extra = np.vstack([split, [[9.0, 9.0, 9.0]]])
    mesh = trimesh.Trimesh(extra, np.arange(len(split)).reshape(-1, 3), process=False)
    out, notes = prepare_mesh(mesh)
    assert len(out.vertices) == len(tube.vertices)
    assert notes and "after merging duplicates" in notes[0]


# ---------------------------------------------------------------------------- bad input
def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


POINTS_PLY = (
    "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n0 0 0\n1 1 1\n"
)
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
BAD_INPUTS = {
    "missing": (lambda d: d / "nothing.obj", "no such file"),
    "unsupported": (lambda d: _write(d / "mesh.fbx", "FBX"), "unsupported mesh format"),
    "empty": (lambda d: _write(d / "empty.obj", ""), "no triangles"),
    "points_only": (lambda d: _write(d / "points.ply", POINTS_PLY), "no triangles"),
    "non_finite": (
        lambda d: _write(d / "nan.obj", TRIANGLE.replace("v 0 1 0", "v 0 nan 0")),
        "non-finite",
    ),
    "zero_extent": (
        lambda d: _write(d / "dot.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n"),
        "zero extent",
    ),
    "zero_area": (
        lambda d: _write(d / "line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
        "zero area",
    ),
    "flat": (
        lambda d: _write(d / "plane.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n"),
        "the mesh is flat: 0 thick in its thinnest direction",
    ),
    "tilted_flat": (
        lambda d: _write(
            d / "tilted.obj", "v 0 0 0\nv 1 0 1\nv 1 1 1\nv 0 1 0\nf 1 2 3\nf 1 3 4\n"
        ),
        "the mesh is flat",
    ),
    "corrupt_glb": (
        lambda d: _write(d / "broken.glb", "glTF\x02\x00\x00\x00garbage"),
        "cannot read",
    ),
}


def _run_fails(argv, capsys, match: str):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert match in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_one_line_and_leaves_no_file(case, tmp_path, capsys):
    make, match = BAD_INPUTS[case]
    source = make(tmp_path)
    out = tmp_path / "out" / "rigged.glb"
    out.parent.mkdir()
    line = _run_fails(["rig", str(source), "-o", str(out), "--quiet"], capsys, match)
    assert source.name in line
    assert list(out.parent.iterdir()) == []


@pytest.fixture
def no_rigging(monkeypatch):
    """Fail the test if rigging starts: output problems must be caught before the work."""
    from autoconnect_lite import rigging

    def refuse(*args, **kwargs):
        raise AssertionError("rig_mesh ran although the output could not be written")

    monkeypatch.setattr(rigging, "rig_mesh", refuse)


@pytest.mark.parametrize(
    "case",
    [
        "missing_folder",
        "folder_is_a_file",
        "output_is_a_folder",
        "wrong_suffix",
        "rignet_suffix",
        "rignet_obj_is_the_input",
    ],
)
def test_unwritable_output_is_refused_before_rigging(case, tmp_path, capsys, no_rigging):
    source = tmp_path / "tube.obj"
    make_tube_character().mesh.export(source)
    extra = []
    if case == "missing_folder":
        out, match = tmp_path / "no" / "such" / "out.glb", "does not exist"
    elif case == "folder_is_a_file":
        (tmp_path / "file").write_text("x")
        out, match = tmp_path / "file" / "out.glb", "is not a folder"
    elif case == "output_is_a_folder":
        (tmp_path / "out.glb").mkdir()
        out, match = tmp_path / "out.glb", "is a folder"
    elif case == "wrong_suffix":
        out, match = tmp_path / "out.usd", "must end in .glb or .gltf or .fbx"
    elif case == "rignet_suffix":
        out, match = tmp_path / "out.glb", "must end in .txt"
        extra = ["--rignet", str(tmp_path / "rig.json")]
    else:  # tube.txt would put its OBJ at tube.obj, the input
        out, match = tmp_path / "out.glb", "would overwrite the input mesh"
        extra = ["--rignet", str(tmp_path / "tube.txt")]
    _run_fails(["rig", str(source), "-o", str(out), "--quiet", *extra], capsys, match)
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == sorted(
        ["tube.obj"] + (["file"] if case == "folder_is_a_file" else [])
    )


def test_a_failed_write_leaves_no_partial_file(tmp_path, capsys, monkeypatch):
    from autoconnect_lite import io

    def half_written(character, path, **kwargs):
        Path(path).write_bytes(b"glTF partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(io, "save_character", half_written)
    source = tmp_path / "tube.obj"
    make_tube_character().mesh.export(source)
    out = tmp_path / "out.glb"
    _run_fails(
        ["rig", str(source), "-o", str(out), "--candidates", "1", "--quiet"],
        capsys,
        "No space left on device",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tube.obj"]


def test_bad_options_are_one_line_errors(tmp_path, capsys):
    source = tmp_path / "tube.obj"
    make_tube_character().mesh.export(source)
    _run_fails(
        ["rig", str(source), "-o", str(tmp_path / "o.glb"), "--candidates", "0"],
        capsys,
        "candidates must be",
    )
    _run_fails(
        [
            "rig",
            str(source),
            "-o",
            str(tmp_path / "o.glb"),
            "--checkpoint",
            str(tmp_path),
            "--quiet",
        ],
        capsys,
        "is not a RigFormer checkpoint",
    )
    assert not (tmp_path / "o.glb").exists()


def test_dropping_end_joints_skins_the_chosen_skeleton_without_its_tips(unit_result, zoo_mesh):
    bare = rig_mesh(zoo_mesh, candidates=CANDIDATES, seed=0, end_joints="drop", progress=False)
    chosen = unit_result.normalized.skeleton  # the same candidates and choice, tips kept
    assert bare.chosen == unit_result.chosen
    assert bare.normalized.skeleton == chosen.without_end_joints()
    assert bare.character.weights.shape == (
        len(zoo_mesh.vertices),
        chosen.n_joints - len(chosen.leaves),
    )
    # every leaf left was a joint with children: a head, hand or foot that moves its part
    assert (bare.character.weights[:, bare.normalized.skeleton.leaves].sum(axis=0) > 0).all()
    with pytest.raises(ValueError, match="end_joints must be one of"):
        RigOptions(end_joints="tips")


def test_evaluate_rig_asks_for_candidates_before_a_chooser(capsys):
    # a chooser keeps one of several candidates: with one there is nothing to choose
    assert main(["evaluate-rig", "--chooser", "medial", "--count", "1"]) == 2
    err = capsys.readouterr().err
    assert "give --candidates N > 1" in err and len(err.strip().splitlines()) == 1


def test_rig_mesh_rejects_what_is_not_a_mesh():
    with pytest.raises(RigInputError, match=r"trimesh\.Trimesh"):
        rig_mesh(np.zeros((10, 3)), progress=False)
    with pytest.raises(ValueError, match="temperature"):
        RigOptions(temperature=0)
    with pytest.raises(ValueError, match="max_vertices"):
        RigOptions(max_vertices=10)
    with pytest.raises(ValueError, match="threads"):
        RigOptions(threads=0)


def test_rig_mesh_restores_the_torch_thread_count():
    import torch

    original = torch.get_num_threads()
    torch.set_num_threads(2)  # so that running on one thread is a change
    before = torch.get_num_threads()
    seen = []

    class Spy:  # a skinning "checkpoint" that records the thread count it runs under
        def __init__(self, model):
            self.model, self.config = model, model.config

        def predict(self, features):
            seen.append(torch.get_num_threads())
            return self.model.predict(features)

    from autoconnect_lite.skinning import load_skinning_model as load_skinning

    try:
        rig_mesh(
            make_tube_character().mesh,
            candidates=1,
            threads=1,
            progress=False,
            skinning=Spy(load_skinning(checkpoint_dir("skinning"))),
        )
        assert seen == [1]
        assert torch.get_num_threads() == before
    finally:
        torch.set_num_threads(original)


# ---------------------------------------------------------------------------- real characters
def test_real_characters_are_rigged_from_their_meshes_and_scored_against_their_artists(
    real_rigs, tmp_path, capsys
):
    from autoconnect_lite.metrics import cd_j2j
    from autoconnect_lite.rigging import rig_real_characters
    from autoconnect_lite.scoring.reports import Report

    path = real_rigs / "CesiumMan.glb"
    report, results = rig_real_characters([path], RigOptions(candidates=1))
    (row,) = report.rows
    result = results["CesiumMan"]
    own = load_character(path)
    assert row.id == "CesiumMan" and row.values["artist_joints"] == own.skeleton.n_joints
    # the artist's joints are carried into the rig's normalized frame, where both are scored
    assert np.allclose(result.rigged.transform.apply(own.skeleton.joints), result.artist.joints)
    # scored in the artist's convention: the rig's tip joints left out, the rest as written
    predicted = result.rigged.normalized.skeleton
    assert result.scored == predicted.without_end_joints()
    assert row.values["tip_joints"] == predicted.n_joints - result.scored.n_joints > 0
    assert row.values["joints"] == result.scored.n_joints
    assert np.isclose(row.values["joint_ratio"], result.scored.n_joints / own.skeleton.n_joints)
    assert np.isclose(row.values["cd_j2j"], cd_j2j(result.scored, result.artist))
    # a rig that drops its tips itself is scored the same
    dropped, _ = rig_real_characters([path], RigOptions(candidates=1, end_joints="drop"))
    assert dropped.rows[0].values["tip_joints"] == 0
    for key in ("cd_j2j", "cd_b2b", "tree_edit_distance", "joints"):
        assert np.isclose(dropped.rows[0].values[key], row.values[key]), key

    out = tmp_path / "real.json"
    argv = ["evaluate-rig", "--real-rigs", str(path), "--candidates", "1", "--no-progress"]
    assert main([*argv, "--json", str(out)]) == 0
    assert "CesiumMan" in capsys.readouterr().out
    again = Report.from_rows_json(out)
    assert again.ids == ["CesiumMan"]
    # the file names the model that rigged them (rig's default here)
    assert (
        json.loads(out.read_text())["checkpoint"] == f"data_samples/checkpoints/{DEFAULT_RIGFORMER}"
    )
    assert np.isclose(again.rows[0].values["cd_j2j"], row.values["cd_j2j"])
    assert main(["evaluate-rig", "--real-rigs", str(tmp_path / "none.glb")]) == 2
    assert "no such real rig" in capsys.readouterr().err


def test_a_reference_with_tip_joints_is_scored_against_the_rig_with_its_tips(tmp_path):
    from autoconnect_lite.rigging import rig_real_characters, scored_skeleton

    character = make_character("biped", 900_000)  # the zoo's convention: weightless tips
    path = tmp_path / "biped.glb"
    save_character(character, path)  # the course's files keep their complete skeleton
    own = load_character(path)
    assert own.end_joints and not own.without_end_joints().end_joints
    sk = own.skeleton
    assert scored_skeleton(sk, own) is sk
    assert scored_skeleton(sk, own.without_end_joints()) == sk.without_end_joints()
    assert scored_skeleton(sk, own.without_end_joints(), end_joints="drop") is sk
    with pytest.raises(ValueError, match="end_joints must be one of"):
        scored_skeleton(sk, own, end_joints="tips")
    report, results = rig_real_characters([path], RigOptions(candidates=1))
    assert report.rows[0].values["tip_joints"] == 0
    assert results["biped"].scored is results["biped"].rigged.normalized.skeleton


@pytest.mark.parametrize("command", ["evaluate-rig", "evaluate-skin"])
def test_real_rigs_without_the_folder_is_one_line_naming_the_fetch_command(
    command, monkeypatch, capsys
):
    import autoconnect_lite.paths

    monkeypatch.setattr(autoconnect_lite.paths, "real_rigs_dir", lambda: None)
    assert main([command, "--real-rigs"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "absent" in err[0] and "fetch-real-rigs" in err[0]


def test_names_generic_keeps_joint_numbers(tmp_path, zoo_mesh, capsys):
    source = tmp_path / "creature.obj"
    zoo_mesh.export(source)
    out = tmp_path / "generic.glb"
    argv = ["rig", str(source), "-o", str(out), "--candidates", "1", "--names", "generic"]
    assert main([*argv, "--quiet"]) == 0
    assert "names:" not in capsys.readouterr().out
    names = load_character(out).skeleton.names
    assert names == tuple(f"joint_{i}" for i in range(len(names)))


def test_the_medial_chooser_keeps_the_candidate_closest_to_the_middle_of_the_body(zoo_mesh):
    from autoconnect_lite.scoring.medial import medial_distance, medial_points

    r = rig_mesh(zoo_mesh, candidates=3, seed=0, chooser="medial", progress=False)
    axis = medial_points(r.normalized.mesh)
    distances = [np.inf if c is None else medial_distance(c, axis) for c in r.candidates]
    np.testing.assert_allclose(r.log_likelihoods, -np.asarray(distances))
    assert r.chosen == int(np.argmin(distances))
    assert np.array_equal(r.normalized.skeleton.parents, r.candidates[r.chosen].parents)
    assert "minus medial distance" in r.summary()
