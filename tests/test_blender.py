"""Blender imports the course's exports right (real tools accept the output).

Zoo characters are saved with ``save_character`` and opened by Blender's own glTF importer
(PyPI ``bpy`` in ``.venv-blender``, one Blender process for all files). What Blender
built must be the character: one armature, one bone per joint with the joint's name,
parent and position (Blender converts glTF's y up back to z up), one mesh skinned by that
armature with our vertices, a vertex group holding each weighted joint's weights, and the
animation's frames posing bones and mesh as our linear blend skinning does.

Without ``.venv-blender`` these tests skip, saying that ``make blender-env`` creates it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import make_tube_character

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.io import blender as blender_module
from autoconnect_lite.io import save_character
from autoconnect_lite.io.blender import (
    BlenderImportError,
    BlenderUnavailable,
    blender_available,
    blender_python,
    inspect_in_blender,
    inspect_many_in_blender,
)
from autoconnect_lite.lbs import linear_blend_skinning, posed_joints, swing_animation
from autoconnect_lite.zoo import make_character

#: (family, seed) of the zoo characters exported; seeds from the training split.
ZOO_CASES = [("biped", 3), ("quadruped", 11), ("bird", 4), ("spider", 5)]
#: The animated character, its frame count and frame rate (not Blender's 24 fps, so the
#: test sees the importer map time to frames).
ANIMATED, N_FRAMES, FPS = "spider", 10, 12.0
#: Blender's frame rate for a new scene; our frame k lands on scene frame k * 24 / FPS.
SCENE_FPS = 24.0
#: Our frames posed in Blender, and the scene frames they land on.
POSED_FRAMES = [0, 3, 9]
SCENE_FRAMES = [int(k * SCENE_FPS / FPS) for k in POSED_FRAMES]
#: Exported positions are float32: coordinates of unit-scale characters agree to 1e-6.
ATOL = 1e-6


@dataclass
class Exported:
    """A character, the file it was saved to, its animation and what Blender reported."""

    character: Character
    path: Path
    animation: np.ndarray | None
    report: dict


def _require_blender() -> None:
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"Blender tests need .venv-blender: {reason}")


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> dict[str, Exported]:
    """Every zoo case saved as .glb, plus a tube with a vertex in no face and a weightless
    joint saved as .gltf, all inspected by one Blender process."""
    _require_blender()
    folder = tmp_path_factory.mktemp("blender")
    cases: dict[str, tuple[Character, Path, np.ndarray | None]] = {}
    for family, seed in ZOO_CASES:
        character = make_character(family, seed)
        animation = (
            swing_animation(character.skeleton, n_frames=N_FRAMES, seed=seed)
            if family == ANIMATED
            else None
        )
        path = folder / f"{family}_{seed}.glb"
        save_character(character, path, animation=animation, fps=FPS)
        cases[family] = (character, path, animation)
    loose = _tube_with_loose_vertex()
    cases["loose_tube"] = (loose, folder / "loose_tube.gltf", None)
    save_character(loose, cases["loose_tube"][1])
    reports = inspect_many_in_blender(
        [path for _, path, _ in cases.values()], geometry=True, pose_frames=SCENE_FRAMES
    )
    return {
        key: Exported(character, path, animation, report)
        for (key, (character, path, animation)), report in zip(cases.items(), reports, strict=True)
    }


def _tube_with_loose_vertex() -> Character:
    """The tube character with one extra vertex that no face uses (weighted to the last
    joint) and one extra weightless leaf joint, ``tip``, above the last joint."""
    tube = make_tube_character()
    sk = tube.skeleton
    vertices = np.vstack([tube.vertices, [[0.5, 0.5, 0.5]]])
    weights = np.vstack([tube.weights, np.eye(sk.n_joints)[-1:]])
    weights = np.hstack([weights, np.zeros((len(weights), 1))])
    skeleton = Skeleton(
        np.vstack([sk.joints, sk.joints[-1] + [0.0, 0.0, 0.1]]),
        list(sk.parents) + [sk.n_joints - 1],
        list(sk.names) + ["tip"],
    )
    mesh = trimesh.Trimesh(vertices, tube.mesh.faces, process=False)
    return Character(mesh, skeleton, weights, family="tube")


def _only(items: list, what: str):
    assert len(items) == 1, f"expected exactly one {what}, Blender made {len(items)}"
    return items[0]


def _bones_in_joint_order(case: Exported) -> list[dict]:
    bones = {b["name"]: b for b in _only(case.report["armatures"], "armature")["bones"]}
    return [bones[name] for name in case.character.skeleton.names]


def _blender_weights(case: Exported) -> np.ndarray:
    """(V, J) weights read back from Blender's vertex groups (columns in joint order)."""
    mesh = _only(case.report["meshes"], "mesh")
    names = case.character.skeleton.names
    weights = np.zeros((mesh["vertex_count"], len(names)))
    for group in mesh["vertex_groups"]:
        weights[group["indices"], names.index(group["name"])] = group["weights"]
    return weights


