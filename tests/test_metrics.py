"""Skeleton metrics against DESIGN §4: hand-computed cases, brute force, edge cases."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist
from strategies import trees

from autoconnect_lite import Skeleton
from autoconnect_lite.metrics import (
    SkeletonGeometry,
    bone_samples,
    cd_b2b,
    cd_j2b,
    cd_j2j,
    hierarchical_jaccard,
    joint_matching_scores,
    tree_edit_distance,
    tree_edit_script,
)


def random_skeleton(rng, n, spread=0.3):
    parents = [-1] + [int(rng.integers(0, i)) for i in range(1, n)]
    return Skeleton(rng.uniform(-spread, spread, (n, 3)), parents)


def chain(n, dz=0.05):
    return Skeleton([[0, 0, i * dz] for i in range(n)], [-1] + list(range(n - 1)))


def star(n):
    """A root with n - 1 leaf children spread along x."""
    joints = [[0, 0, 0]] + [[0.1 * (i - n / 2), 0, 0.1] for i in range(1, n)]
    return Skeleton(joints, [-1] + [0] * (n - 1))


# ---------------------------------------------------------------------- bone samples
def test_bone_samples_count_spacing_and_ends():
    sk = Skeleton([[0, 0, 0], [0, 0, 0.1], [0.0123, 0, 0.1]], [-1, 0, 1])
    s = bone_samples(sk)
    k0 = round(0.1 / 0.005) + 1
    k1 = round(0.0123 / 0.005) + 1
    assert len(s) == k0 + k1 == 21 + 3
    first, second = s[:k0], s[k0:]
    assert np.array_equal(first[0], sk.joints[0]) and np.array_equal(first[-1], sk.joints[1])
    assert np.array_equal(second[0], sk.joints[1]) and np.array_equal(second[-1], sk.joints[2])
    assert np.allclose(np.diff(first[:, 2]), 0.1 / (k0 - 1))
    assert np.allclose(np.diff(second[:, 0]), 0.0123 / (k1 - 1))


def test_bone_samples_one_joint_and_zero_length_bone():
    one = Skeleton([[0.1, 0.2, 0.3]], [-1])
    assert np.array_equal(bone_samples(one), one.joints)
    zero = Skeleton([[0.1, 0, 0], [0.1, 0, 0]], [-1, 0])
    assert bone_samples(zero).shape == (1, 3)


# ---------------------------------------------------------------------- Chamfer
def brute_cd(p, g):
    def one_way(a, b):
        return cdist(a, b).min(axis=1).mean()

    sp, sg = bone_samples(p), bone_samples(g)
    jp, jg = p.joints, g.joints
    return (
        0.5 * (one_way(jp, jg) + one_way(jg, jp)),
        0.5 * (one_way(jp, sg) + one_way(jg, sp)),
        0.5 * (one_way(sp, sg) + one_way(sg, sp)),
    )


def test_chamfer_hand_computed_joint_against_bone():
    gt = Skeleton([[0, 0, 0], [0, 0, 0.1]], [-1, 0])
    pred = Skeleton([[0.03, 0, 0.05]], [-1])
    r = math.hypot(0.03, 0.05)
    assert cd_j2j(pred, gt) == pytest.approx(r)
    # the joint lies 0.03 from the sample at z = 0.05; gt joints are r from the pred joint
    assert cd_j2b(pred, gt) == pytest.approx(0.5 * (0.03 + r))
    z = np.linspace(0, 0.1, 21)
    assert cd_b2b(pred, gt) == pytest.approx(0.5 * (0.03 + np.hypot(0.03, z - 0.05).mean()))


def test_chamfer_matches_brute_force_and_is_symmetric():
    rng = np.random.default_rng(1)
    for _ in range(20):
        p = random_skeleton(rng, int(rng.integers(1, 12)))
        g = random_skeleton(rng, int(rng.integers(1, 12)))
        got = (cd_j2j(p, g), cd_j2b(p, g), cd_b2b(p, g))
        assert np.allclose(got, brute_cd(p, g), atol=1e-12)
        assert np.allclose(got, (cd_j2j(g, p), cd_j2b(g, p), cd_b2b(g, p)), atol=1e-12)


def test_chamfer_identical_is_zero_and_geometry_objects_accepted():
    rng = np.random.default_rng(2)
    g = random_skeleton(rng, 15)
    geo = SkeletonGeometry(g)
    assert cd_j2j(g, g) == 0 and cd_j2b(g, geo) == 0 and cd_b2b(geo, geo) == 0


def test_chamfer_of_single_joints_is_their_distance():
    a = Skeleton([[0, 0, 0]], [-1])
    b = Skeleton([[0.03, 0.04, 0]], [-1])
    for f in (cd_j2j, cd_j2b, cd_b2b):
        assert f(a, b) == pytest.approx(0.05)


# ---------------------------------------------------------------------- joint matching
def test_matching_is_hungarian_not_greedy():
    # greedy nearest-first would pair p1-g0 (0.005) and then p0-g1 (0.075 > tau): TP = 1;
    # the minimum total assignment pairs p0-g0 and p1-g1 (0.035 each): TP = 2
    pred = Skeleton([[0, 0, 0], [0.04, 0, 0]], [-1, 0])
    gt = Skeleton([[0.035, 0, 0], [0.075, 0, 0]], [-1, 0])
    m = joint_matching_scores(pred, gt)
    assert m.tp == 2 and m.iou == 1 and m.precision == 1 and m.recall == 1
    assert m.pairs.tolist() == [[0, 0], [1, 1]]


def test_matching_scores_hand_computed_and_tau_strict():
    pred = Skeleton([[0, 0, 0], [0.3, 0, 0], [0, 0.3, 0]], [-1, 0, 0])
    gt = Skeleton([[0.01, 0, 0], [-0.3, 0, 0]], [-1, 0])
    m = joint_matching_scores(pred, gt)
    assert m.tp == 1
    assert (m.iou, m.precision, m.recall) == pytest.approx((2 / 5, 1 / 3, 1 / 2))
    at_tau = Skeleton([[0.05, 0, 0]], [-1])
    assert joint_matching_scores(Skeleton([[0, 0, 0]], [-1]), at_tau).tp == 0  # d == tau
    assert joint_matching_scores(Skeleton([[0, 0, 0]], [-1]), at_tau, tau=0.06).tp == 1


def test_matching_no_matches_and_identical():
    rng = np.random.default_rng(3)
    g = random_skeleton(rng, 10)
    far = g.transformed(1.0, [1.0, 0, 0])
    m = joint_matching_scores(far, g)
    assert m.tp == 0 and m.iou == 0 and m.precision == 0 and m.recall == 0
    same = joint_matching_scores(g, g)
    assert same.iou == same.precision == same.recall == 1


def test_bad_inputs_name_the_problem():
    g = chain(3)
    with pytest.raises(ValueError, match="expected a Skeleton, got NoneType"):
        cd_j2j(None, g)
    with pytest.raises(ValueError, match="tau must be a positive"):
        joint_matching_scores(g, g, tau=0)
    with pytest.raises(ValueError, match="tau"):
        hierarchical_jaccard(g, g, tau=float("nan"))


# ---------------------------------------------------------------------- tree edit distance
def as_nested(sk: Skeleton, j=None):
    """The ordered tree as nested tuples (a node is the tuple of its children)."""
    j = sk.root if j is None else j
    return tuple(as_nested(sk, c) for c in sk.children[j])


def size(forest):
    return sum(1 + size(t) for t in forest)


@functools.cache
def brute_ted(f, g):
    """Ordered forest edit distance by the textbook recursion on the rightmost trees:
    delete the rightmost root of f, insert the rightmost root of g, or map them (cost 0)."""
    if not f and not g:
        return 0
    if not f:
        return size(g)
    if not g:
        return size(f)
    v, w = f[-1], g[-1]
    return min(
        brute_ted(f[:-1] + v, g) + 1,
        brute_ted(f, g[:-1] + w) + 1,
        brute_ted(v, w) + brute_ted(f[:-1], g[:-1]),
    )


def test_ted_matches_brute_force_on_small_trees():
    rng = np.random.default_rng(4)
    for _ in range(150):
        p = random_skeleton(rng, int(rng.integers(1, 8)))
        g = random_skeleton(rng, int(rng.integers(1, 8)))
        expected = brute_ted((as_nested(p),), (as_nested(g),))
        assert tree_edit_distance(p, g) == expected
        assert tree_edit_distance(g, p) == expected


def test_ted_closed_forms():
    for n in range(1, 7):
        for m in range(1, 7):
            assert tree_edit_distance(chain(n), chain(m)) == abs(n - m)
    for n in range(3, 9):  # only the root and one leaf of a star can map into a chain
        assert tree_edit_distance(star(n), chain(n)) == 2 * n - 4
    assert tree_edit_distance(Skeleton([[0, 0, 0]], [-1]), star(6)) == 5


def test_ted_uses_canonical_child_order():
    # the root has a leaf child and a child with a grandchild; canonical order sorts the
    # children by height, so lifting the leaf above the other branch mirrors the tree
    low_leaf = Skeleton([[0, 0, 0], [-0.2, 0, 0.1], [0.2, 0, 0.2], [0.2, 0, 0.3]], [-1, 0, 0, 2])
    high_leaf = low_leaf.with_joints(low_leaf.joints + [[0, 0, 0], [0, 0, 0.3], [0, 0, 0], [0] * 3])
    assert low_leaf.children[0] == (1, 2) and high_leaf.children[0] == (2, 1)
    expected = brute_ted((as_nested(low_leaf),), (as_nested(high_leaf),))
    assert expected == 2  # ordered: mirrored trees are not equal
    assert tree_edit_distance(low_leaf, high_leaf) == expected


def test_ted_ignores_positions_and_numbering():
    rng = np.random.default_rng(5)
    g = random_skeleton(rng, 12)
    p = random_skeleton(rng, 9)
    perm = np.concatenate([[p.root], rng.permutation(np.delete(np.arange(9), p.root))])
    assert tree_edit_distance(p.reordered(perm), g) == tree_edit_distance(p, g)
    # a shift by whole bins keeps every quantized position's order: the same ordered tree
    shifted = g.transformed(1.0, np.array([2, -3, 1]) / 128)
    assert shifted.children == g.children
    assert tree_edit_distance(g, shifted) == tree_edit_distance(shifted, g) == 0
    # scaling can swap siblings in the canonical order: TED is then that of the ordered trees
    scaled = g.transformed(0.5, [0.1, 0, 0])
    assert tree_edit_distance(g, scaled) == brute_ted((as_nested(g),), (as_nested(scaled),))


def postorder(sk: Skeleton, j=None) -> list[int]:
    j = sk.root if j is None else j
    return [k for c in sk.children[j] for k in postorder(sk, c)] + [j]


def assert_valid_script(p: Skeleton, g: Skeleton, dist: int, ops) -> None:
    """``ops`` is an edit script of cost ``dist``: every joint deleted, inserted or matched
    once, and the matches form an ordered tree mapping (ancestry and sibling order kept)."""
    kinds = [o.kind for o in ops]
    assert kinds.count("delete") + kinds.count("insert") == dist
    pred_seen = sorted(o.pred for o in ops if o.pred is not None)
    gt_seen = sorted(o.gt for o in ops if o.gt is not None)
    assert pred_seen == list(range(p.n_joints)) and gt_seen == list(range(g.n_joints))
    matched = [(o.pred, o.gt) for o in ops if o.kind == "match"]
    assert 2 * len(matched) == p.n_joints + g.n_joints - dist
    for p1, g1 in matched:  # a tree mapping preserves ancestry
        for p2, g2 in matched:
            assert (p1 in p.ancestors(p2)) == (g1 in g.ancestors(g2))
    p_pos = {j: k for k, j in enumerate(postorder(p))}
    g_pos = {j: k for k, j in enumerate(postorder(g))}
    in_order = [g_pos[gj] for pj, gj in sorted(matched, key=lambda m: p_pos[m[0]])]
    assert in_order == sorted(in_order)  # ... and the order of siblings (post-order kept)


def test_edit_script_is_a_valid_alignment():
    rng = np.random.default_rng(6)
    for k in range(36):
        n = 30 if k < 6 else 10  # a few larger trees
        p = random_skeleton(rng, int(rng.integers(1, n)))
        g = random_skeleton(rng, int(rng.integers(1, n)))
        dist, ops = tree_edit_script(p, g)
        assert dist == tree_edit_distance(p, g)
        assert_valid_script(p, g, dist, ops)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 9), st.integers(1, 9), st.integers(0, 2**32 - 1))
def test_edit_script_costs_the_zss_distance(n, m, seed):
    """On random trees the script's cost is zss's distance, which is the brute force's."""
    rng = np.random.default_rng(seed)
    p, g = random_skeleton(rng, n), random_skeleton(rng, m)
    dist, ops = tree_edit_script(p, g)
    assert dist == tree_edit_distance(p, g) == brute_ted((as_nested(p),), (as_nested(g),))
    assert_valid_script(p, g, dist, ops)


