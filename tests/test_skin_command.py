"""Skinning a skeleton the user already has: ``skin_mesh`` and ``autoconnect-lite
skin``; and scoring weights against the artists' weights of the real rigs
(``evaluate-skin --real-rigs``).

One run of the real console script skins a zoo character saved as a .glb (moved and scaled,
so that frame and units matter); the output must keep the skeleton and the vertex order,
pass the Khronos validator and import in Blender as one armature with one bone per joint.
A mesh with a RigNet rig_info, a glTF whose skeleton is a skin no mesh uses or a bare node
hierarchy, and every real rig are skinned too. Every kind of bad input fails with one line,
exit code 2 and no file.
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

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.cli import main
from autoconnect_lite.io import (
    load_character,
    load_gltf_skeleton,
    save_character,
    validate_gltf,
    validator_available,
)
from autoconnect_lite.io.blender import blender_available, inspect_many_in_blender
from autoconnect_lite.io.gltf_save import gltf_document
from autoconnect_lite.io.obj import read_obj, write_obj
from autoconnect_lite.paths import REAL_RIGS, checkpoint_dir, real_rigs_dir
from autoconnect_lite.rigging import SKIN_STAGES, skin_mesh
from autoconnect_lite.rigging.pipeline import DEFAULT_SKINNING
from autoconnect_lite.skinning import (
    inverse_distance_weights,
    load_skinning_model,
    predict_weights,
    skinning_metrics,
    weld,
)
from autoconnect_lite.skinning.geodesic import euclidean_distances
from autoconnect_lite.skinning.real_rigs import rig_id
from autoconnect_lite.zoo import make_character

#: The zoo character skinned end to end (the smallest family), and the similarity applied.
FAMILY, SEED = "fish", 3
SCALE, SHIFT = 40.0, np.array([2.0, -5.0, 30.0])
#: glTF stores float32 positions: relative precision of a stored coordinate.
FLOAT32 = 2e-7


def moved(character: Character) -> Character:
    mesh = trimesh.Trimesh(character.vertices * SCALE + SHIFT, character.mesh.faces, process=False)
    skeleton = character.skeleton.with_joints(character.skeleton.joints * SCALE + SHIFT)
    return Character(mesh, skeleton, character.weights)


def skin_command(*argv) -> subprocess.CompletedProcess:
    """``python -m autoconnect_lite skin ...`` as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "autoconnect_lite", "skin", *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


@pytest.fixture(scope="module")
def zoo_character() -> Character:
    return moved(make_character(FAMILY, SEED))


@pytest.fixture(scope="module")
def command_run(tmp_path_factory, zoo_character):
    folder = tmp_path_factory.mktemp("skin")
    source, out = folder / "fish.glb", folder / "fish_skinned.glb"
    save_character(zoo_character, source)
    return {"folder": folder, "source": source, "out": out, "done": skin_command(source, "-o", out)}


@pytest.fixture(scope="module")
def skinning():
    return load_skinning_model(checkpoint_dir(DEFAULT_SKINNING))  # what skin uses by default


def assert_same_rig(got: Character, mesh_vertices, faces, skeleton: Skeleton):
    """The same vertices in the same order, faces, joint names, hierarchy and positions (to
    float32 precision), and rows of weights that sum to 1."""
    atol = FLOAT32 * np.abs(mesh_vertices).max()
    np.testing.assert_allclose(got.vertices, mesh_vertices, rtol=0, atol=atol)
    np.testing.assert_array_equal(got.mesh.faces, faces)
    assert got.skeleton.names == skeleton.names
    np.testing.assert_array_equal(got.skeleton.parents, skeleton.parents)
    np.testing.assert_allclose(got.skeleton.joints, skeleton.joints, rtol=0, atol=atol)
    np.testing.assert_allclose(got.weights.sum(axis=1), 1.0, atol=1e-6)


# ---------------------------------------------------------------------------- end to end
def test_command_succeeds_and_summarizes(command_run):
    done = command_run["done"]
    assert done.returncode == 0, done.stderr
    for stage in SKIN_STAGES:
        assert stage in done.stdout
    assert "the file's skinned mesh" in done.stdout and "wrote" in done.stdout
    left = sorted(p.name for p in command_run["folder"].iterdir())
    assert left == ["fish.glb", "fish_skinned.glb"]  # no temporary files


def test_skeleton_and_vertex_order_are_kept(command_run, zoo_character):
    got = load_character(command_run["out"])
    c = zoo_character
    assert_same_rig(got, c.vertices, c.mesh.faces, c.skeleton)


