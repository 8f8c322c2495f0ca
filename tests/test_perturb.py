"""Skeleton perturbations of the reward lab and the token slips of lesson 01: structure,
names, errors."""

from __future__ import annotations

import numpy as np
import pytest

from autoconnect_lite import Skeleton
from autoconnect_lite.metrics import cd_b2b, cd_j2b
from autoconnect_lite.scoring.perturb import (
    Perturbation,
    add_spurious,
    close_early,
    drop_branch,
    end_token_positions,
    jitter,
    merge_with_parent,
    reattach,
    swap_end_token,
)
from autoconnect_lite.tokenizer import AutoConnectTokenizer, TokenizationError


@pytest.fixture
def ypose():
    """pelvis -> spine -> head; spine -> arm_l -> hand_l; spine -> arm_r -> hand_r."""
    joints = [
        [0, 0, 0],
        [0, 0, 0.2],
        [0, 0, 0.35],
        [0.1, 0, 0.2],
        [0.2, 0, 0.2],
        [-0.1, 0, 0.2],
        [-0.2, 0, 0.2],
    ]
    names = ["pelvis", "spine", "head", "arm_l", "hand_l", "arm_r", "hand_r"]
    return Skeleton(joints, [-1, 0, 1, 1, 3, 1, 5], names)


def test_jitter_moves_joints_only(ypose):
    out = jitter(ypose, 0.01, np.random.default_rng(0))
    assert np.array_equal(out.parents, ypose.parents) and out.names == ypose.names
    assert 0 < np.abs(out.joints - ypose.joints).max() < 0.06
    assert jitter(ypose, 0.0, np.random.default_rng(0)).allclose(ypose)


def test_drop_branch(ypose):
    out = drop_branch(ypose, "arm_l")
    assert out.names == ("pelvis", "spine", "head", "arm_r", "hand_r")
    assert out.parents.tolist() == [-1, 0, 1, 1, 3]
    with pytest.raises(ValueError, match="root"):
        drop_branch(ypose, "pelvis")


def test_reattach(ypose):
    out = reattach(ypose, "hand_l", "spine")
    assert out.parents[out.index("hand_l")] == out.index("spine")
    assert np.array_equal(out.joints, ypose.joints)
    with pytest.raises(ValueError, match="own subtree"):
        reattach(ypose, "arm_l", "hand_l")
    with pytest.raises(ValueError, match="no joint named 'tail'"):
        reattach(ypose, "tail", "spine")


def test_merge_with_parent(ypose):
    out = merge_with_parent(ypose, "arm_l")
    assert "arm_l" not in out.names and out.n_joints == 6
    assert out.parents[out.index("hand_l")] == out.index("spine")
    assert np.allclose(out.joints[out.index("spine")], [0.05, 0, 0.2])


def test_spurious_joints(ypose):
    rng = np.random.default_rng(1)
    off = add_spurious(ypose, 3, rng, offset=0.04)
    assert off.n_joints == 10 and off.names[-3:] == ("spurious_0", "spurious_1", "spurious_2")
    new = off.joints[7:]
    assert np.allclose(np.linalg.norm(new - off.joints[off.parents[7:]], axis=1), 0.04)
    on = add_spurious(ypose, 3, rng, on_bones=True)
    assert cd_j2b(on, ypose) < 1e-3 and cd_b2b(on, ypose) < 1e-3  # invisible to bone CDs
    with pytest.raises(ValueError, match="no bones"):
        add_spurious(Skeleton([[0, 0, 0]], [-1]), 1, rng, on_bones=True)


def test_perturbation_chains_by_name(ypose):
    p = Perturbation(
        jitter=0.005, reattach=("hand_r", "spine"), merge="arm_l", drop="head", spurious=2, seed=3
    )
    out = p.apply(ypose)
    assert out.n_joints == 7 - 1 - 1 + 2
    assert out.parents[out.index("hand_r")] == out.index("spine")
    assert out.allclose(p.apply(ypose))  # seeded
    with pytest.raises(ValueError, match="removed by an earlier step"):
        Perturbation(merge="arm_l", drop="arm_l").apply(ypose)
    assert Perturbation().apply(ypose) is ypose


# ---------------------------------------------------------------------- token slips
def _after_child(tokens, tok):
    return [
        int(i)
        for i in end_token_positions(tokens, tok)
        if tokens[i] == tok.E1 and all(t < tok.n_bins for t in tokens[i - 3 : i])
    ]


def test_end_token_positions_are_the_e1_and_e2_tokens(ypose):
    tok = AutoConnectTokenizer()
    tokens = tok.encode(ypose)
    where = end_token_positions(tokens, tok)
    assert [tokens[i] in (tok.E1, tok.E2) for i in range(len(tokens))].count(True) == len(where)
    assert all(tokens[i] in (tok.E1, tok.E2) for i in where)


def test_an_early_e1_re_parents_one_joint_and_keeps_every_position(ypose):
    tok = AutoConnectTokenizer()
    tokens = tok.encode(ypose)
    clean = tok.decode(tokens)
    valid = 0
    for i in _after_child(tokens, tok):
        slipped = close_early(tokens, tok, i)
        assert len(slipped) == len(tokens) and sorted(slipped) == sorted(tokens)
        try:
            out = tok.decode(slipped)
        except TokenizationError:
            continue
        valid += 1
        assert np.array_equal(out.joints, clean.joints)
        assert (out.parents != clean.parents).sum() == 1
    assert valid > 0


def test_the_level_s_last_e1_cannot_close_early():
    """A root with two children: the level's only E1 has no next parent to give a child to."""
    tok = AutoConnectTokenizer()
    sk = Skeleton([[0, 0, 0], [0.1, 0, 0.1], [-0.1, 0, 0.2], [0.1, 0, 0.3]], [-1, 0, 0, 1])
    tokens = tok.encode(sk)
    (only,) = [i for i in _after_child(tokens, tok) if tok.level_ids(tokens)[i] == 1]
    with pytest.raises(TokenizationError):
        tok.decode(close_early(tokens, tok, only))


def test_a_swapped_end_token_is_refused(ypose):
    tok = AutoConnectTokenizer()
    tokens = tok.encode(ypose)
    for i in end_token_positions(tokens, tok):
        slipped = swap_end_token(tokens, tok, int(i))
        assert slipped[i] != tokens[i] and slipped[i] in (tok.E1, tok.E2)
        with pytest.raises(TokenizationError):
            tok.decode(slipped)


def test_token_slips_name_a_wrong_position(ypose):
    tok = AutoConnectTokenizer()
    tokens = tok.encode(ypose)
    with pytest.raises(ValueError, match=r"position 1 .* does not hold <E1>$"):
        close_early(tokens, tok, 1)
    with pytest.raises(ValueError, match="does not hold <E1> or <E2>"):
        swap_end_token(tokens, tok, len(tokens) + 3)
    after_e2 = [i for i in end_token_positions(tokens, tok) if tokens[i - 1] == tok.E2]
    if after_e2:
        with pytest.raises(ValueError, match="does not follow a child's coordinates"):
            close_early(tokens, tok, int(after_e2[0]))
    with pytest.raises(TypeError, match="AutoConnectTokenizer"):
        swap_end_token(tokens, object(), 0)