# ---------------------------------------------------------------------- HJS
def test_hjs_identical_and_one_joint():
    rng = np.random.default_rng(7)
    g = random_skeleton(rng, 14)
    assert hierarchical_jaccard(g, g) == 1.0
    one = Skeleton([[0, 0, 0]], [-1])
    assert hierarchical_jaccard(one, Skeleton([[0.01, 0, 0]], [-1])) == 1.0
    assert hierarchical_jaccard(one, Skeleton([[0.3, 0, 0]], [-1])) == 0.0  # no match


def test_hjs_spurious_child_enlarges_the_union():
    gt = Skeleton([[0, 0, 0], [-0.2, 0, 0.1], [0.2, 0, 0.1]], [-1, 0, 0])
    pred = Skeleton([[0, 0, 0], [-0.2, 0, 0.1], [0.2, 0, 0.1], [0, 0.3, 0.1]], [-1, 0, 0, 0])
    # root: {a, b, spurious} vs {a, b} -> 2/3; a, b: leaves on both sides -> 1
    assert hierarchical_jaccard(pred, gt) == pytest.approx((2 / 3 + 1 + 1) / 3)


def test_hjs_wrong_parent():
    gt = Skeleton([[0, 0, 0], [0, 0, 0.2], [0, 0, 0.4]], [-1, 0, 1])  # root - a - b
    pred = Skeleton(gt.joints, [-1, 0, 0])  # b re-attached to the root
    # root: {a, b} vs {a} -> 1/2; a: {} vs {b} -> 0; b: leaf vs leaf -> 1
    assert hierarchical_jaccard(pred, gt) == pytest.approx(0.5)
    assert hierarchical_jaccard(gt, pred) == pytest.approx(0.5)


