"""File I/O: skinned glTF, RigNet rig_info + OBJ, MagicArticulate npz (DESIGN §1, §8)."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.io import (
    CharacterFileError,
    ValidatorUnavailable,
    load_character,
    save_character,
    validate_gltf,
    validator_available,
)
from autoconnect_lite.io import validate as validate_module
from autoconnect_lite.io.accessors import AccessorReader, load_buffers
from autoconnect_lite.io.gltf_load import parse_gltf_file
from autoconnect_lite.io.gltf_save import gltf_document
from autoconnect_lite.lbs import posed_joints, swing_animation

GLTF_SUFFIXES = (".glb", ".gltf")


# ---------------------------------------------------------------------- fixtures
def make_many_influence_character(n_joints: int = 8, max_influences: int = 6) -> Character:
    """A tube with a chain of ``n_joints`` joints whose vertices blend up to
    ``max_influences`` joints (Gaussian falloff along the axis), like the Zoo's weights."""
    mesh = trimesh.creation.capsule(height=0.8, radius=0.1, count=[12, 12])
    mesh.apply_translation([0, 0, 0.5 - mesh.bounds[:, 2].mean()])
    z = np.linspace(0.1, 0.9, n_joints)
    joints = np.stack([0.02 * np.sin(np.arange(n_joints)), np.zeros(n_joints), z], axis=1)
    skeleton = Skeleton(
        joints, [-1] + list(range(n_joints - 1)), [f"j{i}" for i in range(n_joints)]
    )
    d = np.abs(mesh.vertices[:, 2:3] - z[None, :])
    w = np.exp(-((d / 0.12) ** 2))
    cut = np.sort(w, axis=1)[:, -max_influences][:, None]
    w = np.where(w >= cut, w, 0.0)
    return Character(mesh, skeleton, w / w.sum(axis=1, keepdims=True), family="six-way")


@pytest.fixture
def many_influence_character() -> Character:
    return make_many_influence_character()


@pytest.fixture
def needs_validator():
    reason = validator_available()
    if reason is not None:
        pytest.skip(f"Khronos glTF validator unavailable: {reason}")


def assert_same_character(a: Character, b: Character, vtol=1e-5, wtol=1e-6):
    assert a.n_vertices == b.n_vertices
    np.testing.assert_allclose(a.vertices, b.vertices, atol=vtol, rtol=0)
    np.testing.assert_array_equal(np.asarray(a.mesh.faces), np.asarray(b.mesh.faces))
    np.testing.assert_array_equal(a.skeleton.parents, b.skeleton.parents)
    np.testing.assert_allclose(a.skeleton.joints, b.skeleton.joints, atol=vtol, rtol=0)
    assert a.skeleton.names == b.skeleton.names
    np.testing.assert_allclose(a.weights, b.weights, atol=wtol, rtol=0)
    assert a.family == b.family


def glb_json(path) -> dict:
    data = path.read_bytes()
    (size,) = struct.unpack_from("<I", data, 12)
    return json.loads(data[20 : 20 + size])


# ---------------------------------------------------------------------- round trips
@pytest.mark.parametrize("suffix", GLTF_SUFFIXES)
def test_tube_round_trips_through_gltf(tube_character, tmp_path, suffix):
    path = save_character(tube_character, tmp_path / f"tube{suffix}")
    back = load_character(path)
    assert_same_character(tube_character, back)


@pytest.mark.parametrize("suffix", GLTF_SUFFIXES)
def test_more_than_four_influences_round_trip(many_influence_character, tmp_path, suffix):
    c = many_influence_character
    assert (c.weights > 0).sum(axis=1).max() == 6
    path = save_character(c, tmp_path / f"six{suffix}")
    back = load_character(path)
    assert_same_character(c, back)
    doc = glb_json(path) if suffix == ".glb" else json.loads(path.read_text())
    attributes = doc["meshes"][0]["primitives"][0]["attributes"]
    assert {"JOINTS_0", "WEIGHTS_0", "JOINTS_1", "WEIGHTS_1"} <= set(attributes)
    assert "JOINTS_2" not in attributes


