"""Tests of the zoo: procedural rigged characters (DESIGN §0-§2, §7)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from autoconnect_lite import Character, Skeleton, lbs
from autoconnect_lite.cli import main
from autoconnect_lite.paths import DATA_SAMPLES
from autoconnect_lite.skeleton import handle_distances
from autoconnect_lite.zoo import (
    FAMILIES,
    TEST_SEED_START,
    check_training_seeds,
    iter_characters,
    make_character,
    near_contact_mask,
    near_contact_share,
)
from autoconnect_lite.zoo.builder import RigBuilder
from autoconnect_lite.zoo.mesher import mesh_primitives
from autoconnect_lite.zoo.painter import PainterConfig, paint_weights
from autoconnect_lite.zoo.stats import (
    COLUMNS,
    describe_character,
    family_summary,
    format_table,
    load_statistics,
    save_statistics,
    summary_rows,
)

SEEDS = (0, 1, 2, 3, 4)


@pytest.fixture(scope="module")
def zoo():
    """{(family, seed): character} for every family at several seeds."""
    return {(f, s): make_character(f, s) for f in FAMILIES for s in SEEDS}


def _n_components(mesh: trimesh.Trimesh) -> int:
    f = np.asarray(mesh.faces)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]]])
    n = len(mesh.vertices)
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[0]


def test_families_are_at_least_eight_named_morphologies():
    assert len(FAMILIES) >= 8 and len(set(FAMILIES)) == len(FAMILIES)
    for name in ("biped", "quadruped", "bird", "fish", "snake", "spider", "octopus", "dragon"):
        assert name in FAMILIES


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_gives_identical_character(family, zoo):
    a, b = zoo[(family, 3)], make_character(family, 3)
    assert np.array_equal(a.vertices, b.vertices)
    assert np.array_equal(a.mesh.faces, b.mesh.faces)
    assert a.skeleton == b.skeleton
    assert np.array_equal(a.weights, b.weights)
    assert a.family == b.family == family


def _proportions(sk: Skeleton) -> np.ndarray:
    lengths = sk.bone_lengths
    return lengths / lengths.mean()


@pytest.mark.parametrize("family", FAMILIES)
def test_seeds_differ_in_more_than_scale(family, zoo):
    chars = [zoo[(family, s)] for s in SEEDS]
    # topology varies within the family over a few seeds
    assert len({c.skeleton.parents.tobytes() for c in chars}) > 1, family
    for i in range(len(chars)):
        for j in range(i + 1, len(chars)):
            a, b = chars[i].skeleton, chars[j].skeleton
            same_tree = np.array_equal(a.parents, b.parents)
            # same tree: the relative bone lengths (proportions, not scale) and the pose
            # (joint positions in the normalized frame) must differ
            if same_tree:
                assert np.abs(_proportions(a) - _proportions(b)).max() > 0.05
                assert np.abs(a.joints - b.joints).max() > 0.05


def test_meshes_are_single_watertight_normalized_surfaces_of_bounded_size(zoo):
    for (family, seed), c in zoo.items():
        m = c.mesh
        assert m.is_watertight, (family, seed)
        assert _n_components(m) == 1, (family, seed)
        assert m.volume > 0, (family, seed)  # outward faces
        assert 1_000 <= c.n_vertices <= 20_000, (family, seed, c.n_vertices)
        lo, hi = m.bounds
        assert np.allclose((hi - lo).max(), 1.0) and np.allclose((hi + lo) / 2, 0, atol=1e-9)


def test_skeletons_have_8_to_80_uniquely_and_meaningfully_named_joints(zoo):
    for (family, seed), c in zoo.items():
        sk = c.skeleton
        assert 8 <= sk.n_joints <= 80, (family, seed, sk.n_joints)
        assert len(set(sk.names)) == sk.n_joints
        assert not any(n.startswith("joint_") for n in sk.names)
        # no two joints at one place: the tokenizer's 7-bit grid needs distinct joints
        d = np.linalg.norm(sk.joints[:, None] - sk.joints[None], axis=2) + np.eye(sk.n_joints)
        assert d.min() > 1e-3, (family, seed)


def test_joints_lie_inside_or_near_the_body(zoo):
    for (family, seed), c in zoo.items():
        joints = c.skeleton.joints
        inside = c.mesh.contains(joints)
        if not inside.all():
            _, dist, _ = trimesh.proximity.closest_point(c.mesh, joints[~inside])
            assert dist.max() < 0.02, (family, seed, dist.max())


def test_weights_are_a_sparse_partition_of_unity_rigid_inside_smooth_across(zoo):
    rigid, blended = [], []
    for (family, seed), c in zoo.items():
        w = c.weights
        assert w.shape == (c.n_vertices, c.skeleton.n_joints)
        assert (w >= 0).all() and np.allclose(w.sum(axis=1), 1.0)
        assert (np.count_nonzero(w, axis=1) <= 4).all(), (family, seed)
        rigid.append((w.max(axis=1) > 0.99).mean())
        blended.append(((w >= 0.05).sum(axis=1) > 1).mean())
        # joints with bones move vertices (DESIGN §7: a joint deforms its bones); only a
        # bone buried inside another part (a short neck under a head) may move none
        with_bones = [j for j in range(c.skeleton.n_joints) if c.skeleton.children[j]]
        assert (w[:, with_bones].max(axis=0) >= 0.05).mean() >= 0.9, (family, seed)
    assert np.mean(rigid) > 0.3 and np.mean(blended) > 0.2


def test_influences_follow_the_tree_not_the_straight_line(zoo):
    """A vertex's influences are tree neighbours of its main joint (within 2 + 2 bones),
    even where other parts are close in space."""
    for (family, seed), c in list(zoo.items())[::3]:
        sk = c.skeleton
        hops = _tree_hops(sk)
        main_joint = c.weights.argmax(axis=1)
        v, j = np.nonzero(c.weights)
        assert hops[main_joint[v], j].max() <= 4, (family, seed)


def _tree_hops(sk: Skeleton) -> np.ndarray:
    n = sk.n_joints
    hops = np.full((n, n), n, dtype=int)
    for start in range(n):
        hops[start, start] = 0
        frontier = [start]
        while frontier:
            nxt = []
            for a in frontier:
                for b in list(sk.children[a]) + ([sk.parents[a]] if sk.parents[a] >= 0 else []):
                    if hops[start, b] > hops[start, a] + 1:
                        hops[start, b] = hops[start, a] + 1
                        nxt.append(b)
            frontier = nxt
    return hops


def test_a_hand_resting_on_the_hip_is_moved_by_the_hand_only():
    """A thin chain whose tip (the hand) rests against a thick root part (the hip): neither
    part's skin takes weight from the other, although for part of the hip's skin the
    hand's bone is the Euclidean-nearest (that skin is in near contact)."""
    b = RigBuilder()
    root = b.joint("hip", [0.0, 0.0, 0.0])
    pts = [[0, 0, 0.5], [0.35, 0, 0.6], [0.45, 0, 0.2], [0.21, 0, 0.15]]
    arm = b.chain(
        ["arm_1", "arm_2", "arm_3", "hand"], root, pts, [0.15, 0.15, 0.05, 0.05, 0.04], connect=True
    )
    mesh, prims = mesh_primitives(b.primitives)
    sk = b.skeleton()
    w, part = paint_weights(mesh.vertices, sk, prims, PainterConfig())
    owner = np.array([p.owner for p in prims])[part]
    hand_skin, hip_skin = owner == arm[2], owner == root
    assert hand_skin.sum() > 50 and hip_skin.sum() > 50
    assert w[hand_skin, root].max() == 0.0
    assert w[hip_skin, arm[2]].max() == 0.0
    near = near_contact_mask(Character(mesh, sk, w))
    nearest = handle_distances(mesh.vertices, sk).argmin(axis=1)
    flagged = hip_skin & (nearest == arm[2])
    assert flagged.sum() > 5 and near[flagged].all()


