"""A real motion clip on a zoo character: ``autoconnect-lite animate`` (DESIGN §10).

CesiumMan's walk and the Knight's ``Walking_A`` play on a zoo biped, the Fox's walk on a
zoo quadruped. The written glTF must pass the Khronos validator, and its animation, read
back with the library's own clip reader, must put every joint where the retargeting
said; its FBX, re-imported by Blender, must hold the same bones, names, weights and an
action. A clip on a character of another kind, an unknown animation and a skeleton no
map fits fail in one line, leaving no file.
"""

from __future__ import annotations

import numpy as np
import pygltflib
import pytest
from conftest import make_tube_character
from scipy.spatial.transform import Rotation

from autoconnect_lite.cli import main
from autoconnect_lite.commands.animate import parse_clip
from autoconnect_lite.io import load_character, save_character, validate_gltf, validator_available
from autoconnect_lite.io.blender import blender_available, inspect_in_blender
from autoconnect_lite.io.gltf_animation import animation_names, load_clip
from autoconnect_lite.io.gltf_save import gltf_document
from autoconnect_lite.paths import real_rigs_dir
from autoconnect_lite.rigging.naming import find_bone_map
from autoconnect_lite.rigging.retarget import RetargetError, retarget
from autoconnect_lite.zoo import make_character

#: Zoo characters (training seeds) that play the clips: a biped standing, a quadruped.
BIPED, QUADRUPED = ("biped", 3), ("quadruped", 3)


def _real(name: str):
    folder = real_rigs_dir()
    if folder is None or not (folder / name).is_file():
        pytest.skip(f"{name} not found: run `autoconnect-lite fetch-real-rigs`")
    return folder / name


@pytest.fixture(scope="module")
def zoo_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("animate")
    files = {}
    for family, seed in (BIPED, QUADRUPED, ("snake", 0)):
        files[family] = save_character(make_character(family, seed), folder / f"{family}.glb")
    return folder, files