zoo_keys = pytest.mark.parametrize("key", [family for family, _ in ZOO_CASES])
all_keys = pytest.mark.parametrize("key", [family for family, _ in ZOO_CASES] + ["loose_tube"])


@all_keys
def test_one_armature_skins_the_one_mesh(exported, key):
    report = exported[key].report
    armature = _only(report["armatures"], "armature")
    mesh = _only(report["meshes"], "mesh")
    assert mesh["armature"] == armature["name"]
    assert mesh["parent"] == armature["name"]


@all_keys
def test_one_bone_per_joint_with_the_joints_parent(exported, key):
    case = exported[key]
    sk = case.character.skeleton
    bones = _only(case.report["armatures"], "armature")["bones"]
    assert sorted(b["name"] for b in bones) == sorted(sk.names)
    parents = [b["parent"] for b in _bones_in_joint_order(case)]
    assert parents == [sk.names[p] if p >= 0 else None for p in sk.parents]


@all_keys
def test_bone_heads_are_the_z_up_joints(exported, key):
    case = exported[key]
    heads = np.array([b["head"] for b in _bones_in_joint_order(case)])
    np.testing.assert_allclose(heads, case.character.skeleton.joints, rtol=0, atol=ATOL)


@zoo_keys
def test_vertex_groups_hold_the_weighted_joints_weights(exported, key):
    case = exported[key]
    sk = case.character.skeleton
    groups = _only(case.report["meshes"], "mesh")["vertex_groups"]
    # The importer makes a group for every joint of the skin, weightless ones included;
    # exactly the weighted joints' groups hold vertices.
    assert sorted(g["name"] for g in groups) == sorted(sk.names)
    weighted = {sk.names[j] for j in np.flatnonzero((case.character.weights > 0).any(axis=0))}
    assert {g["name"] for g in groups if g["n_weighted"] > 0} == weighted
    np.testing.assert_allclose(_blender_weights(case), case.character.weights, atol=ATOL)


@zoo_keys
def test_mesh_has_our_vertices_in_our_order(exported, key):
    case = exported[key]
    mesh = _only(case.report["meshes"], "mesh")
    assert mesh["vertex_count"] == case.character.n_vertices
    assert mesh["face_count"] == len(case.character.mesh.faces)
    np.testing.assert_allclose(mesh["vertices"], case.character.vertices, rtol=0, atol=ATOL)


def test_weightless_joint_has_a_bone_and_an_empty_group(exported):
    case = exported["loose_tube"]
    assert "tip" in [b["name"] for b in _only(case.report["armatures"], "armature")["bones"]]
    groups = {g["name"]: g for g in _only(case.report["meshes"], "mesh")["vertex_groups"]}
    assert groups["tip"]["n_weighted"] == 0
    assert all(groups[n]["n_weighted"] > 0 for n in case.character.skeleton.names[:-1])


