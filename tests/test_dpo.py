"""The DPO losses of DESIGN §6: hand computations, gradients, log-prob masking."""

from __future__ import annotations

import math

import pytest
import torch

from autoconnect_lite.dpo import (
    dpo_loss,
    dpo_positive_loss,
    implicit_rewards,
    ipo_loss,
    preference_pairs,
    reward_weighted_dpo_loss,
    sequence_log_probs,
    stage2_loss,
)


def test_reward_weighted_loss_matches_a_hand_computation():
    pg, pb = torch.tensor([-10.0, -5.0]), torch.tensor([-12.0, -4.0])
    rg, rb = torch.tensor([-11.0, -6.0]), torch.tensor([-11.0, -5.0])
    good, bad = torch.tensor([4.5, 3.2]), torch.tensor([2.0, 1.0])
    beta = 0.3
    expected = 0.0
    for i in range(2):
        m = (pg[i] - rg[i]) - (pb[i] - rb[i])
        expected += -math.log(1 / (1 + math.exp(-beta * float(m)))) * float(good[i] - bad[i])
    expected /= 2
    got = reward_weighted_dpo_loss(pg, pb, rg, rb, good, bad, beta=beta)
    assert got.shape == ()
    assert math.isclose(float(got), expected, rel_tol=1e-6)


def test_plain_dpo_is_the_unweighted_mean():
    pg, pb, rg, rb = (torch.randn(5, generator=torch.Generator().manual_seed(i)) for i in range(4))
    ones = torch.ones(5)
    assert torch.isclose(
        dpo_loss(pg, pb, rg, rb), reward_weighted_dpo_loss(pg, pb, rg, rb, ones * 2, ones)
    )
    # at policy == reference the loss is log 2 per unit of gap
    z = torch.zeros(3)
    assert math.isclose(float(dpo_loss(z, z, z, z)), math.log(2), rel_tol=1e-6)


def test_gradient_raises_the_preferred_sequence_and_lowers_the_other():
    pg = torch.tensor([-3.0], requires_grad=True)
    pb = torch.tensor([-3.0], requires_grad=True)
    ref = torch.tensor([-3.0])
    loss = reward_weighted_dpo_loss(pg, pb, ref, ref, torch.tensor([4.0]), torch.tensor([2.0]))
    loss.backward()
    assert pg.grad.item() < 0 < pb.grad.item()  # descent raises log pi(y_g), lowers log pi(y_b)
    # a larger reward gap pulls harder
    pg2 = torch.tensor([-3.0], requires_grad=True)
    reward_weighted_dpo_loss(
        pg2, pb.detach(), ref, ref, torch.tensor([5.0]), torch.tensor([1.0])
    ).backward()
    assert abs(pg2.grad.item()) > abs(pg.grad.item())


def test_sequence_log_probs_sum_only_masked_tokens():
    logits = torch.randn(2, 4, 6, generator=torch.Generator().manual_seed(0))
    targets = torch.tensor([[1, 2, 3, 0], [5, 4, 0, 0]])
    mask = torch.tensor([[True, True, True, False], [True, True, False, False]])
    got = sequence_log_probs(logits, targets, mask)
    logp = torch.log_softmax(logits, -1)
    want0 = logp[0, 0, 1] + logp[0, 1, 2] + logp[0, 2, 3]
    want1 = logp[1, 0, 5] + logp[1, 1, 4]
    assert torch.allclose(got, torch.stack([want0, want1]))
    # changing a padded position's logits changes nothing
    logits2 = logits.clone()
    logits2[1, 3] += 100
    assert torch.allclose(sequence_log_probs(logits2, targets, mask), got)


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="shapes disagree"):
        sequence_log_probs(
            torch.zeros(2, 3, 4),
            torch.zeros(2, 4, dtype=torch.long),
            torch.ones(2, 4, dtype=torch.bool),
        )
    with pytest.raises(ValueError, match="non-empty"):
        dpo_loss(*(torch.zeros(0),) * 4)
    with pytest.raises(ValueError, match="must have shape"):
        reward_weighted_dpo_loss(*(torch.zeros(3),) * 5, torch.zeros(2))