def test_rignet_round_trip(many_influence_character, tmp_path):
    path = save_character(many_influence_character, tmp_path / "rig" / "model.txt")
    assert (tmp_path / "rig" / "model.obj").is_file()
    back = load_character(path)
    c = many_influence_character
    np.testing.assert_array_equal(back.vertices, c.vertices)
    np.testing.assert_array_equal(back.skeleton.joints, c.skeleton.joints)
    np.testing.assert_array_equal(back.skeleton.parents, c.skeleton.parents)
    np.testing.assert_allclose(back.weights, c.weights, atol=1e-12)
    assert back.skeleton.names == c.skeleton.names
    np.testing.assert_array_equal(np.asarray(back.mesh.faces), np.asarray(c.mesh.faces))


def test_rignet_finds_obj_in_rignet_layout_or_explicitly(tube_character, tmp_path):
    (tmp_path / "rig_info").mkdir()
    (tmp_path / "obj").mkdir()
    save_character(
        tube_character, tmp_path / "rig_info" / "7.txt", obj_path=tmp_path / "obj" / "7.obj"
    )
    assert load_character(tmp_path / "rig_info" / "7.txt").n_vertices == tube_character.n_vertices
    (tmp_path / "obj" / "7.obj").rename(tmp_path / "elsewhere.obj")
    with pytest.raises(CharacterFileError, match="no OBJ mesh found"):
        load_character(tmp_path / "rig_info" / "7.txt")
    back = load_character(tmp_path / "rig_info" / "7.txt", obj_path=tmp_path / "elsewhere.obj")
    assert back.n_vertices == tube_character.n_vertices


def test_npz_round_trip_without_pickle(many_influence_character, tmp_path):
    path = save_character(many_influence_character, tmp_path / "model.npz")
    with np.load(path, allow_pickle=False) as data:  # plain arrays only
        assert {"vertices", "faces", "joints", "bones", "root_index", "joint_names"} <= set(data)
    back = load_character(path)
    assert_same_character(many_influence_character, back, vtol=0, wtol=1e-12)


def articulation_xl_record(c: Character) -> dict:
    """One entry as Articulation-XL2.0 stores it (their save script's keys)."""
    rows, cols = np.nonzero(c.weights)
    return {
        "vertices": c.vertices.copy(),
        "faces": np.asarray(c.mesh.faces),
        "normals": np.asarray(c.mesh.vertex_normals),
        "joints": c.skeleton.joints.copy(),
        "bones": c.skeleton.bones,
        "root_index": c.skeleton.root,
        "uuid": "abc",
        "pc_w_norm": np.zeros((16, 6), np.float16),
        "joint_names": list(c.skeleton.names),
        "skinning_weights_value": c.weights[rows, cols],
        "skinning_weights_row": rows,
        "skinning_weights_col": cols,
        "skinning_weights_shape": c.weights.shape,
    }


def test_articulation_xl_collection_needs_explicit_allow_pickle(
    tube_character, many_influence_character, tmp_path
):
    path = tmp_path / "articulation_xlv2_test.npz"
    records = [
        articulation_xl_record(tube_character),
        articulation_xl_record(many_influence_character),
    ]
    np.savez_compressed(path, np.array(records, dtype=object))
    with pytest.raises(CharacterFileError, match="allow_pickle=True"):
        load_character(path)
    second = load_character(path, allow_pickle=True, entry=1)
    assert second.skeleton.names == many_influence_character.skeleton.names
    np.testing.assert_allclose(second.weights, many_influence_character.weights, atol=1e-12)
    with pytest.raises(CharacterFileError, match="entry 5 is out of range"):
        load_character(path, allow_pickle=True, entry=5)


def test_npz_missing_key_is_named(tube_character, tmp_path):
    record = articulation_xl_record(tube_character)
    del record["bones"], record["joint_names"], record["uuid"]
    np.savez(tmp_path / "m.npz", **{k: np.asarray(v) for k, v in record.items()})
    with pytest.raises(CharacterFileError, match="missing key 'bones'"):
        load_character(tmp_path / "m.npz")