def test_near_contact_is_common_across_the_zoo(zoo):
    shares = np.array([near_contact_share(c) for c in zoo.values()])
    assert ((shares > 0).mean()) > 0.5
    assert (shares < 0.5).all()


def test_near_contact_mask_on_a_chain_with_all_weight_on_the_first_joint(tube_character):
    c = tube_character
    sk = c.skeleton
    w = np.zeros_like(c.weights)
    w[:, 0] = 1.0
    wrong = Character(c.mesh, sk, w)
    z = c.vertices[:, 2]
    mask = near_contact_mask(wrong)
    z1 = sk.joints[1, 2]
    assert not mask[z < z1 - 0.02].any()
    assert mask[z > z1 + 0.02].all()
    assert not near_contact_mask(c).any()


def test_characters_pose_with_lbs(zoo):
    c = zoo[("biped", 0)]
    sk = c.skeleton
    identity = np.tile(np.eye(3), (sk.n_joints, 1, 1))
    rest = lbs.linear_blend_skinning(c.vertices, sk, c.weights, identity)
    assert np.allclose(rest, c.vertices)
    rot = lbs.random_rotations(sk.n_joints, np.random.default_rng(0), 30)
    posed = lbs.linear_blend_skinning(c.vertices, sk, c.weights, rot)
    assert np.isfinite(posed).all() and not np.allclose(posed, c.vertices)


