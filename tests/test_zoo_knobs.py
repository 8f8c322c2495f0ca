"""Tests of the zoo's knobs: ``detail="dense"`` and ``pose="contact"`` (the hard
cases of skinning), ``shape="varied"`` (characters more like real ones)."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from autoconnect_lite import Character, Skeleton, lbs
from autoconnect_lite.cli import main
from autoconnect_lite.pretrain.training_data import TrainingData, checkpoint_training_data
from autoconnect_lite.skeleton import handle_distances
from autoconnect_lite.zoo import (
    FAMILIES,
    TEST_SEED_START,
    ZooConfig,
    character_parts,
    check_training_seeds,
    iter_characters,
    make_character,
    posing,
)
from autoconnect_lite.zoo.builder import rotation
from autoconnect_lite.zoo.contact import (
    mass_outside_nearest,
    mass_outside_nearest_share,
)
from autoconnect_lite.zoo.likeness import describe_build
from autoconnect_lite.zoo.stats import format_nearest_miss, nearest_miss_table

#: Digests of the default characters computed by the code of main before the knobs existed
#: (359da48~1): vertices, faces, joints, parents, weights (floats as float32, so that the last
#: bits of another CPU's floating point do not count), joint names.
MAIN_DIGESTS = {
    ("biped", 0): "963c9a63fc7a3b5a",
    ("biped", 7): "53c888f21123517c",
    ("quadruped", 0): "f6089c0c954d7175",
    ("quadruped", 7): "a86383c7672025d2",
    ("bird", 0): "a96a2bc246a41b8a",
    ("bird", 7): "83cf8ca8be632219",
    ("fish", 0): "8bcd7883dbad0341",
    ("fish", 7): "d95b012345734d29",
    ("snake", 0): "7c1740b272892883",
    ("snake", 7): "a34fe7bc81a0a754",
    ("spider", 0): "2720f4de001705cc",
    ("spider", 7): "9ecce0610fa6f969",
    ("octopus", 0): "bf338ed8e4fe49c4",
    ("octopus", 7): "2735d725d0ff1b48",
    ("dragon", 0): "398a7096383f8093",
    ("dragon", 7): "0b33de5f35e1f6c7",
}


def digest(c) -> str:
    h = hashlib.sha256()
    for raw in (
        c.vertices,
        np.asarray(c.mesh.faces),
        c.skeleton.joints,
        c.skeleton.parents,
        c.weights,
    ):
        a = np.ascontiguousarray(raw)
        if a.dtype.kind == "f":
            a = a.astype(np.float32)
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
    assert digest(make_character(family, seed, shape="base")) == expected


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
    "pose,detail,shape",
    [
        ("rest", "dense", "base"),
        ("contact", "base", "base"),
        ("contact", "dense", "base"),
        ("rest", "base", "varied"),
        ("contact", "dense", "varied"),
    ],
)
def test_knobs_are_deterministic_per_seed(pose, detail, shape):
    a = make_character("octopus", 3, pose, detail, shape)
    b = make_character("octopus", 3, pose=pose, detail=detail, shape=shape)
    assert digest(a) == digest(b)
    assert digest(a) != digest(make_character("octopus", 4, pose, detail, shape))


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
    with pytest.raises(
        ValueError, match=r"^unknown zoo shape 'chibi'; the shapes are base, varied$"
    ):
        make_character("biped", 0, shape="chibi")


def test_the_test_split_rule_applies_to_the_knobs():
    with pytest.raises(ValueError):
        check_training_seeds([TEST_SEED_START])
    c = make_character("fish", TEST_SEED_START, pose="contact", detail="dense")
    assert c.family == "fish"  # test seeds can be generated, for evaluation only
    assert make_character("fish", TEST_SEED_START, shape="varied").family == "fish"
    from autoconnect_lite.pretrain.data import cached_character_set

    with pytest.raises(ValueError, match="test split"):
        cached_character_set(2, TEST_SEED_START - 1, shape="varied", build=False)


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


@pytest.mark.parametrize("command", ["train-skin", "evaluate-skin", "zoo-samples", "zoo-stats"])
def test_commands_take_pose_detail_and_shape(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "--pose {rest,contact}" in out and "--detail {base,dense}" in out
    assert "--shape {base,varied}" in out
    for flag, value in (("--pose", "sitting"), ("--shape", "chibi")):
        with pytest.raises(SystemExit) as e:
            main([command, flag, value])
        assert e.value.code == 2
        assert "invalid choice" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("command", "shapes"),
    [
        ("train-rig", "base,varied,mixed"),
        ("evaluate-rig", "base,varied"),
        ("bench zoo", "base,varied"),
    ],
)
def test_rig_commands_take_shape(command, shapes, capsys):
    with pytest.raises(SystemExit):
        main([*command.split(), "--help"])
    assert f"--shape {{{shapes}}}" in capsys.readouterr().out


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
                "--shape",
                "varied",
                "--cache",
                str(tmp_path / "c"),
            ]
        )
        == 0
    )
    log = json.loads((out / "training_log.json").read_text())
    assert log["zoo_pose"] == "contact" and log["zoo_detail"] == "dense"
    assert log["zoo_shape"] == "varied" and log["train_config"]["shape"] == "varied"
    assert "--pose contact --detail dense --shape varied" in log["command"]
    assert "validation" in log
    assert any("_contact_dense_varied_" in p.name for p in (tmp_path / "c").glob("*.npz"))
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
                "--shape",
                "varied",
                "--json",
                str(js),
            ]
        )
        == 0
    )
    m = json.loads(js.read_text())
    assert 0 <= m["precision"] <= 1 and m["count"] == 1


# ---------------------------------------------------------------- the varied shape
VARIED_SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def varied():
    """{(family, seed): (varied character, its parts)} for every family."""
    return {
        (f, s): (make_character(f, s, shape="varied"), character_parts(f, s, shape="varied"))
        for f in FAMILIES
        for s in VARIED_SEEDS
    }


def test_varied_characters_are_valid_rigged_characters(varied):
    import trimesh

    for (family, seed), (c, parts) in varied.items():
        sk, w = c.skeleton, c.weights
        assert c.family == family and np.isfinite(c.vertices).all()
        lo, hi = c.mesh.bounds
        assert np.isclose((hi - lo).max(), 1.0) and np.allclose((hi + lo) / 2, 0, atol=1e-9)
        # every vertex weighted: a sparse partition of unity, nothing on leaves (DESIGN §7)
        assert w.shape == (c.n_vertices, sk.n_joints)
        assert (w >= 0).all() and np.allclose(w.sum(axis=1), 1.0) and (w.max(axis=1) > 0).all()
        assert (np.count_nonzero(w, axis=1) <= 4).all(), (family, seed)
        assert not w[:, sk.leaves].any(), (family, seed)
        # the skeleton is a tree (Skeleton checks it) of distinct joints inside the body
        d = np.linalg.norm(sk.joints[:, None] - sk.joints[None], axis=2) + np.eye(sk.n_joints)
        assert d.min() > 1e-3, (family, seed)
        nb = len(parts.body.vertices)
        body = trimesh.Trimesh(c.vertices[:nb], parts.body.faces, process=False)
        assert body.is_watertight
        inside = body.contains(sk.joints)
        if not inside.all():
            _, dist, _ = trimesh.proximity.closest_point(body, sk.joints[~inside])
            assert dist.max() < 0.02, (family, seed, dist.max())


def test_pieces_leave_the_skeleton_and_the_body_as_painted(varied):
    for c, parts in varied.values():
        everything = np.concatenate([parts.body.vertices] + [p.vertices for p in parts.pieces])
        lo, hi = everything.min(axis=0), everything.max(axis=0)
        scale, center = 1.0 / (hi - lo).max(), (lo + hi) / 2
        # the joints are the builder's, moved by the normalization of the whole mesh only
        assert c.skeleton.names == parts.skeleton.names
        assert np.array_equal(c.skeleton.parents, parts.skeleton.parents)
        assert np.allclose(c.skeleton.joints, (parts.skeleton.joints - center) * scale)
        nb = len(parts.body.vertices)
        assert np.allclose(c.vertices[:nb], (parts.body.vertices - center) * scale)
        assert np.allclose(c.weights[:nb], parts.body_weights)
        assert c.n_vertices == nb + sum(len(p.vertices) for p in parts.pieces)


def test_piece_weights_are_their_joint_or_the_nearest_body_vertex(varied):
    kinds = set()
    for (family, seed), (c, parts) in varied.items():
        body_v, body_w = parts.body.vertices, parts.body_weights
        main = body_w.argmax(axis=1)
        start = len(body_v)
        for p in parts.pieces:
            w = c.weights[start : start + len(p.vertices)]
            start += len(p.vertices)
            kinds.add("rigid" if p.owner >= 0 else "skinned")
            if p.owner >= 0:  # moved by its joint alone, a joint with bones
                assert c.skeleton.children[p.owner], (family, seed, p.kind)
                assert np.allclose(w[:, p.owner], 1.0), (family, seed, p.kind)
                continue
            candidates = np.flatnonzero(np.isin(main, p.follow))
            for i in range(0, len(p.vertices), 7):  # every 7th vertex, by brute force
                dist = np.linalg.norm(body_v[candidates] - p.vertices[i], axis=1)
                assert np.allclose(w[i], body_w[candidates[np.argmin(dist)]]), (family, p.kind)
    assert kinds == {"rigid", "skinned"}


def test_varied_surfaces_have_several_pieces_some_of_them_open():
    base, shaped = [], []
    for f in FAMILIES:
        for s in range(4):
            base.append(describe_build(make_character(f, s)))
            shaped.append(describe_build(make_character(f, s, shape="varied")))
    assert all(r["pieces"] == 1 and r["open"] == 0 for r in base)
    assert np.mean([r["pieces"] > 1 for r in shaped]) >= 0.8
    assert np.mean([r["open"] > 0 for r in shaped]) >= 0.25
    assert max(r["pieces"] for r in shaped) >= 8
    bipeds = shaped[:4]
    assert all(r["pieces"] > 1 for r in bipeds) and all(r["open"] > 0 for r in bipeds)


def test_varied_bipeds_cover_stylized_proportions_and_t_and_a_poses():
    base = [describe_build(make_character("biped", s)) for s in range(16)]
    shaped = [describe_build(make_character("biped", s, shape="varied")) for s in range(16)]

    def values(rows, key):
        return np.array([r[key] for r in rows])

    # heads from ordinary to chibi (a third of the height and more), the base's stay small
    assert values(base, "head").max() < 0.25
    assert values(shaped, "head").max() > 0.4 and values(shaped, "head").min() < 0.25
    assert np.ptp(values(shaped, "head")) > 2 * np.ptp(values(base, "head"))
    # short legs and arms appear; long ones stay
    assert values(shaped, "legs").min() < values(base, "legs").min() - 0.1
    assert values(shaped, "arms").min() < values(base, "arms").min() - 0.05
    assert values(shaped, "legs").max() > 0.55
    # most are modelled in a T (arms near horizontal) or an A pose
    angle = values(shaped, "arm_angle")
    assert (angle > 70).mean() >= 0.25 and ((angle > 25) & (angle < 70)).mean() >= 0.2
    assert (values(base, "arm_angle") > 70).mean() < (angle > 70).mean()


@pytest.mark.parametrize("family", ["quadruped", "bird", "snake", "spider", "octopus"])
def test_varied_animals_widen_their_proportions(family):
    from autoconnect_lite.zoo.proportions import BASE, draw_proportions
    from autoconnect_lite.zoo.splits import check_seed

    draws = [
        draw_proportions(family, np.random.default_rng([0, check_seed(s), 17])) for s in range(32)
    ]
    fields = [k for k in BASE.__dataclass_fields__ if k != "arm_pose"]
    widened = [k for k in fields if np.ptp([getattr(p, k) for p in draws]) > 0.3]
    assert len(widened) >= 2, (family, widened)
    heads = [
        describe_build(make_character(family, s, shape=sh))["head"]
        for s in range(4)
        for sh in ("base", "varied")
    ]
    if heads[0] is not None:
        assert not np.allclose(heads[0::2], heads[1::2])


def test_likeness_counts_pieces_and_open_area_of_a_toy():
    import trimesh

    from autoconnect_lite.zoo import pieces

    bv, bf = pieces.box([0, 0, 0], [0.1, 0.1, 0.4], np.eye(3))  # closed, area 0.4
    cv, cf = pieces.sheet(np.array([[[0.2, 0, 0], [0.2, 0, 0.1]], [[0.3, 0, 0], [0.3, 0, 0.1]]]))
    v = np.concatenate([bv, cv])
    mesh = trimesh.Trimesh(v, np.concatenate([bf, cf + len(bv)]), process=False)
    sk = Skeleton(
        [[0, 0, -0.3], [0, 0, 0.1], [0, 0, 0.3]], [-1, 0, 1], ["hips", "head", "head_end"]
    )
    w = np.zeros((len(v), 3))
    w[:, 0] = 1.0
    w[v[:, 2] > 0.2, :] = [0, 1, 0]
    r = describe_build(Character(mesh, sk, w))
    assert r["pieces"] == 2
    area = mesh.area_faces
    assert np.isclose(r["open"], area[len(bf) :].sum() / area.sum())
    assert np.isclose(r["head"], (0.4 - 0.1) / 0.8)  # from the head joint to the top
    assert r["arms"] is None and r["legs"] is None


def test_zoo_samples_and_stats_take_the_shape(tmp_path, capsys):
    from autoconnect_lite.io import load_character
    from autoconnect_lite.zoo.stats import load_statistics

    assert (
        main(["zoo-samples", "--out", str(tmp_path), "--per-family", "1", "--shape", "varied"]) == 0
    )
    c = load_character(tmp_path / "biped_000_varied.glb")
    ref = make_character("biped", 0, shape="varied")
    assert c.n_vertices == ref.n_vertices and c.skeleton.n_joints == ref.skeleton.n_joints
    assert np.allclose(c.weights, ref.weights, atol=1e-3)
    assert "--shape varied --out" in (tmp_path / "README.md").read_text()
    out = tmp_path / "stats.json"
    args = ["zoo-stats", "--count", "8", "--shape", "varied", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    stats = load_statistics(out)
    assert stats["knobs"]["shape"] == "varied" and "--shape varied" in stats["command"]
    row = next(r for r in stats["characters"] if r["family"] == "fish")
    assert row["n_vertices"] == make_character("fish", 0, shape="varied").n_vertices
    capsys.readouterr()
    assert main(["zoo-stats", "--build", "--count", "8", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "| biped/base | 1 |" in text and "| biped/varied | 1 |" in text
    from autoconnect_lite.paths import real_rigs_dir

    if real_rigs_dir() is not None:
        assert "| KayKit_Knight | 1 |" in text


def test_rigformer_caches_and_configs_keep_the_shapes_apart(tmp_path, monkeypatch):
    from autoconnect_lite.pretrain.data import cached_character_set

    base = cached_character_set(2, 0, pool=64, progress=False, directory=tmp_path)
    shaped = cached_character_set(2, 0, pool=64, progress=False, directory=tmp_path, shape="varied")
    names = sorted(p.name for p in tmp_path.glob("*.npz"))
    assert len(names) == 2
    assert names[0].startswith("zoo_0_2_p64_f") and names[1].startswith("zoo_varied_0_2_p64_f")
    assert not np.allclose(base.points, shaped.points)
    assert np.array_equal(
        shaped.parents,
        np.concatenate(
            [
                make_character(f, s, shape="varied").skeleton.parents
                for f, s in (("biped", 0), ("quadruped", 1))
            ]
        ),
    )
    # data written before the knob reads as the base zoo; a wrong value is refused
    assert TrainingData.from_dict({"train_count": 16}).zoo_shape == "base"
    with pytest.raises(ValueError, match="zoo_shape must be one of"):
        TrainingData.preset("tiny", zoo_shape="chibi")


def test_a_mixed_training_set_is_half_base_half_varied_of_distinct_seeds(tmp_path):
    from autoconnect_lite.pretrain.data import cached_character_set

    kw = {"pool": 64, "progress": False, "directory": tmp_path}
    mixed = cached_character_set(5, 0, shape="mixed", **kw)
    base = cached_character_set(2, 0, **kw)
    varied = cached_character_set(3, 2, shape="varied", **kw)
    assert mixed.seeds.tolist() == [0, 1, 2, 3, 4]
    assert np.array_equal(mixed.points, np.concatenate([base.points, varied.points]))
    for i, (s, c) in enumerate([(base, 0), (base, 1), (varied, 0), (varied, 1), (varied, 2)]):
        assert mixed.skeleton(i).allclose(s.skeleton(c), atol=0)
    assert TrainingData.preset("tiny", zoo_shape="mixed").zoo_shape == "mixed"


def test_train_and_evaluate_rig_on_the_varied_zoo(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("AUTOCONNECT_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "rig"
    args = [
        "train-rig",
        "--preset",
        "tiny",
        "--out",
        str(out),
        "--steps",
        "1",
        "--train-count",
        "2",
        "--val-count",
        "1",
        "--val-decode",
        "0",
        "--no-progress",
        "--threads",
        "1",
        "--shape",
        "varied",
    ]
    assert main(args) == 0
    assert checkpoint_training_data(out).zoo_shape == "varied"
    caches = sorted(p.name for p in (tmp_path / "cache").glob("*.npz"))
    assert caches and all(n.startswith("zoo_varied_") for n in caches)
    js = tmp_path / "m.json"
    capsys.readouterr()
    assert (
        main(
            [
                "evaluate-rig",
                "--checkpoint",
                str(out),
                "--count",
                "1",
                "--shape",
                "varied",
                "--json",
                str(js),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "(varied shape)" in capsys.readouterr().out
    assert json.loads(js.read_text())["count"] == 1


def test_shipped_rigformer_configs_name_their_zoo_shape():
    from autoconnect_lite.model.checkpoint import read_config
    from autoconnect_lite.paths import checkpoint_dir

    # saved before zoo_shape existed: it trained on the base zoo and loads as such
    raw = json.loads((checkpoint_dir("rigformer_5400") / "config.json").read_text())
    assert "zoo_shape" not in raw["config"]
    assert checkpoint_training_data(checkpoint_dir("rigformer_5400")).zoo_shape == "base"
    assert checkpoint_training_data(checkpoint_dir("rigformer")).zoo_shape == "mixed"
    assert read_config(checkpoint_dir("rigformer"))[0].n_layers > 0  # and the model still loads