def test_weights_are_the_checkpoints_prediction_in_the_normalized_frame(
    command_run, zoo_character, skinning
):
    got = load_character(command_run["out"])
    normalized, _ = load_character(command_run["source"]).normalized()  # as the command read it
    want = predict_weights(skinning, normalized.mesh, normalized.skeleton)
    # new weights, not the file's: the zoo's painted weights differ from the prediction
    assert np.abs(want - zoo_character.weights).sum(axis=1).mean() > 0.05
    # stored as float32 in at most 8 influence slots (the prediction has 6 per vertex)
    np.testing.assert_allclose(got.weights, want, atol=1e-6)


def test_output_passes_the_khronos_validator(command_run):
    reason = validator_available()
    if reason is not None:
        pytest.skip(f"Khronos glTF validator unavailable: {reason}")
    issues = validate_gltf(command_run["out"])["issues"]
    assert issues["numErrors"] == 0, issues["messages"]


def assert_blender_imports(report: dict, character: Character):
    """One armature with one bone per joint (name, parent, head), one mesh skinned by it with
    the character's vertex count and a vertex group per weighted joint."""
    sk = character.skeleton
    assert len(report["armatures"]) == 1 and len(report["meshes"]) == 1
    armature, mesh = report["armatures"][0], report["meshes"][0]
    assert mesh["armature"] == armature["name"]
    bones = {b["name"]: b for b in armature["bones"]}
    assert sorted(bones) == sorted(sk.names)
    assert [bones[n]["parent"] for n in sk.names] == [
        sk.names[p] if p >= 0 else None for p in sk.parents
    ]
    heads = np.array([bones[n]["head"] for n in sk.names])
    size = np.ptp(character.vertices, axis=0).max()
    np.testing.assert_allclose(heads, sk.joints, rtol=0, atol=1e-5 * size)
    weighted = {sk.names[j] for j in np.flatnonzero((character.weights > 0).any(axis=0))}
    assert {g["name"] for g in mesh["vertex_groups"] if g["n_weighted"] > 0} == weighted
    assert mesh["vertex_count"] == character.n_vertices


def test_blender_imports_one_armature_with_one_bone_per_joint(command_run):
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"Blender tests need .venv-blender: {reason}")
    (report,) = inspect_many_in_blender([command_run["out"]])
    assert_blender_imports(report, load_character(command_run["out"]))


def test_skin_mesh_in_memory_keeps_the_mesh_and_skeleton(zoo_character, skinning):
    c = zoo_character
    result = skin_mesh(c.mesh, c.skeleton, skinning=skinning, progress=False)
    assert result.character.skeleton is c.skeleton
    np.testing.assert_array_equal(result.character.vertices, c.vertices)
    np.testing.assert_array_equal(result.character.mesh.faces, c.mesh.faces)
    assert result.character.mesh is not c.mesh
    np.testing.assert_allclose(result.character.weights.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(result.transform.apply(c.vertices), result.normalized.vertices)
    assert set(result.seconds) == set(SKIN_STAGES)


# ---------------------------------------------------------------------------- RigNet input
def split_tube() -> Character:
    """The tube with every triangle on vertices of its own (as glTF seams and STL store
    them), its vertices in a shuffled order: 3F vertices, 4 joints."""
    tube = make_tube_character()
    corners = tube.mesh.faces.reshape(-1)
    order = np.random.default_rng(0).permutation(len(corners))
    vertices = tube.vertices[corners][order]
    faces = np.argsort(order).reshape(-1, 3)
    weights = tube.weights[corners][order]
    return Character(trimesh.Trimesh(vertices, faces, process=False), tube.skeleton, weights)


@pytest.mark.parametrize("layout", ["beside", "rig_info_folder", "explicit"])
def test_a_mesh_with_a_rignet_rig_keeps_the_obj_vertex_order(layout, tmp_path):
    tube = split_tube()
    (tmp_path / "obj").mkdir()
    mesh = tmp_path / "obj" / "tube.obj"
    write_obj(mesh, tube.vertices, tube.mesh.faces)
    rig = {
        "beside": tmp_path / "obj" / "tube_rig.txt",
        "rig_info_folder": tmp_path / "rig_info" / "tube.txt",
        "explicit": tmp_path / "elsewhere" / "my_rig.txt",
    }[layout]
    rig.parent.mkdir(exist_ok=True)
    save_character(tube, rig, obj_path=tmp_path / "copy.obj")
    out = tmp_path / "tube.glb"
    extra = ["--rig", str(rig)] if layout == "explicit" else []
    assert main(["skin", str(mesh), "-o", str(out), "--quiet", *extra]) == 0
    got = load_character(out)
    vertices, faces = read_obj(mesh)
    assert_same_rig(got, vertices, faces, tube.skeleton)
    # vertices at one position were skinned as one: a seam does not open when posed
    _, index = weld(got.mesh)
    for u in np.unique(index)[:50]:
        rows = got.weights[index == u]
        np.testing.assert_allclose(rows, rows[:1].repeat(len(rows), axis=0), atol=1e-6)


def test_a_gltf_mesh_with_a_rignet_rig_uses_the_files_own_coordinates(tmp_path):
    tube = make_tube_character()
    mesh_file = tmp_path / "tube.glb"
    trimesh.Scene([trimesh.Trimesh(*_y_up(tube), process=False)]).export(mesh_file)  # y up
    y_up = tube.skeleton.with_joints(tube.skeleton.joints[:, [0, 2, 1]] * [1, 1, -1])
    rig = tmp_path / "tube_rig.txt"
    save_character(Character(trimesh.Trimesh(*_y_up(tube), process=False), y_up, tube.weights), rig)
    out = tmp_path / "out.glb"
    assert main(["skin", str(mesh_file), "-o", str(out), "--rig", str(rig), "--quiet"]) == 0
    got = load_character(out)
    np.testing.assert_allclose(got.skeleton.joints, tube.skeleton.joints, atol=1e-6)
    np.testing.assert_allclose(got.vertices, tube.vertices, atol=1e-6)


def _y_up(character: Character):
    """Vertices and faces with z up turned into glTF's y up ((x, y, z) -> (x, z, -y))."""
    v = character.vertices
    return np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1), character.mesh.faces