def test_vertices_in_no_face_are_dropped_the_rest_keep_their_order(exported):
    """Blender keeps the vertices that faces use, in order: a vertex count equals ours
    exactly when every vertex is in a face (as in every zoo mesh)."""
    case = exported["loose_tube"]
    mesh = _only(case.report["meshes"], "mesh")
    used = np.unique(case.character.mesh.faces)
    assert len(used) == case.character.n_vertices - 1
    assert mesh["vertex_count"] == len(used)
    np.testing.assert_allclose(mesh["vertices"], case.character.vertices[used], atol=ATOL)


def test_static_exports_have_no_animation(exported):
    for family, _ in ZOO_CASES:
        if family != ANIMATED:
            report = exported[family].report
            assert report["actions"] == []
            assert _only(report["armatures"], "armature")["action"] is None


def test_animation_frame_range(exported):
    report = exported[ANIMATED].report
    assert report["scene_fps"] == SCENE_FPS
    action = _only(report["actions"], "action")
    assert _only(report["armatures"], "armature")["action"]["name"] == action["name"]
    last = (N_FRAMES - 1) * SCENE_FPS / FPS  # frame t / FPS seconds -> scene frame
    np.testing.assert_allclose(action["frame_range"], [0.0, last])


def test_animation_poses_bones_and_mesh_as_our_skinning(exported):
    case = exported[ANIMATED]
    c = case.character
    armature = _only(case.report["armatures"], "armature")["name"]
    mesh = _only(case.report["meshes"], "mesh")["name"]
    poses = case.report["poses"]
    assert [p["frame"] for p in poses] == SCENE_FRAMES
    for frame, pose in zip(POSED_FRAMES, poses, strict=True):
        rotations = case.animation[frame]
        heads = np.array([pose["bone_heads"][armature][n] for n in c.skeleton.names])
        np.testing.assert_allclose(heads, posed_joints(c.skeleton, rotations), atol=ATOL)
        expected = linear_blend_skinning(c.vertices, c.skeleton, c.weights, rotations)
        np.testing.assert_allclose(pose["mesh_vertices"][mesh], expected, atol=ATOL)
    moved = np.abs(np.array(poses[1]["mesh_vertices"][mesh]) - c.vertices).max()
    assert moved > 0.01  # the frames really are posed


def test_import_failure_names_the_file(tmp_path, tube_character):
    _require_blender()
    good = tmp_path / "good.glb"
    save_character(tube_character, good)
    broken = tmp_path / "broken.glb"
    broken.write_bytes(good.read_bytes()[:200])  # a cut-off container
    with pytest.raises(BlenderImportError, match=r"broken\.glb"):
        inspect_many_in_blender([good, broken])


def test_inspect_in_blender_describes_one_file(tmp_path, tube_character):
    _require_blender()
    path = tmp_path / "tube.glb"
    save_character(tube_character, path)
    report = inspect_in_blender(path)
    assert report["path"] == str(path.resolve())
    mesh = _only(report["meshes"], "mesh")
    assert mesh["vertex_count"] == tube_character.n_vertices
    assert "vertices" not in mesh  # geometry only when asked for


def test_missing_file_is_reported_before_blender_starts(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nothing\.glb"):
        inspect_in_blender(tmp_path / "nothing.glb")


def test_missing_environment_says_make_blender_env(tmp_path, monkeypatch, tube_character):
    monkeypatch.delenv(blender_module.BLENDER_PYTHON_VAR, raising=False)
    monkeypatch.setattr(blender_module, "BLENDER_ENV", tmp_path / ".venv-blender")
    assert "make blender-env" in blender_available()
    path = tmp_path / "tube.glb"
    save_character(tube_character, path)
    with pytest.raises(BlenderUnavailable, match="make blender-env"):
        inspect_in_blender(path)


def test_override_must_be_an_executable(tmp_path, monkeypatch):
    not_python = tmp_path / "python"
    not_python.write_text("")
    monkeypatch.setenv(blender_module.BLENDER_PYTHON_VAR, str(not_python))
    with pytest.raises(BlenderUnavailable, match=blender_module.BLENDER_PYTHON_VAR):
        blender_python()
