"""The topology-aware reward (DESIGN §5), its batched form, the pair rule (DESIGN §6), the bench."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from strategies import rewards, trees

from autoconnect_lite import Skeleton
from autoconnect_lite.benchmarks.reward import perturbed, random_skeleton
from autoconnect_lite.cli import main
from autoconnect_lite.dpo.pairs import preference_pairs
from autoconnect_lite.reward import RewardModel, TopologyReward, topology_reward, topology_rewards
from autoconnect_lite.scoring import metrics


@pytest.fixture
def gt():
    return random_skeleton(30, np.random.default_rng(10))


def test_ground_truth_scores_exactly_five(gt):
    r = topology_reward(gt, gt)
    assert (r.r_cd, r.r_ted, r.r_hjs, r.total) == (3.0, 1.0, 1.0, 5.0)
    assert r.valid and r.tree_edit_distance == 0 and r.iou == 1


def test_failed_decode_scores_zero(gt):
    r = topology_reward(None, gt)
    assert (r.r_cd, r.r_ted, r.r_hjs, r.total) == (0, 0, 0, 0) and not r.valid
    assert math.isnan(r.cd_j2j) and math.isnan(r.tree_edit_distance)
    assert r.as_dict()["valid"] == 0.0


def test_hand_computed_single_joints():
    a = Skeleton([[0, 0, 0]], [-1])
    near = topology_reward(Skeleton([[0.02, 0, 0]], [-1]), a)
    assert near.r_cd == pytest.approx(3 * (1 - 0.02 / 0.1))  # every CD is 0.02
    assert (near.r_ted, near.r_hjs) == (1.0, 1.0)
    assert near.total == pytest.approx(4.4)
    far = topology_reward(Skeleton([[0.2, 0, 0]], [-1]), a)  # CD 0.2 > 10 %: clipped at 0
    assert (far.r_cd, far.r_ted, far.r_hjs, far.total) == (0.0, 1.0, 0.0, 1.0)


def test_one_joint_edge_cases(gt):
    one = Skeleton([[0, 0, 0]], [-1])
    assert topology_reward(one, one).total == 5.0
    r = topology_reward(one, gt)  # a lone root against 30 joints: 29 insertions
    assert r.tree_edit_distance == gt.n_joints - 1
    assert r.r_ted == pytest.approx(1 - (gt.n_joints - 1) / (gt.n_joints + 1))
    # the lone joint matches the gt root (both at the origin), whose children it lacks
    assert r.iou == pytest.approx(2 / (1 + gt.n_joints)) and r.r_hjs == 0.0


def test_parts_follow_the_metrics(gt):
    rng = np.random.default_rng(11)
    for _ in range(10):
        p = perturbed(gt, rng)
        r = topology_reward(p, gt)
        cds = [metrics.cd_j2j(p, gt), metrics.cd_j2b(p, gt), metrics.cd_b2b(p, gt)]
        ted = metrics.tree_edit_distance(p, gt)
        hjs = metrics.hierarchical_jaccard(p, gt)
        assert r.r_cd == pytest.approx(sum(max(1 - c / 0.1, 0) for c in cds))
        assert r.r_ted == pytest.approx(max(0, 1 - ted / (p.n_joints + gt.n_joints)))
        assert r.r_hjs == pytest.approx(hjs)
        assert r.total == pytest.approx(r.r_cd + r.r_ted + r.r_hjs)
        assert 0 <= r.r_cd <= 3 and 0 <= r.r_ted <= 1 and 0 <= r.r_hjs <= 1
        assert r.iou == metrics.joint_matching_scores(p, gt).iou


def test_wrong_parent_is_punished_by_topology_not_chamfer():
    # a tail chain hanging from the pelvis; the prediction hangs its tip from the pelvis
    gt = Skeleton(
        [[0, 0, 0], [0, 0.05, 0], [0, 0.1, 0], [0, 0.15, 0], [0, 0, 0.1]], [-1, 0, 1, 2, 0]
    )
    wrong = Skeleton(gt.joints, [-1, 0, 1, 0, 0])
    r_ok, r_bad = topology_reward(gt, gt), topology_reward(wrong, gt)
    assert r_ok.r_cd - r_bad.r_cd < 0.25  # the new bone runs over the old ones
    assert r_bad.r_ted < r_ok.r_ted and r_bad.r_hjs < r_ok.r_hjs - 0.2


def test_batched_equals_single_and_prepares_gt_once(gt, monkeypatch):
    rng = np.random.default_rng(12)
    cands = [perturbed(gt, rng) for _ in range(5)] + [None, gt.with_joints(gt.joints)]
    single = [topology_reward(c, gt) for c in cands]
    calls = []
    real = metrics.bone_samples
    monkeypatch.setattr(metrics, "bone_samples", lambda sk, *a: calls.append(sk) or real(sk, *a))
    model = RewardModel(gt)
    batched = model.score_many(cands)
    assert sum(c is gt for c in calls) == 1  # the gt's samples are built once

    def same(a, b):
        return all(
            np.array_equal(list(x.as_dict().values()), list(y.as_dict().values()), equal_nan=True)
            for x, y in zip(a, b, strict=True)
        )

    assert same(batched, single) and same(topology_rewards(cands, gt), single)
    assert np.array_equal(model.totals(cands), [r.total for r in single])


def test_same_shape_candidates_share_the_tree_edit_distance(gt):
    rng = np.random.default_rng(13)
    base = perturbed(gt, rng)
    noise = [rng.normal(0, 1e-5, base.joints.shape) for _ in range(4)]
    copies = [base.with_joints(base.joints + n) for n in noise]
    rewards = RewardModel(gt).score_many(copies)
    assert {r.tree_edit_distance for r in rewards} == {metrics.tree_edit_distance(base, gt)}


def test_bad_candidates_are_rejected(gt):
    with pytest.raises(ValueError, match="Skeleton or None"):
        RewardModel(gt)([[0, 0, 0]])
    with pytest.raises(ValueError, match="ground truth must be a Skeleton"):
        topology_reward(gt, None)
    failed = TopologyReward.failed()
    assert (failed.r_cd, failed.r_ted, failed.r_hjs, failed.total, failed.valid) == (
        0,
        0,
        0,
        0,
        False,
    )
    undefined = (
        "cd_j2j",
        "cd_j2b",
        "cd_b2b",
        "tree_edit_distance",
        "hierarchical_jaccard",
        "iou",
        "precision",
        "recall",
    )
    assert all(math.isnan(getattr(failed, k)) for k in undefined)
    np.testing.assert_equal(RewardModel(gt)(None).as_dict(), failed.as_dict())


# ---------------------------------------------------------------------- preference pairs
def test_pairs_rule():
    assert preference_pairs([4.6, 3.9, 2.1, 4.5]) == [(0, 1), (0, 2), (1, 2), (3, 1), (3, 2)]
    assert preference_pairs([2.9, 1.0]) == []  # both below the threshold
    assert preference_pairs([3.0, 1.0]) == [(0, 1)]  # "below" is strict
    assert preference_pairs([4.0, 3.5]) == []  # a difference of exactly the margin
    assert preference_pairs([3.5, 4.0], margin=0.4) == [(1, 0)]  # (better, worse)
    assert preference_pairs([]) == [] and preference_pairs([5.0]) == []


def test_pairs_match_the_definition_on_random_rewards():
    rng = np.random.default_rng(14)
    for _ in range(50):
        r = rng.uniform(0, 5, int(rng.integers(2, 8)))
        expected = [
            (i, j) if r[i] > r[j] else (j, i)
            for i in range(len(r))
            for j in range(i + 1, len(r))
            if not (r[i] < 3 and r[j] < 3) and abs(r[i] - r[j]) > 0.5
        ]
        assert preference_pairs(r) == expected


def test_pairs_bad_input():
    with pytest.raises(ValueError, match="reward 1 is not finite"):
        preference_pairs([4.0, float("nan")])
    with pytest.raises(ValueError, match="margin"):
        preference_pairs([4.0, 2.0], margin=-1)
    with pytest.raises(ValueError, match="1-D"):
        preference_pairs([[4.0, 2.0]])


# ---------------------------------------------------------------------- benchmark
def test_bench_reward_prints_rates(capsys):
    args = ["bench", "reward", "--joints", "12", "--candidates", "10", "--zoo-candidates"]
    assert main(args + ["0"]) == 0
    out = capsys.readouterr().out
    assert "single" in out and "batched" in out and "rewards/s" in out and "zoo" not in out
    assert main(args + ["1"]) == 0
    assert "dragon" in capsys.readouterr().out
    assert main(["bench", "reward", "--joints", "1"]) == 2


# ---------------------------------------------------------------------- properties
@settings(max_examples=40, deadline=None)
@given(trees(max_joints=25), trees(max_joints=25))
def test_reward_properties(p, g):
    r = topology_reward(p, g)
    assert 0 <= r.r_cd <= 3 and 0 <= r.r_ted <= 1 and 0 <= r.r_hjs <= 1
    assert r.total == pytest.approx(r.r_cd + r.r_ted + r.r_hjs)
    assert r.r_ted == pytest.approx(max(0.0, 1 - r.tree_edit_distance / (p.n_joints + g.n_joints)))
    assert RewardModel(g)(p) == r
    assert topology_reward(g, g).total == 5


@settings(max_examples=100, deadline=None)
@given(rewards)
def test_pairs_properties(r):
    pairs = preference_pairs(r)
    assert len(set(pairs)) == len(pairs)
    for better, worse in pairs:
        assert r[better] - r[worse] > 0.5
        assert max(r[better], r[worse]) >= 3.0
    kept = {frozenset(pair) for pair in pairs}
    for i in range(len(r)):
        for j in range(i + 1, len(r)):
            qualifies = abs(r[i] - r[j]) > 0.5 and max(r[i], r[j]) >= 3.0
            assert (frozenset((i, j)) in kept) == qualifies