# ---------------------------------------------------------------------- real rigs
@pytest.mark.real_rigs
def test_metrics_on_real_rigs(real_rigs):
    from autoconnect_lite import normalize
    from autoconnect_lite.io import load_character
    from autoconnect_lite.reward import topology_reward
    from autoconnect_lite.scoring.perturb import Perturbation, reattach

    for name in ("CesiumMan.glb", "Fox.glb", "KayKit_Knight.glb"):
        character = load_character(real_rigs / name)
        _, gt, _ = normalize(character.mesh, character.skeleton)
        assert topology_reward(gt, gt).total == 5.0, name
        small, large = (
            topology_reward(Perturbation(jitter=s, seed=0).apply(gt), gt) for s in (0.005, 0.02)
        )
        assert 3.0 > small.r_cd > large.r_cd, name
        leaf = next(int(j) for j in gt.leaves[::-1] if gt.parents[j] != gt.root)
        moved = reattach(gt, leaf, gt.root)
        r = topology_reward(moved, gt)
        assert cd_j2j(moved, gt) == 0 and r.total < 5.0, name


# ---------------------------------------------------------------------- properties
@settings(max_examples=40, deadline=None)
@given(trees(max_joints=25), trees(max_joints=25))
def test_metric_properties(p, g):
    for cd in (cd_j2j, cd_j2b, cd_b2b):
        assert cd(p, g) == pytest.approx(cd(g, p)) and cd(p, g) >= 0
        assert cd(p, p) == 0
    m = joint_matching_scores(p, g)
    assert 0 <= m.precision <= 1 and 0 <= m.recall <= 1 and 0 <= m.iou <= 1
    ted = tree_edit_distance(p, g)
    assert ted == tree_edit_distance(g, p)
    assert abs(p.n_joints - g.n_joints) <= ted <= p.n_joints + g.n_joints - 2
    assert tree_edit_distance(p, p) == 0
    assert 0 <= hierarchical_jaccard(p, g) <= 1
    assert hierarchical_jaccard(p, p) == 1
    self_match = joint_matching_scores(p, p)
    assert (self_match.iou, self_match.precision, self_match.recall) == (1, 1, 1)


@settings(max_examples=60, deadline=None)
@given(trees(max_joints=6), trees(max_joints=6))
def test_ted_is_the_ordered_tree_edit_distance(p, g):
    assert tree_edit_distance(p, g) == brute_ted((as_nested(p),), (as_nested(g),))