def _animate(capsys, *argv) -> tuple[int, str, str]:
    code = main(["animate", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_parse_clip_splits_the_animation_name():
    assert parse_clip("a/Knight.glb:Walking_A") == (parse_clip("a/Knight.glb")[0], "Walking_A")
    assert parse_clip("C:/rigs/Fox.GLB:Walk")[1] == "Walk"
    assert parse_clip("Fox.glb")[1] is None


def test_self_retargeting_reproduces_the_clip():
    """CesiumMan's walk retargeted onto CesiumMan puts every joint where the clip does
    (within the 4 mm its own non-rigid key translations leave)."""
    source, clip = load_clip(_real("CesiumMan.glb"))
    bone_map = find_bone_map(source.skeleton)
    moved = retarget(source, bone_map, source, bone_map, clip)
    joints = np.stack([moved.posed_joints(source, t) for t in range(moved.n_frames)])
    np.testing.assert_allclose(joints, clip.positions, atol=5e-3)
    assert np.ptp(clip.positions, axis=0).max() > 0.2  # and the clip does move


@pytest.mark.parametrize(
    ("name", "animation", "n_frames"),
    [("CesiumMan.glb", None, 60), ("KayKit_Knight.glb", "Walking_A", 33)],
)
def test_a_zoo_biped_walks_with_a_real_clip(zoo_files, tmp_path, capsys, name, animation, n_frames):
    _, files = zoo_files
    real = _real(name)
    out = tmp_path / "walk.glb"
    clip = f"{real}:{animation}" if animation else str(real)
    code, stdout, err = _animate(capsys, files["biped"], "--clip", clip, "-o", out)
    assert code == 0, err
    assert f"{n_frames} frames" in stdout and "humanoid map" in stdout
    character = load_character(out)
    played, read = load_clip(out)
    assert read.n_frames == n_frames and animation_names(out) == ["animation"]
    # the feet swing forward and back by a good part of the character's size
    sk = character.skeleton
    bone_map = find_bone_map(sk)
    for foot in ("leftFoot", "rightFoot"):
        stride = np.ptp(read.positions[:, bone_map.bones[foot]], axis=0)
        assert np.linalg.norm(stride) > 0.1, f"{foot} moves {stride}"
    # the file's animation is the retargeting's, joint by joint
    source, source_clip = load_clip(real, animation)
    moved = retarget(character, bone_map, source, find_bone_map(source.skeleton), source_clip)
    expected = np.stack([moved.posed_joints(character, t) for t in range(moved.n_frames)])
    np.testing.assert_allclose(read.positions, expected, atol=1e-4)
    assert played.skeleton.names == sk.names
    reason = validator_available()
    if reason is None:
        issues = validate_gltf(out)["issues"]
        assert issues["numErrors"] == 0, issues["messages"]


def test_a_zoo_quadruped_trots_with_the_foxs_walk(zoo_files, tmp_path, capsys):
    _, files = zoo_files
    out = tmp_path / "trot.glb"
    code, stdout, err = _animate(
        capsys, files["quadruped"], "--clip", f"{_real('Fox.glb')}:Walk", "-o", out
    )
    assert code == 0, err
    assert "quadruped map" in stdout
    _, read = load_clip(out)
    bone_map = find_bone_map(load_character(out).skeleton)
    for leg in ("leftFrontFoot", "rightHindFoot"):
        assert np.linalg.norm(np.ptp(read.positions[:, bone_map.bones[leg]], axis=0)) > 0.05
    if validator_available() is None:
        assert validate_gltf(out)["issues"]["numErrors"] == 0


def test_honest_errors_leave_no_file(zoo_files, tmp_path, capsys):
    _, files = zoo_files
    out = tmp_path / "x.glb"
    fox, man = _real("Fox.glb"), _real("CesiumMan.glb")
    code, _, err = _animate(capsys, files["quadruped"], "--clip", f"{fox}:Dance", "-o", out)
    assert code == 2 and "no animation 'Dance'" in err and "Survey, Walk, Run" in err
    code, _, err = _animate(capsys, files["quadruped"], "--clip", man, "-o", out)
    assert code == 2 and "quadruped map" in err and "humanoid map" in err
    code, _, err = _animate(capsys, files["snake"], "--clip", man, "-o", out)
    assert code == 2 and "no humanoid or quadruped bone map fits" in err
    code, _, err = _animate(capsys, files["biped"], "--clip", files["biped"], "-o", out)
    assert code == 2 and "has no animation" in err
    code, _, err = _animate(capsys, files["biped"], "--clip", man, "-o", tmp_path / "x.obj")
    assert code == 2 and ".fbx" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_retarget_refuses_maps_of_different_kinds():
    biped, quadruped = make_character(*BIPED), make_character(*QUADRUPED)
    _, clip = load_clip(_real("CesiumMan.glb"))
    with pytest.raises(RetargetError, match="of its own kind"):
        retarget(
            quadruped,
            find_bone_map(quadruped.skeleton),
            biped,
            find_bone_map(biped.skeleton),
            clip,
        )


def test_fbx_keeps_bones_names_weights_and_the_action(zoo_files, tmp_path, capsys):
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"FBX tests need .venv-blender: {reason}")
    _, files = zoo_files
    out = tmp_path / "walk.fbx"
    code, _, err = _animate(capsys, files["biped"], "--clip", _real("CesiumMan.glb"), "-o", out)
    assert code == 0, err
    character = load_character(files["biped"])
    sk = character.skeleton
    report = inspect_in_blender(out, geometry=True)
    (armature,) = report["armatures"]
    (mesh,) = report["meshes"]
    bones = {b["name"]: b for b in armature["bones"]}
    assert sorted(bones) == sorted(sk.names)
    assert [bones[n]["parent"] for n in sk.names] == [
        sk.names[p] if p >= 0 else None for p in sk.parents
    ]
    heads = np.array([bones[n]["head"] for n in sk.names])
    np.testing.assert_allclose(heads, sk.joints, atol=1e-4)
    weights = np.zeros((mesh["vertex_count"], sk.n_joints))
    for group in mesh["vertex_groups"]:
        weights[group["indices"], sk.names.index(group["name"])] = group["weights"]
    np.testing.assert_allclose(weights, character.weights, atol=1e-4)
    assert armature["action"] is not None
    start, end = armature["action"]["frame_range"]
    assert end - start >= 59 * report["scene_fps"] / 30 - 1


def test_a_real_humanoid_mesh_rigged_by_rig_walks_with_the_knights_clip(tmp_path, capsys):
    """CesiumMan's bare mesh through ``rig`` (its own rig ignored): the humanoid map fits
    the predicted skeleton, and the Knight's ``Walking_A`` moves its feet."""
    rigged = tmp_path / "cesium_rigged.glb"
    assert main(["rig", str(_real("CesiumMan.glb")), "-o", str(rigged), "--quiet"]) == 0
    assert "names: the humanoid map" in capsys.readouterr().out
    out = tmp_path / "cesium_walk.glb"
    clip = f"{_real('KayKit_Knight.glb')}:Walking_A"
    code, _, err = _animate(capsys, rigged, "--clip", clip, "-o", out)
    assert code == 0, err
    character = load_character(out)
    bone_map = find_bone_map(character.skeleton)
    assert bone_map.facing_from == "names"  # rig wrote the map's names into the file
    _, read = load_clip(out)
    height = np.ptp(character.vertices[:, 2])
    for foot in ("leftFoot", "rightFoot"):
        swing = np.ptp(read.positions[:, bone_map.bones[foot]] @ bone_map.forward)
        assert swing > 0.1 * height, f"{foot} swings {swing:.3f} of a {height:.2f} m character"
    if validator_available() is None:
        assert validate_gltf(out)["issues"]["numErrors"] == 0


def test_blender_plays_the_animated_glb_as_the_retargeting_poses_it(zoo_files, tmp_path, capsys):
    """Blender's glTF importer maps our frame 15 (0.5 s at 30 fps) to its scene frame 12
    (24 fps); there its bones' heads are the retargeted joints (z up, as ours)."""
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"Blender tests need .venv-blender: {reason}")
    _, files = zoo_files
    man = _real("CesiumMan.glb")
    out = tmp_path / "walk.glb"
    code, _, err = _animate(capsys, files["biped"], "--clip", man, "-o", out)
    assert code == 0, err
    character = load_character(out)
    source, clip = load_clip(man)
    bone_map = find_bone_map(character.skeleton)
    moved = retarget(character, bone_map, source, find_bone_map(source.skeleton), clip)
    report = inspect_in_blender(out, pose_frames=[12])
    (armature,) = report["armatures"]
    assert armature["action"] is not None
    heads = report["poses"][0]["bone_heads"][armature["name"]]
    expected = moved.posed_joints(character, 15)
    blender = np.array([heads[n] for n in character.skeleton.names])
    np.testing.assert_allclose(blender, expected, atol=1e-4)


