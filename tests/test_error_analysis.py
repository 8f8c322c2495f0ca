"""Teacher-forced placement error: the true tree with the model's joints."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from autoconnect_lite.metrics import cd_j2j
from autoconnect_lite.model import RigFormerConfig, load_checkpoint
from autoconnect_lite.paths import checkpoint_dir
from autoconnect_lite.pretrain.error_analysis import error_split, teacher_forced_skeletons
from autoconnect_lite.pretrain.sample import evaluate_on_zoo
from autoconnect_lite.tokenizer import AutoConnectTokenizer
from autoconnect_lite.zoo import TEST_SEED_START, make_character


class Oracle(torch.nn.Module):
    """Predicts the true next token of the stream it is fed, coordinates moved by ``shift`` bins."""

    def __init__(self, shift: int = 0):
        super().__init__()
        self.config = RigFormerConfig.preset("tiny")
        self.shift = shift

    def forward(self, points, tokens, level_ids):
        nxt = torch.cat([tokens[:, 1:], tokens[:, -1:]], dim=1)
        coord = nxt < 2**self.config.bits
        nxt = torch.where(coord, (nxt + self.shift).clamp(max=2**self.config.bits - 1), nxt)
        return torch.nn.functional.one_hot(nxt, self.config.vocab_size).float()


@pytest.fixture(scope="module")
def characters():
    return [make_character("biped", 3), make_character("spider", 4)]


def test_a_perfect_model_places_every_joint_at_its_bin(characters):
    tok = AutoConnectTokenizer()
    gts = [c.skeleton for c in characters]
    placed, errors = teacher_forced_skeletons(Oracle(), np.zeros((2, 8, 6)), gts)
    assert (errors == 0).all() and len(errors) == 3 * sum(g.n_joints for g in gts)
    for p, g in zip(placed, gts, strict=True):
        quantized = tok.decode(tok.encode(g))
        np.testing.assert_array_equal(p.parents, quantized.parents)
        np.testing.assert_allclose(p.joints, quantized.joints)


def test_a_model_one_bin_off_keeps_the_tree_and_moves_the_joints(characters):
    tok = AutoConnectTokenizer()
    gts = [c.skeleton for c in characters]
    placed, errors = teacher_forced_skeletons(Oracle(shift=1), np.zeros((2, 8, 6)), gts)
    assert set(np.unique(errors)) <= {0, 1} and (errors == 1).mean() > 0.9  # 0 only at the top bin
    for p, g in zip(placed, gts, strict=True):
        quantized = tok.decode(tok.encode(g))
        np.testing.assert_array_equal(p.parents, quantized.parents)
        step = np.abs(p.joints - quantized.joints)
        assert np.all(np.isclose(step, 1 / 128) | np.isclose(step, 0))
        assert 0 < cd_j2j(p, g) < 2 / 128


def test_bad_inputs_are_named(characters):
    gts = [c.skeleton for c in characters]
    with pytest.raises(ValueError, match=r"points must have shape \(2, N, 6\)"):
        teacher_forced_skeletons(Oracle(), np.zeros((3, 8, 6)), gts)
    magic = Oracle()
    magic.config = magic.config.replace(tokenizer="magic_hier")
    with pytest.raises(ValueError, match="needs an Auto-Connect RigFormer"):
        teacher_forced_skeletons(magic, np.zeros((2, 8, 6)), gts)


def test_the_free_error_is_what_evaluate_rig_scores():
    model = load_checkpoint(checkpoint_dir("rigformer"))
    split = error_split(model, TEST_SEED_START, 3)
    report, _, _ = evaluate_on_zoo(model, TEST_SEED_START, 3, progress=False)
    assert split.ids == report.ids
    np.testing.assert_allclose(split.free, report.column("cd_j2j"))
    reused = error_split(model, TEST_SEED_START, 3, free=report)
    np.testing.assert_array_equal(reused.free, split.free)
    np.testing.assert_array_equal(reused.placement, split.placement)
    with pytest.raises(ValueError, match="not of the same characters"):
        error_split(model, 1_000_001, 3, free=report)
    s = split.summary()
    assert s["count"] == 3 and 0 < s["cd_j2j_placement"] < 0.2
    assert 0 <= s["bin_error_within_1"] <= 1
    with pytest.raises(ValueError, match="count"):
        error_split(model, TEST_SEED_START, 0)


def test_evaluate_rig_prints_the_split(capsys):
    from autoconnect_lite.cli import main

    assert main(["evaluate-rig", "--count", "2", "--error-split", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "teacher-forced placement" in out and '"cd_j2j_placement"' in out