# ---------------------------------------------------------------------------- glTF skeletons
def _drop_skinning(doc) -> None:
    """No JOINTS_n/WEIGHTS_n on the primitive, no skin on the mesh node."""
    attributes = doc.meshes[0].primitives[0].attributes
    for name in list(vars(attributes)):
        if name.startswith(("JOINTS_", "WEIGHTS_")):
            setattr(attributes, name, None)
    doc.nodes[0].skin = None


def unskinned_gltf(character: Character, path: Path, keep_skin: bool) -> Path:
    """The character's glTF with no skinned primitive: the skin kept in ``skins`` but used by
    no mesh (``keep_skin``), or removed, leaving a plain node hierarchy beside the mesh."""
    doc = gltf_document(character)
    _drop_skinning(doc)
    if not keep_skin:
        doc.skins = []
    doc.save_binary(str(path))
    return path


@pytest.mark.parametrize(("keep_skin", "source"), [(True, "skin"), (False, "node hierarchy")])
def test_a_gltf_skeleton_without_weights_is_skinned(keep_skin, source, tmp_path, capsys):
    tube = make_tube_character()
    path = unskinned_gltf(tube, tmp_path / "tube.glb", keep_skin)
    found = load_gltf_skeleton(path)
    assert found.source == source
    out = tmp_path / "out.glb"
    assert main(["skin", str(path), "-o", str(out), "--quiet"]) == 0
    assert f"the file's {source}" in capsys.readouterr().out
    assert_same_rig(load_character(out), tube.vertices, tube.mesh.faces, tube.skeleton)


# ---------------------------------------------------------------------------- real rigs
@pytest.fixture(scope="module")
def real_rig_outputs(tmp_path_factory):
    """Every real rig skinned by the command: (input, output) paths."""
    root = real_rigs_dir()
    if root is None:
        pytest.skip("../shared/real_rigs is absent: real-rig tests need the shared folder")
    folder = tmp_path_factory.mktemp("real_rigs")
    pairs = []
    for name in REAL_RIGS:
        out = folder / f"{rig_id(root / name)}.glb"
        assert main(["skin", str(root / name), "-o", str(out), "--quiet"]) == 0, name
        pairs.append((root / name, out))
    return pairs


@pytest.mark.real_rigs
def test_every_real_rig_is_skinned_on_its_own_skeleton(real_rig_outputs):
    for source, out in real_rig_outputs:
        artist, got = load_character(source), load_character(out)
        assert_same_rig(got, artist.vertices, artist.mesh.faces, artist.skeleton)