# ---------------------------------------------------------------------- glTF details
def test_export_is_byte_deterministic(many_influence_character, tmp_path):
    anim = swing_animation(many_influence_character.skeleton, n_frames=6)
    for suffix in GLTF_SUFFIXES:
        a = save_character(many_influence_character, tmp_path / f"a{suffix}", animation=anim)
        b = save_character(many_influence_character, tmp_path / f"b{suffix}", animation=anim)
        assert a.read_bytes() == b.read_bytes()
    fresh = make_many_influence_character()
    c = save_character(fresh, tmp_path / "c.glb", animation=anim)
    assert c.read_bytes() == (tmp_path / "a.glb").read_bytes()


def test_export_structure_follows_the_contract(tube_character, tmp_path):
    path = save_character(tube_character, tmp_path / "t.glb")
    doc = glb_json(path)
    assert doc["asset"]["generator"] == "autoconnect-lite"
    sk = tube_character.skeleton
    skin = doc["skins"][0]
    names = [doc["nodes"][n]["name"] for n in skin["joints"]]
    assert names == list(sk.names)
    for n in skin["joints"]:
        assert set(doc["nodes"][n]) <= {"name", "translation", "children"}  # translation only
    gltf = parse_gltf_file(path)
    reader = AccessorReader(gltf, load_buffers(gltf, path), path)
    ibm = reader.read(skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
    # glTF frame: (x, y, z)_z-up -> (x, z, -y); inverse bind = T(-p)
    p = np.stack([sk.joints[:, 0], sk.joints[:, 2], -sk.joints[:, 1]], axis=1)
    np.testing.assert_allclose(ibm[:, :3, 3], -p, atol=1e-6)
    position = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    stored = reader.read(doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"])
    assert position["min"] == stored.min(axis=0).tolist()
    assert position["max"] == stored.max(axis=0).tolist()


def _node_world(doc, rotations):
    """World matrices of every node given per-node rotation quaternions (x, y, z, w)."""
    world = {}

    def visit(n, parent):
        local = np.eye(4)
        local[:3, 3] = doc["nodes"][n].get("translation", [0, 0, 0])
        if n in rotations:
            local[:3, :3] = Rotation.from_quat(rotations[n]).as_matrix()
        world[n] = parent @ local
        for c in doc["nodes"][n].get("children", []):
            visit(c, world[n])

    for n in doc["scenes"][0]["nodes"]:
        visit(n, np.eye(4))
    return world


def test_animation_channels_reproduce_lbs_poses(tube_character, tmp_path):
    sk = tube_character.skeleton
    anim = swing_animation(sk, amplitude_deg=40, n_frames=5, seed=3)
    path = save_character(tube_character, tmp_path / "anim.glb", animation=anim, fps=10)
    doc = glb_json(path)
    gltf = parse_gltf_file(path)
    reader = AccessorReader(gltf, load_buffers(gltf, path), path)
    (animation,) = doc["animations"]
    times = reader.read(animation["samplers"][0]["input"])[:, 0]
    np.testing.assert_allclose(times, np.arange(5) / 10, atol=1e-7)
    for frame in (0, 3):
        quats = {
            ch["target"]["node"]: reader.read(animation["samplers"][ch["sampler"]]["output"])[frame]
            for ch in animation["channels"]
        }
        assert all(ch["target"]["path"] == "rotation" for ch in animation["channels"])
        world = _node_world(doc, quats)
        got = np.stack([world[n][:3, 3] for n in doc["skins"][0]["joints"]])
        want = posed_joints(sk, anim[frame])
        np.testing.assert_allclose(
            got, np.stack([want[:, 0], want[:, 2], -want[:, 1]], 1), atol=1e-5
        )


def test_animation_must_be_rotations(tube_character, tmp_path):
    with pytest.raises(ValueError, match=r"\(T, J, 3, 3\)"):
        save_character(tube_character, tmp_path / "a.glb", animation=np.zeros((3, 2, 3, 3)))
    with pytest.raises(ValueError, match="rotation matrices"):
        save_character(tube_character, tmp_path / "a.glb", animation=np.ones((3, 4, 3, 3)))


def tube_document(character):
    """The JSON (a dict, to break at will) and the buffer of a saved character."""
    gltf = gltf_document(character, normals=False)
    return json.loads(gltf.gltf_to_json()), bytearray(gltf.binary_blob())


def write_glb(tmp_path, doc, blob, name="broken.glb"):
    """Exactly ``doc`` and ``blob`` in a GLB container (no library repacks a broken file)."""
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob = bytes(blob) + b"\x00" * (-len(blob) % 4)
    header = struct.pack("<4sII", b"glTF", 2, 28 + len(text) + len(blob))
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    chunks += struct.pack("<I4s", len(blob), b"BIN\x00") + blob
    path = tmp_path / name
    path.write_bytes(header + chunks)
    return path


def _attribute_bytes(doc, name):
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"][name]]
    view = doc["bufferViews"][acc["bufferView"]]
    return view["byteOffset"], acc["count"]


def _append_view(doc, blob, data: bytes, stride=None) -> int:
    """Append ``data`` to the buffer as a new buffer view; returns the view's index."""
    blob += b"\x00" * ((-len(blob)) % 4)
    view = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
    if stride:
        view["byteStride"] = stride
    doc["bufferViews"].append(view)
    blob += data
    doc["buffers"][0]["byteLength"] = len(blob)
    return len(doc["bufferViews"]) - 1


def _append_accessor(doc, blob, data: bytes, accessor: dict, stride=None) -> int:
    """Append ``data`` and an ``accessor`` reading it; returns the accessor's index."""
    view = _append_view(doc, blob, data, stride)
    doc["accessors"].append({**accessor, "bufferView": view})
    return len(doc["accessors"]) - 1


def test_strided_normalized_and_sparse_accessors(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    attrs = doc["meshes"][0]["primitives"][0]["attributes"]
    gltf = parse_gltf_file(write_glb(tmp_path, doc, blob, "plain.glb"))
    reader = AccessorReader(gltf, [bytes(blob)], tmp_path)
    positions = reader.read(attrs["POSITION"]).astype("<f4")
    weights = reader.read(attrs["WEIGHTS_0"])
    n = len(positions)
    # POSITION interleaved with 3 padding floats: byteStride 24
    interleaved = np.concatenate([positions, np.full((n, 3), 7.0, "<f4")], axis=1)
    pos_acc = dict(doc["accessors"][attrs["POSITION"]])
    attrs["POSITION"] = _append_accessor(doc, blob, interleaved.tobytes(), pos_acc, stride=24)
    # WEIGHTS_0 as normalized UNSIGNED_SHORT (rounded so that rows still sum to 1)
    q = np.round(weights * 65535).astype(np.int64)
    q[:, 0] += 65535 - q.sum(axis=1)
    attrs["WEIGHTS_0"] = _append_accessor(
        doc,
        blob,
        q.astype("<u2").tobytes(),
        {"componentType": 5123, "normalized": True, "count": n, "type": "VEC4"},
    )
    # a sparse block moving vertex 3 (and the same bounds, so the file stays consistent)
    moved = positions[3] * 0.5
    doc["accessors"][attrs["POSITION"]]["sparse"] = {
        "count": 1,
        "indices": {
            "bufferView": _append_view(doc, blob, struct.pack("<I", 3)),
            "componentType": 5125,
        },
        "values": {"bufferView": _append_view(doc, blob, moved.tobytes())},
    }
    c = load_character(write_glb(tmp_path, doc, blob, "tricky.glb"))
    expected = tube_character.vertices.copy()
    expected[3] *= 0.5
    np.testing.assert_allclose(c.vertices, expected, atol=1e-6)
    np.testing.assert_allclose(c.weights, tube_character.weights, atol=2e-5)


def test_several_skinned_meshes_merge_and_props_are_ignored(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    prim = doc["meshes"][0]["primitives"][0]
    doc["meshes"].append({"primitives": [dict(prim)]})  # a second skinned copy
    doc["meshes"].append(
        {
            "primitives": [
                {
                    "attributes": {"POSITION": prim["attributes"]["POSITION"]},
                    "indices": prim["indices"],
                }
            ]
        }
    )  # an unskinned prop
    doc["nodes"] += [{"mesh": 1, "skin": 0}, {"mesh": 2, "translation": [5, 5, 5]}]
    doc["scenes"][0]["nodes"] += [len(doc["nodes"]) - 2, len(doc["nodes"]) - 1]
    c = load_character(write_glb(tmp_path, doc, blob))
    v, f = tube_character.n_vertices, len(tube_character.mesh.faces)
    assert c.n_vertices == 2 * v and len(c.mesh.faces) == 2 * f
    np.testing.assert_array_equal(np.asarray(c.mesh.faces)[f:], np.asarray(c.mesh.faces)[:f] + v)
    np.testing.assert_allclose(c.vertices[v:], c.vertices[:v])


def test_own_exports_keep_weightless_leaf_joints(tube_character, tmp_path):
    w = tube_character.weights.copy()
    w[:, 2] += w[:, 3]  # the leaf joint 3 carries no weight
    w[:, 3] = 0
    c = Character(tube_character.mesh, tube_character.skeleton, w)
    back = load_character(save_character(c, tmp_path / "leaf.glb")).skeleton
    assert back.allclose(c.skeleton, atol=1e-6) and back.names == c.skeleton.names
    doc, blob = tube_document(c)
    assert doc["skins"][0]["extras"] == {"complete_skeleton": True}
    del doc["skins"][0]["extras"]  # a foreign file: only deforming joints are kept
    assert load_character(write_glb(tmp_path, doc, blob)).skeleton.names == c.skeleton.names[:3]


def test_only_deforming_joints_and_those_between_are_kept(tube_character, tmp_path):
    w = tube_character.weights.copy()
    w[:, 1] += w[:, 0]  # the root stops deforming ...
    w[:, 0] = 0
    w[:, 3] += w[:, 2]  # ... and so does joint 2, which lies between 1 and 3
    w[:, 2] = 0
    c = Character(tube_character.mesh, tube_character.skeleton, w)
    doc, blob = tube_document(c)
    del doc["skins"][0]["extras"]  # as in a foreign file
    doc["nodes"].append({"name": "ik_helper", "translation": [0.3, 0, 0]})  # a weightless helper
    doc["nodes"][1].setdefault("children", []).append(len(doc["nodes"]) - 1)
    doc["skins"][0]["joints"].append(len(doc["nodes"]) - 1)
    ibm = np.tile(np.eye(4), (5, 1, 1))
    ibm[:4, :3, 3] = [[-x, -z, y] for x, y, z in c.skeleton.joints]  # T(-p) in glTF axes
    ibm[4, :3, 3] = -np.add(doc["nodes"][1]["translation"], [0.3, 0, 0])
    doc["bufferViews"].append({"buffer": 0, "byteOffset": len(blob), "byteLength": 5 * 64})
    doc["accessors"].append(
        {
            "bufferView": len(doc["bufferViews"]) - 1,
            "componentType": 5126,
            "count": 5,
            "type": "MAT4",
        }
    )
    doc["skins"][0]["inverseBindMatrices"] = len(doc["accessors"]) - 1
    blob += ibm.transpose(0, 2, 1).astype("<f4").tobytes()
    doc["buffers"][0]["byteLength"] = len(blob)
    loaded = load_character(write_glb(tmp_path, doc, blob))
    assert loaded.skeleton.names == ("bone_1", "bone_2", "bone_3")
    assert loaded.skeleton.names[loaded.skeleton.root] == "bone_1"
    np.testing.assert_allclose(loaded.weights, w[:, 1:], atol=1e-6)
    np.testing.assert_allclose(loaded.skeleton.joints, c.skeleton.joints[1:], atol=1e-6)


# ---------------------------------------------------------------------- validator
def test_khronos_validator_accepts_exports(
    tube_character, many_influence_character, tmp_path, needs_validator
):
    anim = swing_animation(many_influence_character.skeleton, n_frames=8)
    paths = [
        save_character(tube_character, tmp_path / "tube.glb"),
        save_character(many_influence_character, tmp_path / "six.glb", animation=anim),
        save_character(many_influence_character, tmp_path / "six.gltf"),
    ]
    for path in paths:
        report = validate_gltf(path)
        assert report["issues"]["numErrors"] == 0, report["issues"]["messages"]
        assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"]


def test_khronos_validator_flags_a_broken_file(tube_character, tmp_path, needs_validator):
    doc, blob = tube_document(tube_character)
    doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]["max"] = [9, 9, 9]
    report = validate_gltf(write_glb(tmp_path, doc, blob))
    assert report["issues"]["numErrors"] > 0


def test_validator_missing_says_run_make_env(tmp_path, monkeypatch):
    monkeypatch.setattr(validate_module.shutil, "which", lambda name: None)
    with pytest.raises(ValidatorUnavailable, match="make env"):
        validate_gltf(tmp_path / "x.glb")


# ---------------------------------------------------------------------- real rigs
def real_rig_items():
    from autoconnect_lite.paths import real_rigs_dir

    root = real_rigs_dir()
    if root is None:
        return ["(absent)"]
    return [item["file"] for item in json.loads((root / "manifest.json").read_text())["items"]]


@pytest.mark.real_rigs
@pytest.mark.parametrize("name", real_rig_items())
def test_real_rig_loads_with_readme_counts(real_rigs, name):
    """Joints: the README's deforming count (our loader keeps the deforming joints plus any
    between them; in these files none lies between). Vertices / triangles: glTF counts of
    the skinned primitives (props ignored)."""
    item = {i["file"]: i for i in json.loads((real_rigs / "manifest.json").read_text())["items"]}[
        name
    ]
    c = load_character(real_rigs / name)
    assert c.skeleton.n_joints == item["deform_joints"]
    assert c.n_vertices == item["skinned_verts"]
    assert len(c.mesh.faces) == item["skinned_tris"]
    assert (c.weights > 0).any(axis=0).all()  # every kept joint of these files deforms
    assert (c.weights > 0).sum(axis=1).max() <= item["max_influences"]


@pytest.mark.real_rigs
def test_fox_is_converted_to_z_up(real_rigs):
    fox = load_character(real_rigs / "Fox.glb")
    extent = np.ptp(fox.vertices, axis=0)
    assert 70 < extent[2] < 90  # about 79 tall: height is z
    assert 140 < extent[1] < 170  # about 155 long, nose to tail (glTF -z becomes y)
    assert extent[2] < extent[1]
    assert fox.vertices[:, 2].min() > -1  # paws on the ground plane z = 0
    head = fox.skeleton.index("b_Head_05")
    assert fox.skeleton.joints[head, 2] > fox.skeleton.joints[fox.skeleton.root, 2]


@pytest.mark.real_rigs
def test_real_rig_reexport_validates_and_round_trips(real_rigs, tmp_path, needs_validator):
    knight = load_character(real_rigs / "KayKit_Knight.glb")
    path = save_character(knight, tmp_path / "knight.glb")
    assert validate_gltf(path)["issues"]["numErrors"] == 0
    assert_same_character(knight, load_character(path))


#: Fingerprints of the characters loaded from the real rigs and the shipped samples, taken
#: with the loader before pygltflib carried the container: loading must not move.
FINGERPRINTS = json.loads(
    (Path(__file__).parent / "data" / "gltf_load_fingerprints.json").read_text()
)


def fingerprint_file(name: str, real_rigs_root) -> Path | None:
    from autoconnect_lite.paths import DATA_SAMPLES

    sample = DATA_SAMPLES / "characters" / name
    if sample.is_file():
        return sample
    if real_rigs_root is None:
        return None
    return next(iter(sorted(real_rigs_root.rglob(name))), None)


@pytest.mark.parametrize("name", sorted(FINGERPRINTS))
def test_loaded_characters_keep_their_fingerprints(name):
    from autoconnect_lite.paths import real_rigs_dir

    path = fingerprint_file(name, real_rigs_dir())
    if path is None:
        pytest.skip(f"{name} is absent (real rigs need ../shared/real_rigs)")
    want = FINGERPRINTS[name]
    c = load_character(path)
    v, w, j = c.vertices, c.weights, c.skeleton.joints
    faces = np.ascontiguousarray(c.mesh.faces, dtype="<i8").tobytes()
    assert c.n_vertices == want["n_vertices"]
    assert zlib.crc32(faces) == want["faces_crc32"]
    assert c.skeleton.parents.tolist() == want["parents"]
    assert zlib.crc32("\n".join(c.skeleton.names).encode()) == want["names_crc32"]
    got = {
        "vertex_sums": v.sum(axis=0),
        "vertex_abs_sums": np.abs(v).sum(axis=0),
        "joint_sums": j.sum(axis=0),
        "joint_times_index": (j * np.arange(1, len(j) + 1)[:, None]).sum(axis=0),
        "weight_column_sums": w.sum(axis=0),
        "weights_times_index": (w * np.arange(len(v))[:, None]).sum(axis=0),
    }
    for key, value in got.items():
        np.testing.assert_allclose(value, want[key], rtol=1e-10, atol=1e-9, err_msg=key)


# ---------------------------------------------------------------------- broken input
def test_missing_file_and_unknown_suffix(tmp_path):
    with pytest.raises(CharacterFileError, match="no such file"):
        load_character(tmp_path / "nothing.glb")
    (tmp_path / "model.fbx").write_bytes(b"x")
    with pytest.raises(CharacterFileError, match=r"unsupported file type '\.fbx'"):
        load_character(tmp_path / "model.fbx")
    with pytest.raises(CharacterFileError, match=r"unsupported file type '\.usd'.*\.fbx"):
        save_character(make_many_influence_character(), tmp_path / "model.usd")


def test_truncated_and_corrupt_glb(tube_character, tmp_path):
    data = save_character(tube_character, tmp_path / "t.glb").read_bytes()
    (tmp_path / "half.glb").write_bytes(data[: len(data) // 2])
    with pytest.raises(CharacterFileError, match="truncated GLB"):
        load_character(tmp_path / "half.glb")
    (tmp_path / "tiny.glb").write_bytes(data[:7])
    with pytest.raises(CharacterFileError, match="truncated GLB"):
        load_character(tmp_path / "tiny.glb")
    (tmp_path / "magic.glb").write_bytes(b"GLTF" + data[4:])
    with pytest.raises(CharacterFileError, match="not a GLB file"):
        load_character(tmp_path / "magic.glb")
    (tmp_path / "json.gltf").write_text('{"asset": {"version": "2.0"}, "nodes": [')
    with pytest.raises(CharacterFileError, match="not valid JSON"):
        load_character(tmp_path / "json.gltf")


def test_buffer_shorter_than_accessors(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    doc["buffers"][0]["byteLength"] = len(blob) // 2
    doc["bufferViews"][-1]["byteOffset"] = len(blob)  # the IBMs now lie outside the buffer
    with pytest.raises(CharacterFileError, match="reads past the end"):
        load_character(write_glb(tmp_path, doc, blob[: len(blob) // 2]))


def test_no_skin(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    del doc["nodes"][0]["skin"]
    with pytest.raises(CharacterFileError, match="no skinned mesh"):
        load_character(write_glb(tmp_path, doc, blob))


def test_nan_position_names_the_vertex(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    offset, _ = _attribute_bytes(doc, "POSITION")
    blob[offset + 12 * 7 : offset + 12 * 7 + 4] = struct.pack("<f", float("nan"))
    with pytest.raises(CharacterFileError, match="vertex 7 has a non-finite position"):
        load_character(write_glb(tmp_path, doc, blob))


def test_weights_not_summing_to_one_name_the_vertex(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    offset, _ = _attribute_bytes(doc, "WEIGHTS_0")
    blob[offset + 16 * 3 : offset + 16 * 4] = struct.pack("<4f", 0.5, 0.2, 0, 0)
    with pytest.raises(CharacterFileError, match=r"weights of vertex 3 sum to 0\.7"):
        load_character(write_glb(tmp_path, doc, blob))


def test_slightly_off_weights_are_renormalized(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    offset, _ = _attribute_bytes(doc, "WEIGHTS_0")
    blob[offset : offset + 16] = struct.pack("<4f", 0.9995, 0, 0, 0)
    c = load_character(write_glb(tmp_path, doc, blob))
    np.testing.assert_allclose(c.weights.sum(axis=1), 1.0, atol=1e-12)


def test_joint_index_out_of_range_names_the_vertex(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    offset, _ = _attribute_bytes(doc, "JOINTS_0")
    blob[offset + 4 * 5] = 9  # JOINTS_0 is UNSIGNED_BYTE VEC4; slot 0 of vertex 5 has weight
    with pytest.raises(CharacterFileError, match="vertex 5: JOINTS_0 index 9 is out of range"):
        load_character(write_glb(tmp_path, doc, blob))


def test_cyclic_node_hierarchy(tube_character, tmp_path):
    doc, blob = tube_document(tube_character)
    doc["nodes"][4]["children"] = [1]  # the last joint becomes the root's parent
    with pytest.raises(CharacterFileError, match="cyclic hierarchy"):
        load_character(write_glb(tmp_path, doc, blob))


def test_rignet_cyclic_hierarchy_is_wrapped(tube_character, tmp_path):
    path = save_character(tube_character, tmp_path / "r.txt")
    text = path.read_text().replace("hier bone_1 bone_2", "hier bone_3 bone_2")
    path.write_text(text.replace("hier bone_0 bone_1", "hier bone_0 bone_1\nhier_x"))
    with pytest.raises(CharacterFileError, match=r"line .*cannot read"):
        load_character(path)
    path.write_text(text)
    with pytest.raises(CharacterFileError, match=r"r\.txt: .*cycle"):
        load_character(path)


def test_rignet_bad_weights(tube_character, tmp_path):
    path = save_character(tube_character, tmp_path / "r.txt")
    lines = path.read_text().splitlines()
    skin = next(i for i, line in enumerate(lines) if line.startswith("skin 4 "))
    lines[skin] = "skin 4 bone_0 0.25"
    path.write_text("\n".join(lines))
    with pytest.raises(CharacterFileError, match=r"weights of vertex 4 sum to 0\.25"):
        load_character(path)
    del lines[skin]
    path.write_text("\n".join(lines))
    with pytest.raises(CharacterFileError, match="vertex 4 has no skin line"):
        load_character(path)


def test_npz_bad_content(tube_character, tmp_path):
    record = {k: np.asarray(v) for k, v in articulation_xl_record(tube_character).items()}
    record["vertices"][2, 1] = np.nan
    np.savez(tmp_path / "nan.npz", **record)
    with pytest.raises(CharacterFileError, match=r"nan\.npz: mesh vertex 2 has a non-finite"):
        load_character(tmp_path / "nan.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip at all")
    with pytest.raises(CharacterFileError, match=r"not a readable \.npz"):
        load_character(tmp_path / "junk.npz")


def test_gltf_with_missing_external_buffer(tube_character, tmp_path):
    path = save_character(tube_character, tmp_path / "t.gltf")
    doc = json.loads(path.read_text())
    doc["buffers"][0]["uri"] = "t0.bin"
    path.write_text(json.dumps(doc))
    with pytest.raises(CharacterFileError, match=r"refers to 't0\.bin', which does not exist"):
        load_character(path)


def test_gltf_with_bad_data_uri(tube_character, tmp_path):
    path = save_character(tube_character, tmp_path / "t.gltf")
    doc = json.loads(path.read_text())
    payload = doc["buffers"][0]["uri"].partition(",")[2]
    doc["buffers"][0]["uri"] = "data:application/gltf-buffer;base64," + payload  # the spec's type
    path.write_text(json.dumps(doc))
    assert_same_character(tube_character, load_character(path))
    doc["buffers"][0]["uri"] = "data:application/octet-stream," + payload
    path.write_text(json.dumps(doc))
    with pytest.raises(CharacterFileError, match="buffer 0 has a data URI that is not base64"):
        load_character(path)
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64,*" + payload
    path.write_text(json.dumps(doc))
    with pytest.raises(CharacterFileError, match="buffer 0 has invalid base64 data"):
        load_character(path)


def test_json_decoding_bypasses_dataclasses_json(tube_character, tmp_path, monkeypatch):
    """pygltflib's own JSON decoding (dataclasses_json) takes seconds on big rigs: the
    loader's replacement must be the one pygltflib's readers call."""
    import pygltflib

    def refuse(*args, **kwargs):
        raise AssertionError("pygltflib decoded the JSON with dataclasses_json")

    monkeypatch.setattr(pygltflib, "_decode_dataclass", refuse)
    for suffix in GLTF_SUFFIXES:
        path = save_character(tube_character, tmp_path / f"t{suffix}")
        assert_same_character(tube_character, load_character(path))