def _two_key_file(tmp_path, interpolation: str):
    """The path of a tube whose second joint turns 90° about x between two keys 1 s apart,
    saved with ``interpolation`` (CUBICSPLINE: zero tangents)."""
    tube = make_tube_character()
    turn = np.tile(np.eye(3), (2, tube.skeleton.n_joints, 1, 1))
    turn[1, 1] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    gltf = gltf_document(tube, animation=turn, fps=1.0)
    blob = bytearray(gltf.binary_blob())
    animation = gltf.animations[0]
    sampler = animation.samplers[animation.channels[1].sampler]
    sampler.interpolation = interpolation
    if interpolation == "CUBICSPLINE":  # [in-tangent, value, out-tangent] per key
        values = np.frombuffer(
            bytes(blob),
            np.float32,
            8,
            gltf.bufferViews[gltf.accessors[sampler.output].bufferView].byteOffset,
        ).reshape(2, 4)
        triplets = np.stack([np.zeros_like(values), values, np.zeros_like(values)], axis=1)
        raw = triplets.astype(np.float32).tobytes()
        gltf.bufferViews.append(
            pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(raw))
        )
        blob += raw
        gltf.accessors.append(
            pygltflib.Accessor(
                bufferView=len(gltf.bufferViews) - 1, componentType=5126, count=6, type="VEC4"
            )
        )
        sampler.output = len(gltf.accessors) - 1
    gltf.buffers[0].byteLength = len(blob)
    gltf.set_binary_blob(bytes(blob))
    path = tmp_path / f"{interpolation.lower()}.glb"
    gltf.save_binary(str(path))
    return path


@pytest.mark.parametrize(
    ("interpolation", "angle_at_half"), [("LINEAR", 45.0), ("STEP", 0.0), ("CUBICSPLINE", 45.0)]
)
def test_clip_sampling_follows_the_samplers_interpolation(tmp_path, interpolation, angle_at_half):
    """Half-way between the keys: slerp turns 45°, STEP keeps the first key, a cubic
    spline with zero tangents is symmetric, so it also turns 45°."""
    _, clip = load_clip(_two_key_file(tmp_path, interpolation), fps=2.0)
    assert clip.n_frames == 3
    angles = Rotation.from_matrix(clip.rotations[:, 1]).magnitude() * 180 / np.pi
    np.testing.assert_allclose(angles, [0.0, angle_at_half, 90.0], atol=1e-3)