@pytest.mark.real_rigs
def test_skinned_real_rigs_pass_the_khronos_validator(real_rig_outputs):
    reason = validator_available()
    if reason is not None:
        pytest.skip(f"Khronos glTF validator unavailable: {reason}")
    for _, out in real_rig_outputs:
        issues = validate_gltf(out)["issues"]
        assert issues["numErrors"] == 0, (out.name, issues["messages"])


@pytest.mark.real_rigs
def test_skinned_real_rigs_import_in_blender(real_rig_outputs):
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"Blender tests need .venv-blender: {reason}")
    outputs = [out for _, out in real_rig_outputs]
    for report, out in zip(inspect_many_in_blender(outputs), outputs, strict=True):
        assert_blender_imports(report, load_character(out))


# ---------------------------------------------------------------------------- bad input
def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _tube_obj(folder: Path, rig_text: str | None = None, mesh_text: str | None = None) -> Path:
    """The tube as an OBJ, with ``rig_text`` (default: its own rig) as ``tube_rig.txt``."""
    tube = make_tube_character()
    mesh = folder / "tube.obj"
    if mesh_text is None:
        write_obj(mesh, tube.vertices, tube.mesh.faces)
    else:
        mesh.write_text(mesh_text)
    rig = folder / "tube_rig.txt"
    save_character(tube, rig, obj_path=folder / "scratch.obj")
    (folder / "scratch.obj").unlink()
    if rig_text is not None:
        rig.write_text(rig_text)
    return mesh


def _rig(joints: dict[str, tuple], root: str, hier: list[tuple[str, str]]) -> str:
    lines = [f"joints {n} {x} {y} {z}" for n, (x, y, z) in joints.items()]
    lines.append(f"root {root}")
    lines += [f"hier {p} {c}" for p, c in hier]
    return "\n".join(lines) + "\n"


CHAIN = {"a": (0, 0, 0.1), "b": (0, 0, 0.5), "c": (0, 0, 0.9)}


def _two_node_trees(folder: Path) -> Path:
    import pygltflib

    doc = gltf_document(make_tube_character())
    _drop_skinning(doc)
    doc.skins = []
    doc.nodes += [
        pygltflib.Node(name="lamp_rig", children=[len(doc.nodes) + 1]),
        pygltflib.Node(name="lamp", translation=[0.0, 0.5, 0.0]),
    ]
    doc.scenes[0].nodes.append(len(doc.nodes) - 2)
    path = folder / "two_trees.glb"
    doc.save_binary(str(path))
    return path


BAD_INPUTS = {
    "missing": (lambda d: d / "nothing.glb", "no such file"),
    "unsupported": (lambda d: _write(d / "mesh.fbx", "FBX"), "unsupported mesh format"),
    "gltf_without_skeleton": (
        lambda d: (trimesh.creation.box().export(d / "box.glb"), d / "box.glb")[1],
        "no skeleton",
    ),
    "obj_without_rig": (
        lambda d: (trimesh.creation.box().export(d / "box.obj"), d / "box.obj")[1],
        "no skeleton: the mesh file holds none; give its RigNet rig_info with --rig",
    ),
    "two_node_trees": (_two_node_trees, "2 node trees could each be the skeleton"),
    "skeleton_outside_the_mesh": (
        lambda d: _tube_obj(
            d,
            _rig(
                {k: (x, y, 100 * z) for k, (x, y, z) in CHAIN.items()},
                "a",
                [("a", "b"), ("b", "c")],
            ),
        ),
        "the skeleton does not fit the mesh: joint 'c' lies",
    ),
    "nan_vertex": (
        lambda d: _tube_obj(
            d, mesh_text="v 0 0 0\nv 1 0 0\nv 0 nan 1\nv 0 1 0\nf 1 2 3\nf 1 3 4\n"
        ),
        "vertex 2 has a non-finite coordinate",
    ),
    "nan_joint": (
        lambda d: _tube_obj(
            d, _rig({**CHAIN, "b": (0, "nan", 0.5)}, "a", [("a", "b"), ("b", "c")])
        ),
        "joint 1 has a non-finite coordinate",
    ),
    "nan_gltf_vertex": (
        lambda d: _nan_glb(d),  # noqa: PLW0108 (_nan_glb is defined below the table)
        "non-finite position",
    ),
    "unknown_joint": (
        lambda d: _tube_obj(d, _rig(CHAIN, "a", [("a", "b"), ("b", "hand")])),
        "hier names unknown joint 'hand'",
    ),
    "cyclic": (
        lambda d: _tube_obj(d, _rig(CHAIN, "a", [("c", "b"), ("b", "c")])),
        "lies on a cycle of parents",
    ),
    "missing_rig": (_tube_obj, "no such file"),
}


