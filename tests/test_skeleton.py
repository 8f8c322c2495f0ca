"""The skeleton model: validation, levels, canonical child order, BFS, subtrees."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import trees

from autoconnect_lite import Skeleton, SkeletonError
from autoconnect_lite.skeleton import dequantize, handle_distances, nearest_handle_segment, quantize


@settings(max_examples=60, deadline=None)
@given(trees())
def test_tree_invariants(sk: Skeleton):
    j = sk.n_joints
    assert len(sk.bones) == j - 1
    assert sorted(sk.bfs_order.tolist()) == list(range(j))
    assert sk.bfs_order[0] == sk.root
    # levels: the root is 0, each child one below its parent
    assert sk.levels[sk.root] == 0
    for p, c in sk.bones:
        assert sk.levels[c] == sk.levels[p] + 1
    # BFS visits levels in non-decreasing order; level_members partition the joints
    assert np.all(np.diff(sk.levels[sk.bfs_order]) >= 0)
    assert sum(len(m) for m in sk.level_members) == j
    assert sk.n_levels == len(sk.level_members)
    # children lists agree with parents
    assert sorted(c for ks in sk.children for c in ks) == sorted(set(range(j)) - {sk.root})
    for p, ks in enumerate(sk.children):
        assert all(sk.parents[c] == p for c in ks)
    # subtree of the root is everything; a subtree is closed under children
    assert sorted(sk.subtree(sk.root).tolist()) == list(range(j))
    for joint in range(j):
        sub = set(sk.subtree(joint).tolist())
        assert all(set(sk.children[k]) <= sub for k in sub)
        assert sk.root not in sub or joint == sk.root


@settings(max_examples=60, deadline=None)
@given(trees())
def test_canonical_child_order_is_quantized_zyx_then_index(sk: Skeleton):
    q = quantize(sk.joints)
    for ks in sk.children:
        keys = [(q[c, 2], q[c, 1], q[c, 0], c) for c in ks]
        assert keys == sorted(keys)


@settings(max_examples=40, deadline=None)
@given(trees())
def test_reordered_to_bfs_keeps_the_tree(sk: Skeleton):
    re = sk.reordered(sk.bfs_order)
    assert re.root == 0
    assert np.array_equal(re.bfs_order, np.arange(sk.n_joints))
    # same bones, expressed through names
    names = lambda s: sorted((s.names[p], s.names[c]) for p, c in s.bones)
    assert names(re) == names(sk)
    assert np.allclose(re.joints[re.index(sk.names[sk.root])], sk.joints[sk.root])


def test_small_example():
    #        0 (root, z=0)
    #      /   \
    #  2 (z=.3) 1 (z=.1)   -> canonical order: 1 before 2 (lower z first)
    #     |
    #     3
    sk = Skeleton([[0, 0, 0], [0.1, 0, 0.1], [-0.1, 0, 0.3], [-0.1, 0, 0.4]], [-1, 0, 0, 2])
    assert sk.children[0] == (1, 2)
    assert sk.bfs_order.tolist() == [0, 1, 2, 3]
    assert sk.levels.tolist() == [0, 1, 1, 2]
    assert sk.level_members == ((0,), (1, 2), (3,))
    assert sk.leaves.tolist() == [1, 3]
    assert sk.subtree(2).tolist() == [2, 3]
    assert sk.ancestors(3) == [2, 0]
    assert sk.bones.tolist() == [[0, 1], [0, 2], [2, 3]]
    assert np.allclose(sk.bone_lengths, [np.sqrt(0.02), np.sqrt(0.1), 0.1])


def test_ties_in_quantized_position_break_by_index():
    # children 1 and 2 fall in the same 7-bit bin: index order decides
    sk = Skeleton([[0, 0, 0], [0.001, 0, 0.2], [0.0, 0, 0.2001], [0, 0, 0.1]], [-1, 0, 0, 0])
    assert sk.children[0] == (3, 1, 2)


def test_single_joint():
    sk = Skeleton([[0.0, 0.0, 0.0]], [-1])
    assert sk.n_levels == 1 and len(sk.bones) == 0 and sk.leaves.tolist() == [0]


def test_quantize_matches_design():
    x = np.array([-0.5, -0.4999, 0.0, 0.4999, 0.5, 2.0, -3.0])
    pts = np.stack([x, x, x], axis=1)
    d = quantize(pts)[:, 0]
    assert d.tolist() == [0, 0, 64, 127, 127, 127, 0]
    centres = dequantize(np.arange(128)[:, None].repeat(3, 1))
    assert np.array_equal(quantize(centres)[:, 0], np.arange(128))
    assert np.isclose(centres[0, 0], 0.5 / 128 - 0.5)


@pytest.mark.parametrize(
    "joints, parents, match",
    [
        ([[0, 0, 0], [0, 0, 1]], [-1, -1], "exactly one joint must have parent -1"),
        ([[0, 0, 0], [0, 0, 1]], [-1, 1], "joint 1 is its own parent"),
        ([[0, 0, 0], [0, 0, 1]], [1, 0], "exactly one joint"),
        ([[0, 0, 0], [0, 0, 1], [0, 0, 2]], [-1, 2, 1], "cycle"),
        ([[0, 0, 0], [0, 0, 1]], [-1, 5], "joint 1 has parent 5"),
        ([[0, 0, 0], [0, np.nan, 1]], [-1, 0], "joint 1 has a non-finite coordinate"),
        ([[0, 0, 0], [0, np.inf, 1]], [-1, 0], "non-finite"),
        ([[0, 0], [0, 1]], [-1, 0], r"shape \(J, 3\)"),
        (np.zeros((0, 3)), [], "at least one joint"),
        ([[0, 0, 0], [0, 0, 1]], [-1], r"parents must have shape \(2,\)"),
        ([[0, 0, 0], [0, 0, 1]], [-1, 0.5], "non-integer parent"),
        ([["a", 0, 0]], [-1], "array of numbers"),
    ],
)
def test_invalid_input_names_the_problem(joints, parents, match):
    with pytest.raises(SkeletonError, match=match):
        Skeleton(joints, parents)


def test_cycle_message_names_the_joints():
    with pytest.raises(SkeletonError) as err:
        Skeleton(np.zeros((4, 3)), [-1, 3, 1, 2], names=["hip", "a", "b", "c"])
    assert "'a'" in str(err.value) and "tree" in str(err.value)


def test_names_are_checked():
    with pytest.raises(SkeletonError, match="share the name 'x'"):
        Skeleton(np.zeros((2, 3)), [-1, 0], names=["x", "x"])
    with pytest.raises(SkeletonError, match="got 1 names for 2 joints"):
        Skeleton(np.zeros((2, 3)), [-1, 0], names=["x"])
    with pytest.raises(KeyError, match="no joint named 'y'"):
        Skeleton(np.zeros((2, 3)), [-1, 0], names=["x", "z"]).index("y")


def test_skeleton_is_immutable():
    sk = Skeleton(np.zeros((2, 3)), [-1, 0])
    with pytest.raises(ValueError):
        sk.joints[0, 0] = 1.0
    with pytest.raises(ValueError):
        sk.parents[1] = -1


def test_skeleton_error_is_a_value_error():
    assert issubclass(SkeletonError, ValueError)


@settings(max_examples=60, deadline=None)
@given(trees())
def test_removing_leaves_keeps_the_rest_of_the_tree(sk: Skeleton):
    drop = [int(j) for j in sk.leaves if j != sk.root][::2]
    short, kept = sk.without_leaves(drop)
    assert short.n_joints == sk.n_joints - len(drop)
    np.testing.assert_array_equal(short.joints, sk.joints[kept])
    # every kept joint keeps its parent (renumbered)
    for new, old in enumerate(kept):
        p = sk.parents[old]
        assert (short.parents[new] == -1) if p < 0 else (kept[short.parents[new]] == p)


def test_only_leaves_other_than_the_root_can_be_removed():
    sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2]], [-1, 0, 1])
    with pytest.raises(SkeletonError, match="joint 1 is not a leaf"):
        sk.without_leaves([1])
    with pytest.raises(SkeletonError, match="repeated"):
        sk.without_leaves([2, 2])
    with pytest.raises(SkeletonError, match="out of range"):
        sk.without_leaves([3])
    single = Skeleton([[0, 0, 0]], [-1])
    with pytest.raises(SkeletonError, match="joint 0 is not a leaf other than the root"):
        single.without_leaves([0])


# ---------------------------------------------------------------------- handles (DESIGN §7)
def _brute_handle_distances(points, sk: Skeleton, samples: int = 2001):
    """Distance from each point to the nearest of many points sampled on each handle: a
    joint's bones (to each child) or, for a leaf, its own point. Returns the distances
    and the largest gap between neighbouring samples (the reference's resolution)."""
    t = np.linspace(0.0, 1.0, samples)[:, None]
    out = np.empty((len(points), sk.n_joints))
    gap = 0.0
    for j in range(sk.n_joints):
        handle = [sk.joints[j][None]]
        for c in sk.children[j]:
            handle.append(sk.joints[j] + t * (sk.joints[c] - sk.joints[j]))
            gap = max(gap, float(np.linalg.norm(sk.joints[c] - sk.joints[j])) / (samples - 1))
        handle = np.concatenate(handle)
        out[:, j] = np.linalg.norm(points[:, None] - handle[None], axis=2).min(axis=1)
    return out, gap


@settings(max_examples=40, deadline=None)
@given(trees(max_joints=12), st.integers(0, 2**31 - 1))
def test_handle_distances_match_a_brute_force_reference(sk: Skeleton, seed):
    pts = np.random.default_rng(seed).uniform(-0.7, 0.7, size=(25, 3))
    got = handle_distances(pts, sk)
    want, gap = _brute_handle_distances(pts, sk)
    assert got.shape == (25, sk.n_joints)
    # the true distance is at most the sampled one, and less by at most half a sample gap
    assert (got <= want + 1e-12).all()
    np.testing.assert_allclose(got, want, atol=gap / 2 + 1e-12, rtol=0)
    # the far end of the nearest segment is a child of the joint, or the leaf itself
    _, ends = nearest_handle_segment(pts, sk)
    for j in range(sk.n_joints):
        allowed = sk.joints[list(sk.children[j]) or [j]]
        assert (np.abs(ends[:, j, None] - allowed[None]).max(axis=2).min(axis=1) == 0).all()


def test_handle_distances_by_hand():
    sk = Skeleton([[0, 0, 0], [0, 0, 1], [1, 0, 1]], [-1, 0, 1])
    d = handle_distances(np.array([[0.5, 0, 0.5], [2, 0, 1]]), sk)
    np.testing.assert_allclose(d[0], [0.5, 0.5, np.hypot(0.5, 0.5)])
    np.testing.assert_allclose(d[1], [np.hypot(2, 0), 1.0, 1.0])


@pytest.mark.parametrize(
    ("points", "match"),
    [(np.zeros((4, 2)), r"shape \(V, 3\)"), ([[0.0, np.nan, 0.0]], "point 0 is not finite")],
)
def test_handle_distances_reject_bad_points(points, match):
    with pytest.raises(ValueError, match=match):
        handle_distances(points, Skeleton([[0, 0, 0]], [-1]))