def test_bad_family_or_seed_is_refused_clearly():
    with pytest.raises(ValueError, match=r"unknown zoo family 'unicorn'.*biped"):
        make_character("unicorn", 0)
    with pytest.raises(ValueError, match="non-negative integer"):
        make_character("biped", -1)
    with pytest.raises(ValueError, match="non-negative integer"):
        make_character("biped", 1.5)


def test_training_recipes_cannot_use_test_split_seeds():
    assert TEST_SEED_START == 1_000_000
    assert check_training_seeds(range(3)) == [0, 1, 2]
    assert check_training_seeds([TEST_SEED_START - 1]) == [TEST_SEED_START - 1]
    with pytest.raises(ValueError, match="1000000 is in the test split"):
        check_training_seeds([5, TEST_SEED_START, TEST_SEED_START + 7])
    with pytest.raises(ValueError, match="non-negative integer"):
        check_training_seeds([-3])


def test_test_split_characters_are_generated_like_any_other():
    c = make_character("fish", TEST_SEED_START)
    assert c.family == "fish" and 8 <= c.skeleton.n_joints <= 80


def test_iter_characters_walks_families_then_seeds():
    got = [(f, s, c.family) for f, s, c in iter_characters(["snake", "fish"], [4, 2])]
    assert got == [
        ("snake", 4, "snake"),
        ("snake", 2, "snake"),
        ("fish", 4, "fish"),
        ("fish", 2, "fish"),
    ]
    with pytest.raises(ValueError, match="unknown zoo family"):
        list(iter_characters(["biped", "yeti"], [0]))


# ---------------------------------------------------------------------------- statistics
def test_describe_character_counts_the_tree(tube_character):
    row = describe_character(tube_character, seed=7)
    assert list(row) == list(COLUMNS)
    assert row == {
        "family": "tube",
        "seed": 7,
        "n_joints": 4,
        "n_levels": 4,
        "max_branching": 1,
        "n_limbs": 1,
        "n_vertices": tube_character.n_vertices,
        "near_contact_share": 0.0,
    }