#: Cases whose error names the rig_info rather than the mesh.
RIG_ERRORS = {
    "nan_joint": "tube_rig.txt",
    "unknown_joint": "tube_rig.txt",
    "cyclic": "tube_rig.txt",
    "missing_rig": "no_rig.txt",
}


def _nan_glb(folder: Path) -> Path:
    tube = make_tube_character()
    doc = gltf_document(tube)
    blob = bytearray(doc.binary_blob())
    accessor = doc.accessors[doc.meshes[0].primitives[0].attributes.POSITION]
    start = (doc.bufferViews[accessor.bufferView].byteOffset or 0) + (accessor.byteOffset or 0)
    blob[start + 12 : start + 16] = np.float32(np.nan).tobytes()  # x of vertex 1
    doc.set_binary_blob(bytes(blob))
    path = folder / "nan.glb"
    doc.save_binary(str(path))
    return path


def _run_fails(argv, capsys, match: str) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("autoconnect-lite skin: error: "), lines[0]
    assert match in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_one_line_and_leaves_no_file(case, tmp_path, capsys):
    make, match = BAD_INPUTS[case]
    source = make(tmp_path)
    out = tmp_path / "out" / "skinned.glb"
    out.parent.mkdir()
    extra = ["--rig", str(tmp_path / "no_rig.txt")] if case == "missing_rig" else []
    line = _run_fails(["skin", str(source), "-o", str(out), "--quiet", *extra], capsys, match)
    named = RIG_ERRORS.get(case, source.name)
    assert named in line
    assert list(out.parent.iterdir()) == []


def test_a_skeleton_a_little_outside_its_mesh_is_accepted(tmp_path):
    """A root joint at the feet, a little below the mesh, as rigs often have."""
    low = {**CHAIN, "a": (0, 0, -0.2)}  # 0.2 below a tube 1 tall
    mesh = _tube_obj(tmp_path, _rig(low, "a", [("a", "b"), ("b", "c")]))
    assert main(["skin", str(mesh), "-o", str(tmp_path / "out.glb"), "--quiet"]) == 0


