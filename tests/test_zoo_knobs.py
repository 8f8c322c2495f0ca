"""Tests of the zoo's knobs (issue 18): ``detail="dense"`` and ``pose="contact"``."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from autoconnect_lite import Character, Skeleton, lbs
from autoconnect_lite.cli import main
from autoconnect_lite.zoo import (
    FAMILIES,
    TEST_SEED_START,
    ZooConfig,
    check_training_seeds,
    iter_characters,
    make_character,
    posing,
)
from autoconnect_lite.zoo.builder import rotation
from autoconnect_lite.zoo.contact import (
    handle_distances,
    mass_outside_nearest,
    mass_outside_nearest_share,
)
from autoconnect_lite.zoo.stats import format_nearest_miss, nearest_miss_table

#: Digests of the default characters computed on main before the knobs existed
#: (vertices, faces, joints, parents, weights, joint names).
MAIN_DIGESTS = {
    ("biped", 0): "3357a27aa84798c3",
    ("biped", 7): "f71eebc204ead596",
    ("quadruped", 0): "d83a278fa2fec8a4",
    ("quadruped", 7): "0dd31cfadb13e37b",
    ("bird", 0): "4abf93a20285ba06",
    ("bird", 7): "1dd949ccd37d1be9",
    ("fish", 0): "1ba7c11418ee3f11",
    ("fish", 7): "5801c550b5c54624",
    ("snake", 0): "321df5325097adcb",
    ("snake", 7): "25698078668649f7",
    ("spider", 0): "f9c723088bf02ec9",
    ("spider", 7): "5049dfca55fe1bf1",
    ("octopus", 0): "54263f66d0e3b85e",
    ("octopus", 7): "398ffb93c7aa4c34",
    ("dragon", 0): "8309c1a5128cf965",
    ("dragon", 7): "a7534a6a70cb7de3",
}


def digest(c) -> str:
    h = hashlib.sha256()
    for a in (
        c.vertices,
        np.asarray(c.mesh.faces),
        c.skeleton.joints,
        c.skeleton.parents,
        c.weights,
    ):
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    h.update(repr(c.skeleton.names).encode())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("family,seed", sorted(MAIN_DIGESTS))
def test_defaults_are_the_characters_of_main(family, seed):
    expected = MAIN_DIGESTS[(family, seed)]
    assert digest(make_character(family, seed)) == expected
    assert digest(make_character(family, seed, pose="rest", detail="base")) == expected


# ---------------------------------------------------------------- the knobs
DENSE_KINDS = {  # joint-name prefixes that dense details add to every character of a family
    "biped": ("finger_", "thumb_", "jaw"),
    "quadruped": ("toe_", "jaw", "whisker_"),
    "bird": ("beak_lower", "feather_", "tail_feather_"),
    "fish": ("barbel_", "fin_pec_l_ray", "fin_tail_u_ray"),
    "snake": ("jaw", "frill_"),
    "spider": ("claw_", "spinneret_", "fang_", "hair_"),
    "octopus": ("web_", "ridge_", "eye_", "siphon_"),
    "dragon": ("toe_", "jaw", "spike_"),
}


@pytest.fixture(scope="module")
def pairs():
    """{family: (rest base, rest dense, contact base)} at seed 2."""
    return {
        f: (
            make_character(f, 2),
            make_character(f, 2, detail="dense"),
            make_character(f, 2, pose="contact"),
        )
        for f in FAMILIES
    }


@pytest.mark.parametrize("family", FAMILIES)
def test_dense_adds_joints_of_the_named_kinds(family, pairs):
    base, dense, _ = pairs[family]
    assert dense.skeleton.n_joints > base.skeleton.n_joints
    names = dense.skeleton.names
    for prefix in DENSE_KINDS[family]:
        assert any(n.startswith(prefix) for n in names), (family, prefix)
    # the base joints are all still there, by name
    assert set(base.skeleton.names) <= set(names)
    w = dense.weights
    assert np.allclose(w.sum(axis=1), 1) and (w >= 0).all()


@pytest.mark.parametrize("family", FAMILIES)
def test_contact_keeps_weights_ownership_and_is_lbs_of_the_rest_pose(family, pairs):
    rest, _, contact = pairs[family]
    # the same weights (Character renormalizes rows, so up to rounding) and influences
    assert np.allclose(contact.weights, rest.weights, rtol=0, atol=1e-12)
    assert np.array_equal(contact.weights > 0, rest.weights > 0)
    assert np.array_equal(contact.influences(), rest.influences())
    assert np.array_equal(contact.skeleton.parents, rest.skeleton.parents)
    assert contact.skeleton.names == rest.skeleton.names
    assert np.array_equal(np.asarray(contact.mesh.faces), np.asarray(rest.mesh.faces))
    assert contact.family == family
    lo, hi = contact.vertices.min(axis=0), contact.vertices.max(axis=0)
    assert np.isclose((hi - lo).max(), 1.0) and np.allclose((hi + lo) / 2, 0, atol=1e-9)
    assert not np.allclose(contact.skeleton.joints, rest.skeleton.joints)


def test_contact_is_the_documented_lbs_pose_and_is_valid():
    rest = make_character("biped", 4)
    rot, posed = posing.reduce_until_valid(rest, posing.contact_rotations(rest))
    assert np.allclose(
        posed, lbs.linear_blend_skinning(rest.vertices, rest.skeleton, rest.weights, rot)
    )
    faces = np.asarray(rest.mesh.faces)
    assert posing.pose_is_valid(rest.vertices, posed, faces, rest.skeleton, rest.weights, rot)
    # the returned character is that pose, normalized: same similarity for mesh and joints
    c = make_character("biped", 4, pose="contact")
    joints = lbs.posed_joints(rest.skeleton, rot)
    lo, hi = posed.min(axis=0), posed.max(axis=0)
    scale = 1.0 / (hi - lo).max()
    assert np.allclose(c.vertices, (posed - (lo + hi) / 2) * scale)
    assert np.allclose(c.skeleton.joints, (joints - (lo + hi) / 2) * scale)
    # the Poser's own joint positions agree with the library's LBS
    p = posing.Poser(rest.skeleton)
    posing.FAMILY_POSES["biped"](p, posing.joint_thickness(rest))
    local, pos = p.solve()
    assert np.allclose(pos, lbs.posed_joints(rest.skeleton, local), atol=1e-9)


@pytest.mark.parametrize("family", FAMILIES)
def test_contact_dense_meshes_are_valid(family):
    rest = make_character(family, 5, detail="dense")
    c = make_character(family, 5, pose="contact", detail="dense")
    assert c.mesh.volume > 0
    # the returned mesh is the reduced pose, normalized; relative to rest no face turns over
    rot, posed = posing.reduce_until_valid(rest, posing.contact_rotations(rest))
    lo, hi = posed.min(axis=0), posed.max(axis=0)
    assert np.allclose(c.vertices, (posed - (lo + hi) / 2) / (hi - lo).max())
    bad = posing.inverted_faces(
        rest.vertices, posed, np.asarray(rest.mesh.faces), rest.skeleton, rest.weights, rot
    )
    assert not bad.any()


def test_an_inverting_pose_is_reduced_until_valid():
    rest = make_character("quadruped", 1)
    wild = np.tile(np.eye(3), (rest.skeleton.n_joints, 1, 1))
    for j in range(1, rest.skeleton.n_joints):  # fold every joint by 170 degrees
        wild[j] = rotation([1.0, 0.3, 0.2], np.deg2rad(170))
    faces = np.asarray(rest.mesh.faces)
    posed = lbs.linear_blend_skinning(rest.vertices, rest.skeleton, rest.weights, wild)
    assert not posing.pose_is_valid(rest.vertices, posed, faces, rest.skeleton, rest.weights, wild)
    rot, posed = posing.reduce_until_valid(rest, wild)
    assert posing.pose_is_valid(rest.vertices, posed, faces, rest.skeleton, rest.weights, rot)
    again, _ = posing.reduce_until_valid(rest, wild)
    assert np.array_equal(rot, again)  # deterministic


@pytest.mark.parametrize(
    "pose,detail", [("rest", "dense"), ("contact", "base"), ("contact", "dense")]
)
def test_knobs_are_deterministic_per_seed(pose, detail):
    a = make_character("octopus", 3, pose, detail)
    b = make_character("octopus", 3, pose=pose, detail=detail)
    assert digest(a) == digest(b)
    assert digest(a) != digest(make_character("octopus", 4, pose, detail))


def test_unknown_knob_values_are_refused_naming_the_allowed_ones():
    with pytest.raises(
        ValueError,
        match=r"unknown zoo pose 'sitting'; the poses are rest, "
        r"contact$",
    ):
        make_character("biped", 0, pose="sitting")
    with pytest.raises(
        ValueError,
        match=r"unknown zoo detail 'fine'; the details are base, "
        r"dense$",
    ):
        make_character("biped", 0, detail="fine")
    with pytest.raises(ValueError, match="poses are rest, contact"):
        list(iter_characters(["biped"], [0], pose="bent"))


def test_the_test_split_rule_applies_to_the_knobs():
    with pytest.raises(ValueError):
        check_training_seeds([TEST_SEED_START])
    c = make_character("fish", TEST_SEED_START, pose="contact", detail="dense")
    assert c.family == "fish"  # test seeds can be generated, for evaluation only


def test_old_positional_config_still_works():
    assert digest(make_character("fish", 0, ZooConfig())) == MAIN_DIGESTS[("fish", 0)]


# ---------------------------------------------------------------- the measure
def _toy():
    """Two parallel chains: 'a' (a0 -> a1 -> a2) and 'b' beside it, and one vertex."""
    joints = np.array(
        [
            [0, 0, 0],
            [0, 0, 1],
            [0, 0, 2],
            [0.1, 0, 0],
            [0.1, 0, 1],
            [0.1, 0, 2],
            [0.2, 0, 0],
            [0.2, 0, 1],
        ],
        float,
    )
    parents = np.array([-1, 0, 1, 0, 3, 4, 3, 6])
    return Skeleton(joints, parents)


def test_mass_outside_nearest_counts_the_weight_of_far_handles():
    sk = _toy()
    v = np.array([[0.16, 0.0, 0.5], [0.0, 0.0, 0.5]])
    d = handle_distances(v, sk)
    w = np.zeros((2, sk.n_joints))
    w[0, 0], w[0, 3] = 0.75, 0.25  # vertex 0: moved mostly by a0, far from it
    w[1, 0] = 1.0
    import trimesh

    mesh = trimesh.Trimesh(np.concatenate([v, [[0, 1, 0]]]), [[0, 1, 2]], process=False)
    ch = Character(mesh, sk, np.vstack([w, np.eye(sk.n_joints)[[0]]]))
    miss = mass_outside_nearest(ch, k=2)
    nearest0 = set(np.argsort(d[0])[:2])
    assert 0 not in nearest0 and 3 in nearest0
    assert np.isclose(miss[0], 0.75) and np.isclose(miss[1], 0.0)
    assert np.isclose(mass_outside_nearest_share(ch, k=2), miss.mean())
    assert np.allclose(mass_outside_nearest(ch, k=sk.n_joints), 0)
    with pytest.raises(ValueError, match="k must be at least 1"):
        mass_outside_nearest(ch, k=0)


def test_dense_contact_puts_more_mass_outside_the_nearest_handles():
    rest = [mass_outside_nearest_share(make_character(f, 1)) for f in FAMILIES]
    hard = [mass_outside_nearest_share(make_character(f, 1, "contact", "dense")) for f in FAMILIES]
    assert np.mean(hard) > 2 * np.mean(rest)


def test_nearest_miss_table_and_command(capsys):
    t = nearest_miss_table(
        per_family=1,
        seed_start=0,
        families=["fish"],
        settings=(("rest", "base"), ("rest", "dense")),
    )
    assert t["settings"] == ["rest/base", "rest/dense"]
    assert [r["family"] for r in t["rows"]] == ["fish", "mean"]
    assert np.isclose(
        t["rows"][0]["rest/base"], mass_outside_nearest_share(make_character("fish", 0))
    )
    text = format_nearest_miss(t)
    assert "rest/dense" in text and "fish" in text
    with pytest.raises(ValueError):
        nearest_miss_table(per_family=1, seed_start=TEST_SEED_START)


def test_zoo_samples_writes_knob_characters(tmp_path):
    from autoconnect_lite.io import load_character

    assert (
        main(
            [
                "zoo-samples",
                "--out",
                str(tmp_path),
                "--per-family",
                "1",
                "--pose",
                "contact",
                "--detail",
                "dense",
            ]
        )
        == 0
    )
    files = sorted(p.name for p in tmp_path.glob("*.glb"))
    assert len(files) == len(FAMILIES) and all(n.endswith("_contact_dense.glb") for n in files)
    c = load_character(tmp_path / "fish_000_contact_dense.glb")
    ref = make_character("fish", 0, "contact", "dense")
    assert c.skeleton.n_joints == ref.skeleton.n_joints
    readme = (tmp_path / "README.md").read_text()
    assert "--pose contact --detail dense" in readme


@pytest.mark.parametrize("command", ["train-skin", "evaluate-skin", "zoo-samples"])
def test_commands_take_pose_and_detail(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "--pose {rest,contact}" in out and "--detail {base,dense}" in out
    with pytest.raises(SystemExit) as e:
        main([command, "--pose", "sitting"])
    assert e.value.code == 2
    assert "rest" in capsys.readouterr().err


def test_train_and_evaluate_skin_on_contact_dense(tmp_path):
    out = tmp_path / "ckpt"
    assert (
        main(
            [
                "train-skin",
                "--selection",
                "knn",
                "--out",
                str(out),
                "--characters",
                "2",
                "--validation",
                "1",
                "--steps",
                "3",
                "--batch-vertices",
                "64",
                "--resolution",
                "24",
                "--max-vertices",
                "300",
                "--families",
                "fish",
                "--pose",
                "contact",
                "--detail",
                "dense",
                "--cache",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    log = json.loads((out / "training_log.json").read_text())
    assert log["zoo_pose"] == "contact" and log["zoo_detail"] == "dense"
    assert "--pose contact --detail dense" in log["command"] and "validation" in log
    assert any("_contact_dense_" in p.name for p in (tmp_path / "c").glob("*.npz"))
    js = tmp_path / "m.json"
    assert (
        main(
            [
                "evaluate-skin",
                "--checkpoint",
                str(out),
                "--zoo-seed-start",
                "1000000",
                "--count",
                "1",
                "--families",
                "fish",
                "--pose",
                "contact",
                "--detail",
                "dense",
                "--json",
                str(js),
            ]
        )
        == 0
    )
    m = json.loads(js.read_text())
    assert 0 <= m["precision"] <= 1 and m["count"] == 1