def test_implicit_rewards_and_stage2():
    g, b = implicit_rewards(
        torch.tensor([1.0]), torch.tensor([0.0]), torch.tensor([0.0]), torch.tensor([0.0]), beta=0.5
    )
    assert float(g) == 0.5 and float(b) == 0.0
    assert float(stage2_loss(torch.tensor(1.0), torch.tensor(2.0), lam=0.5)) == 2.0


def test_preference_pairs_follow_the_rule():
    # threshold 3, margin 0.5: (4.0, 3.2) kept; (2.0, 2.9) dropped (both below 3);
    # (4.0, 3.6) dropped (gap 0.4 <= 0.5)
    pairs = preference_pairs([4.0, 3.2, 2.0, 3.6])
    assert (0, 1) in pairs and (0, 2) in pairs and (3, 2) in pairs
    assert all({a, b} != {0, 3} for a, b in pairs)
    assert all({a, b} != {1, 3} for a, b in pairs)
    assert preference_pairs([2.0, 2.9, 1.0]) == []


def test_ipo_regresses_the_margin_onto_one_over_two_beta():
    pg, pb = torch.tensor([-10.0, -5.0]), torch.tensor([-12.0, -4.0])
    rg, rb = torch.tensor([-11.0, -6.0]), torch.tensor([-11.0, -5.0])
    beta = 0.25
    margins = [(-10 + 11) - (-12 + 11), (-5 + 6) - (-4 + 5)]  # 2 and 0
    expected = sum((m - 1 / (2 * beta)) ** 2 for m in margins) / 2  # ((2-2)^2 + (0-2)^2) / 2
    assert math.isclose(float(ipo_loss(pg, pb, rg, rb, beta)), expected) and expected == 2.0
    # past the target the gradient pushes the margin back down: no unbounded push
    big = torch.tensor([0.0], requires_grad=True)
    ipo_loss(big + 10, torch.zeros(1), torch.zeros(1), torch.zeros(1), beta).backward()
    assert big.grad.item() > 0
    with pytest.raises(ValueError, match="beta > 0"):
        ipo_loss(pg, pb, rg, rb, 0.0)


def test_dpo_positive_penalizes_only_a_preferred_side_below_the_reference():
    pb, rg, rb = torch.tensor([-6.0]), torch.tensor([-5.0]), torch.tensor([-5.0])
    above = torch.tensor([-4.0])  # the policy likes y_g more than the reference: no penalty
    assert torch.isclose(dpo_positive_loss(above, pb, rg, rb), dpo_loss(above, pb, rg, rb))
    below = torch.tensor([-5.5])  # 0.5 below the reference: the margin loses lam * 0.5
    beta, lam = 0.3, 50.0
    m = (-5.5 + 5.0) - (-6.0 + 5.0)
    expected = -math.log(1 / (1 + math.exp(-beta * (m - lam * 0.5))))
    got = float(dpo_positive_loss(below, pb, rg, rb, beta, lam))
    assert math.isclose(got, expected, rel_tol=1e-6)
    assert float(dpo_positive_loss(below, pb, rg, rb, lam=0.0)) == float(
        dpo_loss(below, pb, rg, rb)
    )
    # the penalty's gradient lifts the preferred side harder than plain DPO does
    a = torch.tensor([-5.5], requires_grad=True)
    b = torch.tensor([-5.5], requires_grad=True)
    dpo_positive_loss(a, pb, rg, rb).backward()
    dpo_loss(b, pb, rg, rb).backward()
    assert a.grad.item() < b.grad.item() < 0
    with pytest.raises(ValueError, match="lam >= 0"):
        dpo_positive_loss(below, pb, rg, rb, lam=-1.0)