def test_output_problems_are_refused_before_skinning(tmp_path, capsys, monkeypatch):
    from autoconnect_lite import rigging

    def refuse(*args, **kwargs):
        raise AssertionError("skin_mesh ran although the output could not be written")

    monkeypatch.setattr(rigging, "skin_mesh", refuse)
    mesh = _tube_obj(tmp_path)
    _run_fails(["skin", str(mesh), "-o", str(tmp_path / "out.usd")], capsys, "must end in .glb")
    _run_fails(
        ["skin", str(mesh), "-o", str(tmp_path / "no" / "out.glb")], capsys, "does not exist"
    )
    glb = tmp_path / "tube.glb"
    save_character(make_tube_character(), glb)
    _run_fails(["skin", str(glb), "-o", str(glb)], capsys, "would overwrite the input")
    _run_fails(
        ["skin", str(mesh), "-o", str(tmp_path / "o.glb"), "--threads", "0"],
        capsys,
        "--threads must be",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tube.glb", "tube.obj", "tube_rig.txt"]


def test_a_wrong_checkpoint_is_one_line(tmp_path, capsys):
    mesh = _tube_obj(tmp_path)
    _run_fails(
        [
            "skin",
            str(mesh),
            "-o",
            str(tmp_path / "o.glb"),
            "--checkpoint",
            str(tmp_path),
            "--quiet",
        ],
        capsys,
        str(tmp_path),
    )
    assert not (tmp_path / "o.glb").exists()


# ---------------------------------------------------------------------------- helpers
def test_weld_maps_every_vertex_to_its_position():
    tube = split_tube()
    welded, index = weld(tube.mesh)
    assert len(welded.vertices) == len(make_tube_character().vertices)
    np.testing.assert_array_equal(welded.vertices[index], tube.vertices)
    np.testing.assert_array_equal(index[tube.mesh.faces], welded.faces)
    assert welded.is_watertight


def test_inverse_distance_keeps_the_k_nearest_handles_closest_heaviest():
    tube = make_tube_character(n_joints=8)
    v, sk = tube.vertices, tube.skeleton
    w = inverse_distance_weights(v, sk, k=3, power=4)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    assert ((w > 0).sum(axis=1) == 3).all()
    d = euclidean_distances(v, sk)
    nearest = np.argsort(d, axis=1)[:, :3]
    assert (np.take_along_axis(w, nearest, axis=1) > 0).all()
    rows = np.arange(len(v))
    assert (w[rows, nearest[:, 0]] >= w[rows, nearest[:, 1]]).all()
    sharper = inverse_distance_weights(v, sk, k=3, power=8)
    assert (sharper.max(axis=1) >= w.max(axis=1) - 1e-12).all()
    with pytest.raises(ValueError, match="power"):
        inverse_distance_weights(v, sk, power=0)


# ---------------------------------------------------------------------------- artists' weights
@pytest.mark.real_rigs
def test_evaluate_skin_real_rigs_scores_every_method_on_every_rig(real_rigs, tmp_path, capsys):
    files = [real_rigs / "RiggedSimple.glb", real_rigs / "RiggedFigure" / "RiggedFigure.gltf"]
    out = tmp_path / "real.json"
    argv = ["evaluate-skin", "--real-rigs", *map(str, files), "--json", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    result = json.loads(out.read_text())
    names = ["skinning_heat (geodesic)", "skinning (geodesic)", "skinning_knn (knn)"]
    names += ["inverse distance (k=6, power 4)"]
    names += ["bone heat"] + (["blender automatic weights"] if blender_available() is None else [])
    assert list(result["methods"]) == names
    assert result["rigs"] == [str(f) for f in files]
    for name in names:
        assert name in printed
        method = result["methods"][name]
        assert list(method["rigs"]) == ["RiggedSimple", "RiggedFigure"]
        for values in method["rigs"].values():
            assert set(values) == {"precision", "recall", "avg_l1", "avg_dist"}
            assert 0 <= values["precision"] <= 1 and 0 <= values["recall"] <= 1
            assert 0 <= values["avg_l1"] <= 2 and values["avg_dist"] >= 0
        for key, mean in method["mean"].items():
            assert mean == pytest.approx(np.mean([v[key] for v in method["rigs"].values()]))
    # the baseline's row is the library's inverse distance scored on the artist's rig
    artist, _ = load_character(files[0]).normalized()
    want = skinning_metrics(
        inverse_distance_weights(artist.vertices, artist.skeleton),
        artist.weights,
        artist.vertices,
        artist.skeleton,
    ).as_dict()
    assert result["methods"][names[3]]["rigs"]["RiggedSimple"] == pytest.approx(want)
    assert result["methods"][names[0]]["checkpoint"] == "data_samples/checkpoints/skinning_heat"
    assert result["methods"][names[1]]["checkpoint"] == "data_samples/checkpoints/skinning"


def test_evaluate_skin_real_rigs_without_the_shared_folder_says_so(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("AUTOCONNECT_SHARED", str(tmp_path / "absent"))
    _run_fails_command(["evaluate-skin", "--real-rigs"], capsys, "../shared/real_rigs")


def test_evaluate_skin_on_the_zoo_takes_one_checkpoint(capsys):
    ckpt = str(checkpoint_dir("skinning"))
    argv = ["evaluate-skin", "--checkpoint", ckpt, "--checkpoint", ckpt, "--count", "1"]
    _run_fails_command(argv, capsys, "one --checkpoint at a time")


def _run_fails_command(argv, capsys, match: str) -> None:
    assert main(argv) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if line.strip()]
    assert len(err) == 1 and match in err[0], err


@pytest.mark.real_rigs
def test_evaluate_skin_real_rigs_scores_the_checkpoints_it_is_given(real_rigs, tmp_path, capsys):
    out = tmp_path / "real.json"
    knn = str(checkpoint_dir("skinning_knn"))
    rig = str(real_rigs / "RiggedSimple.glb")
    argv = ["evaluate-skin", "--real-rigs", rig, "--checkpoint", knn, "--json", str(out)]
    assert main([*argv, "--baseline", "inverse_distance"]) == 0
    assert list(json.loads(out.read_text())["methods"]) == [
        "skinning_knn (knn)",
        "inverse distance (k=6, power 4)",
    ]
    capsys.readouterr()
    argv = ["evaluate-skin", "--real-rigs", rig, "--checkpoint", knn, "--checkpoint", knn]
    _run_fails_command(argv, capsys, "two checkpoints would both be called 'skinning_knn (knn)'")