def test_summary_aggregates_per_family_then_all(zoo, tmp_path):
    rows = [describe_character(c, s) for (f, s), c in zoo.items() if f in ("bird", "snake")]
    summary = summary_rows(rows)
    assert [r["family"] for r in summary] == ["bird", "snake", "all"]
    assert summary[-1]["count"] == len(rows)
    birds = [r for r in rows if r["family"] == "bird"]
    assert summary[0]["n_joints_max"] == max(r["n_joints"] for r in birds)
    mean = np.mean([r["n_joints"] for r in birds])
    assert summary[0]["n_joints_mean"] == pytest.approx(mean, abs=1e-4)
    assert "| bird |" in format_table(summary)
    stats = {
        "format": "autoconnect-lite zoo statistics",
        "version": 1,
        "characters": rows,
        "summary": summary,
    }
    path = save_statistics(stats, tmp_path / "s.json")
    assert family_summary(load_statistics(path)) == summary
    (tmp_path / "bad.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="not a zoo statistics file"):
        load_statistics(tmp_path / "bad.json")
    with pytest.raises(FileNotFoundError):
        load_statistics(tmp_path / "missing.json")


def test_shipped_statistics_describe_1000_characters_of_the_current_zoo():
    stats = load_statistics()
    assert stats["count"] == len(stats["characters"]) == 1000
    assert stats["families"] == list(FAMILIES)
    assert [r["family"] for r in stats["summary"]] == list(FAMILIES) + ["all"]
    assert all(r["seed"] < TEST_SEED_START for r in stats["characters"])
    # the file is what the current generator makes (one row per family re-checked)
    for family in FAMILIES:
        row = next(r for r in stats["characters"] if r["family"] == family)
        now = describe_character(make_character(family, row["seed"]), row["seed"])
        share = now.pop("near_contact_share")
        assert share == pytest.approx(row["near_contact_share"], abs=1e-3)
        assert now == {k: v for k, v in row.items() if k != "near_contact_share"}


def test_zoo_stats_command_writes_json(tmp_path, capsys):
    out = tmp_path / "stats.json"
    assert main(["zoo-stats", "--count", "8", "--out", str(out), "--no-progress"]) == 0
    stats = load_statistics(out)
    assert stats["count"] == 8 and {r["family"] for r in stats["characters"]} == set(FAMILIES)
    assert "| all | 8 |" in capsys.readouterr().out
    assert main(["zoo-stats", "--count", "0"]) == 2
    assert main(["zoo-stats", "--count", "16", "--seed-start", str(TEST_SEED_START - 1)]) == 2
    assert "test split" in capsys.readouterr().err


def test_zoo_benchmark_prints_rates(capsys):
    assert main(["bench", "zoo", "--count", "1"]) == 0
    out = capsys.readouterr().out
    assert "overall" in out and all(f in out for f in FAMILIES)


# ---------------------------------------------------------------------------- samples
def test_shipped_samples_are_what_the_command_regenerates(tmp_path):
    io = pytest.importorskip("autoconnect_lite.io")
    from autoconnect_lite.commands.zoo_samples import readme, sample_file_name

    folder = DATA_SAMPLES / "characters"
    rows = []
    for family in FAMILIES:
        for seed in (0, 1):
            c = make_character(family, seed)
            rows.append(
                {
                    "family": family,
                    "seed": seed,
                    "V": c.n_vertices,
                    "J": c.skeleton.n_joints,
                    "file": sample_file_name(family, seed),
                }
            )
            if (family, seed) in (("biped", 0), ("dragon", 1)):
                path = io.save_character(c, tmp_path / rows[-1]["file"])
                _assert_same_file(io, path, folder / rows[-1]["file"])
    assert (folder / "README.md").read_text() == readme(rows)
    assert sorted(p.name for p in folder.glob("*.glb")) == sorted(r["file"] for r in rows)
    loaded = io.load_character(folder / "octopus_001.glb")
    assert loaded.skeleton.n_joints == next(r["J"] for r in rows if r["file"] == "octopus_001.glb")


def _assert_same_file(io, made, shipped):
    """Byte-identical on the machine type that made the samples. numpy's vectorized
    sin/cos/exp differ in the last bit between CPU generations (AVX-512 or not), so on
    another machine the file may differ in float bits only: then the characters must
    still agree to float32 precision."""
    if made.read_bytes() == shipped.read_bytes():
        return
    a, b = io.load_character(made), io.load_character(shipped)
    assert a.skeleton.names == b.skeleton.names
    assert np.array_equal(a.skeleton.parents, b.skeleton.parents)
    assert np.array_equal(a.mesh.faces, b.mesh.faces)
    assert np.allclose(a.vertices, b.vertices, atol=1e-5)
    assert np.allclose(a.skeleton.joints, b.skeleton.joints, atol=1e-5)
    assert np.allclose(a.weights, b.weights, atol=1e-4)
    warnings.warn(
        f"{shipped.name} regenerates equal up to float rounding, not byte for byte "
        "(this CPU's vectorized math differs from the one that made the samples)",
        stacklevel=2,
    )
