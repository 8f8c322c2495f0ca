"""RigFormer model: config presets, shapes, KV-cache equivalence, checkpoints."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
import torch

from autoconnect_lite.model import (
    PRESETS,
    FourierFeatures,
    PointEncoder,
    RigFormer,
    RigFormerConfig,
    load_checkpoint,
    next_token_loss,
    save_checkpoint,
)
from autoconnect_lite.model.checkpoint import read_config, warm_start
from autoconnect_lite.model.config import LEGACY_DATA_KEYS
from autoconnect_lite.model.encoder import farthest_point_indices
from autoconnect_lite.pretrain.training_data import TrainingData


@pytest.fixture
def tiny():
    torch.manual_seed(0)
    return RigFormer(RigFormerConfig.preset("tiny")).eval()


def _inputs(cfg, b=2, t=12, seed=0):
    g = torch.Generator().manual_seed(seed)
    points = torch.randn(b, cfg.n_points, 6, generator=g)
    tokens = torch.randint(0, cfg.vocab_size, (b, t), generator=g)
    levels = torch.randint(0, 5, (b, t), generator=g)
    return points, tokens, levels


def test_presets_match_the_paper_and_validate():
    paper = PRESETS["paper"]
    assert (paper.n_layers, paper.d_model, paper.n_heads) == (24, 1024, 16)
    assert (paper.batch_size, paper.lr, paper.weight_decay, paper.warmup_steps) == (
        192,
        5e-5,
        0.001,
        1000,
    )
    assert paper.n_points == 20_000 and PRESETS["course"].n_points == 2048
    assert RigFormerConfig.preset("course", n_layers=2).n_layers == 2
    with pytest.raises(ValueError, match="not divisible"):
        RigFormerConfig(d_model=30, n_heads=4)
    with pytest.raises(ValueError, match="test split"):
        TrainingData(train_seed_start=999_990, train_count=100)
    # the data fields of older configs are accepted and left to TrainingData
    old = {**RigFormerConfig.preset("tiny").to_dict(), "train_count": 16, "zoo_shape": "mixed"}
    assert RigFormerConfig.from_dict(old) == RigFormerConfig.preset("tiny")
    # every data field but those added after the data left the model config (the densities)
    later = {"density_count", "density_seed_start"}
    assert set(LEGACY_DATA_KEYS) == {f.name for f in dataclasses.fields(TrainingData)} - later
    with pytest.raises(ValueError, match="unknown preset"):
        RigFormerConfig.preset("huge")
    with pytest.raises(ValueError, match="unknown RigFormerConfig keys"):
        RigFormerConfig.from_dict({"d_model": 64, "colour": "red"})
    cfg = RigFormerConfig.preset("tiny")
    assert RigFormerConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert cfg.has_grammar and not cfg.replace(tokenizer="magic_hier").has_grammar


def test_fourier_features_and_encoder_shapes(tiny):
    ff = FourierFeatures(3)
    out = ff(torch.zeros(2, 5, 3))
    assert out.shape == (2, 5, ff.out_dim) == (2, 5, 21)
    cfg = tiny.config
    enc = PointEncoder(cfg)
    lat = enc(torch.randn(3, 100, 6))  # any number of points
    assert lat.shape == (3, cfg.n_latents, cfg.d_model)
    with pytest.raises(ValueError, match=r"\(B, N, 6\)"):
        enc(torch.randn(3, 100, 3))


def test_forward_shapes_and_loss(tiny):
    cfg = tiny.config
    points, tokens, levels = _inputs(cfg)
    logits = tiny(points, tokens, levels)
    assert logits.shape == (2, 12, cfg.vocab_size)
    mask = torch.ones_like(tokens, dtype=torch.bool)
    mask[1, 6:] = False
    loss = next_token_loss(logits, tokens, mask)
    assert loss.ndim == 0 and torch.isfinite(loss)
    with pytest.raises(ValueError, match="max_len"):
        tiny(
            points,
            torch.zeros(2, cfg.max_len + 1, dtype=torch.long),
            torch.zeros(2, cfg.max_len + 1, dtype=torch.long),
        )
    with pytest.raises(ValueError, match="token ids"):
        tiny(points, tokens + cfg.vocab_size, levels)


def test_next_token_loss_is_the_mean_over_real_targets_only():
    # uniform logits: every real target costs log V, whatever the padding holds
    v = 7
    tokens = torch.tensor([[1, 2, 3, 4], [1, 5, 0, 0]])
    mask = torch.tensor([[True, True, True, True], [True, True, False, False]])
    uniform = torch.zeros(2, 4, v)
    assert torch.isclose(next_token_loss(uniform, tokens, mask), torch.tensor(math.log(v)))
    # a known case: position t predicts token t + 1; targets 2, 3, 4 and 5 (4 real targets)
    logits = torch.full((2, 4, v), -30.0)
    logits[0, 0, 2] = logits[0, 1, 3] = logits[0, 2, 4] = 0.0  # certain and right: cost 0
    logits[1, 0, :] = 0.0  # uniform over the 7 tokens for target 5: cost log 7
    logits[1, 1:, :] = 100.0  # padding positions: must not count
    expected = (0.0 + 0.0 + 0.0 + math.log(v)) / 4  # mean over the 4 real targets, BOS never one
    logits[0, 3, :] = 55.0  # the last real token predicts nothing: must not count either
    assert math.isclose(float(next_token_loss(logits, tokens, mask)), expected, abs_tol=1e-6)


def test_causality_future_tokens_do_not_change_past_logits(tiny):
    points, tokens, levels = _inputs(tiny.config)
    other = tokens.clone()
    other[:, 8:] = (other[:, 8:] + 1) % tiny.config.vocab_size
    a, b = tiny(points, tokens, levels), tiny(points, other, levels)
    assert torch.allclose(a[:, :8], b[:, :8], atol=1e-5)
    assert not torch.allclose(a[:, 8:], b[:, 8:], atol=1e-3)


def test_level_embedding_changes_the_logits(tiny):
    points, tokens, levels = _inputs(tiny.config)
    assert not torch.allclose(tiny(points, tokens, levels), tiny(points, tokens, levels + 1))


def test_without_the_level_embedding_levels_are_ignored():
    torch.manual_seed(0)
    model = RigFormer(RigFormerConfig.preset("tiny", level_embedding=False)).eval()
    assert not any("level_emb" in name for name, _ in model.named_parameters())
    points, tokens, levels = _inputs(model.config)
    torch.testing.assert_close(model(points, tokens, levels), model(points, tokens, levels + 1))


def test_kv_cache_equals_the_uncached_forward(tiny):
    points, tokens, levels = _inputs(tiny.config, t=20)
    full = tiny(points, tokens, levels)
    state = tiny.start(tiny.encode(points), use_cache=True)
    pieces = [tiny.decode(tokens[:, :7], levels[:, :7], state)]  # a prefill of 7 ...
    for t in range(7, 20):  # ... then one token at a time
        pieces.append(tiny.decode(tokens[:, t : t + 1], levels[:, t : t + 1], state))
    cached = torch.cat(pieces, dim=1)
    assert state.position == 20
    torch.testing.assert_close(cached, full, atol=1e-5, rtol=1e-4)
    # a multi-token chunk after a non-empty cache needs the offset causal mask
    state = tiny.start(tiny.encode(points), use_cache=True)
    a = tiny.decode(tokens[:, :5], levels[:, :5], state)
    b = tiny.decode(tokens[:, 5:], levels[:, 5:], state)
    torch.testing.assert_close(torch.cat([a, b], dim=1), full, atol=1e-5, rtol=1e-4)


def test_checkpoint_round_trip_is_safetensors_and_json(tiny, tmp_path):
    save_checkpoint(tiny, tmp_path / "ck", {"step": 7})
    files = sorted(p.name for p in (tmp_path / "ck").iterdir())
    assert files == ["config.json", "model.safetensors"]
    meta = json.loads((tmp_path / "ck" / "config.json").read_text())
    assert meta["meta"] == {"step": 7} and meta["config"]["name"] == "tiny"
    loaded = load_checkpoint(tmp_path / "ck")
    points, tokens, levels = _inputs(tiny.config)
    assert loaded.config == tiny.config and not loaded.training
    assert torch.equal(loaded(points, tokens, levels), tiny(points, tokens, levels))
    # the weights file is plain safetensors (a JSON header, no pickle opcodes)
    raw = (tmp_path / "ck" / "model.safetensors").read_bytes()
    header_len = int.from_bytes(raw[:8], "little")
    assert json.loads(raw[8 : 8 + header_len])


def test_checkpoint_errors_name_the_problem(tiny, tmp_path):
    with pytest.raises(FileNotFoundError, match=r"config\.json"):
        load_checkpoint(tmp_path)
    save_checkpoint(tiny, tmp_path / "ck")
    (tmp_path / "ck" / "model.safetensors").unlink()
    with pytest.raises(FileNotFoundError, match="no weights"):
        load_checkpoint(tmp_path / "ck")
    other = RigFormer(RigFormerConfig.preset("tiny", d_model=16))
    save_checkpoint(other, tmp_path / "ck2")
    cfg = json.loads((tmp_path / "ck2" / "config.json").read_text())
    cfg["config"]["d_model"] = 32
    (tmp_path / "ck2" / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(ValueError, match="does not match its config"):
        load_checkpoint(tmp_path / "ck2")
    (tmp_path / "ck2" / "config.json").write_text("{not json")
    with pytest.raises(ValueError, match="not a RigFormer config"):
        load_checkpoint(tmp_path / "ck2")


def test_every_checkpoint_has_one_schema_and_says_its_kind(tiny, tmp_path):
    from autoconnect_lite.paths import checkpoint_dir
    from autoconnect_lite.skinning import load_skinning_model

    save_checkpoint(tiny, tmp_path / "ck", extra={"step": 3})
    doc = json.loads((tmp_path / "ck" / "config.json").read_text())
    assert set(doc) == {"kind", "config", "meta"} and doc["meta"] == {"step": 3}
    assert doc["kind"] == "autoconnect-lite/rigformer"
    with pytest.raises(ValueError, match="not a skinning checkpoint"):
        load_skinning_model(tmp_path / "ck")
    skinning = json.loads((checkpoint_dir("skinning") / "config.json").read_text())
    assert skinning["kind"] == "autoconnect-lite/skinning"
    with pytest.raises(ValueError, match="not a RigFormer checkpoint"):
        load_checkpoint(checkpoint_dir("skinning"))
    # the shipped RigFormer checkpoints predate the kind and load unchanged
    shipped = json.loads((checkpoint_dir("rigformer") / "config.json").read_text())
    assert "kind" not in shipped
    assert (
        load_checkpoint(checkpoint_dir("rigformer")).config
        == read_config(checkpoint_dir("rigformer"))[0]
    )


def _local_tiny():
    torch.manual_seed(1)
    return RigFormer(RigFormerConfig.preset("tiny", local_tokens=16, local_k=8)).eval()


def test_farthest_point_sampling_spreads_centres_over_the_cloud():
    g = torch.Generator().manual_seed(0)
    xyz = torch.rand(3, 200, 3, generator=g)
    idx = farthest_point_indices(xyz, 12)
    assert idx.shape == (3, 12) and bool((idx[:, 0] == 0).all())
    for b in range(3):
        assert len(set(idx[b].tolist())) == 12  # never the same point twice
        centres = xyz[b, idx[b]]
        spread = torch.pdist(centres).min()
        random_pick = torch.pdist(xyz[b, :12]).min()
        assert spread > random_pick  # farther apart than 12 arbitrary points
    with pytest.raises(ValueError, match="cannot take 201 farthest points of a cloud of 200"):
        farthest_point_indices(xyz, 201)


def test_local_shape_tokens_see_only_their_patch():
    model = _local_tiny()
    cfg = model.config
    points, _, _ = _inputs(cfg, b=1)
    tokens = model.patches(points)
    assert tokens.shape == (1, cfg.local_tokens, cfg.d_model)
    assert model.encode(points).shape == (1, cfg.n_latents + cfg.local_tokens, cfg.d_model)
    # before the patches' self-attention block, a patch token depends only on its own points
    # and its centre: moving a point that is no patch's neighbour changes no patch feature
    from autoconnect_lite.model.encoder import farthest_point_indices as fps

    xyz = points[..., :3]
    centres = xyz[0, fps(xyz, cfg.local_tokens)[0]]
    near = torch.cdist(centres[None], xyz).topk(cfg.local_k, largest=False).indices[0]
    unused = sorted(set(range(cfg.n_points)) - set(near.flatten().tolist()) - {0})
    assert unused
    moved = points.clone()
    moved[0, unused[0], 3:] *= -1  # flip one unused point's normal

    def features(p):
        patches = model.patches
        captured = {}
        hook = patches.ln_patches.register_forward_hook(lambda m, i, o: captured.update(x=o))
        patches(p)
        hook.remove()
        return captured["x"]

    torch.testing.assert_close(features(points), features(moved))
    moved[0, near[0, 1], 3:] *= -1  # a point of patch 0
    assert not torch.allclose(features(points)[0, 0], features(moved)[0, 0])


def test_a_model_with_local_tokens_starts_where_its_checkpoint_was(tiny, tmp_path):
    save_checkpoint(tiny, tmp_path / "plain")
    local = RigFormer(tiny.config.replace(local_tokens=16, local_k=8)).eval()
    fresh = warm_start(local, tmp_path / "plain")
    assert fresh and all(n.startswith("patches.") or "local" in n for n in fresh)
    points, tokens, levels = _inputs(tiny.config)
    torch.testing.assert_close(local(points, tokens, levels), tiny(points, tokens, levels))
    # and its KV-cached decoding equals its full forward, local attention included
    with torch.no_grad():
        for block in local.blocks:
            block.local_attn.proj.weight.normal_()
    full = local(points, tokens, levels)
    assert not torch.allclose(full, tiny(points, tokens, levels))
    state = local.start(local.encode(points), use_cache=True)
    cached = torch.cat(
        [local.decode(tokens[:, t : t + 1], levels[:, t : t + 1], state) for t in range(12)], 1
    )
    torch.testing.assert_close(cached, full, atol=1e-5, rtol=1e-4)
    with pytest.raises(ValueError, match="shape condition must be"):
        local.start(tiny.encode(points))
    # a checkpoint with parts the model lacks is refused
    save_checkpoint(local, tmp_path / "local")
    with pytest.raises(ValueError, match="not in this model"):
        warm_start(RigFormer(tiny.config), tmp_path / "local")
    with pytest.raises(FileNotFoundError):
        warm_start(local, tmp_path / "nowhere")


def test_local_token_settings_are_checked():
    with pytest.raises(ValueError, match="cannot exceed n_points"):
        RigFormerConfig.preset("tiny", local_tokens=512)
    with pytest.raises(ValueError, match="local_tokens must be >= 0"):
        RigFormerConfig.preset("tiny", local_tokens=-1)


def _zoo_tokens(families=("biped", "quadruped", "spider"), seed=3):
    from autoconnect_lite.tokenizer import AutoConnectTokenizer
    from autoconnect_lite.zoo import make_character

    tok = AutoConnectTokenizer(bits=7)
    seqs = [tok.encode(make_character(f, seed).skeleton) for f in families]
    return tok, tok.batch_encode([tok.decode(s) for s in seqs])["tokens"], seqs


def test_block_parents_name_the_joint_whose_children_come_next():
    from autoconnect_lite.tokenizer.batched import block_parents

    tok, batch, seqs = _zoo_tokens()
    bins, known = block_parents(batch, 7)
    for row, seq in enumerate(seqs):
        skeleton = tok.decode(seq)
        coords = [p for p, t in enumerate(seq) if t < 128]
        triples = [seq[p : p + 3] for p in coords[::3]]
        starts = coords[::3]
        assert not known[row, : seq.index(tok.E2)].any()  # the root's level has no parent
        for joint in range(1, len(triples)):  # the token before a joint: its parent's block
            before = starts[joint] - 1
            assert known[row, before]
            assert bins[row, before].tolist() == triples[skeleton.parents[joint]]
        # an E1 closes its parent's block: the next position names the next parent
        e1 = [p for p, t in enumerate(seq) if t == tok.E1]
        for k, p in enumerate(e1[:-1]):
            assert bins[row, p].tolist() == triples[k + 1]
        # the deepest level's E2 names its first joint, which EOS declines
        assert bins[row, len(seq) - 2].tolist() == triples[len(e1)]
    # a stream that names a parent not yet written has none there
    broken = torch.tensor([[tok.BOS, 1, 2, 3, tok.E2, tok.E1, tok.E1, 5]])
    assert block_parents(broken, 7)[1][0].tolist() == [False] * 4 + [True] + [False] * 3


def test_a_parent_embedding_starts_where_its_checkpoint_was_and_caches(tiny, tmp_path):
    save_checkpoint(tiny, tmp_path / "plain")
    with_parent = RigFormer(tiny.config.replace(parent_embedding=True)).eval()
    assert warm_start(with_parent, tmp_path / "plain") == ["parent_proj.bias", "parent_proj.weight"]
    _, tokens, _ = _zoo_tokens()
    tokens = tokens[:, :60]
    levels = torch.zeros_like(tokens)
    points = _inputs(tiny.config, b=3)[0]
    torch.testing.assert_close(with_parent(points, tokens, levels), tiny(points, tokens, levels))
    with torch.no_grad():
        with_parent.parent_proj.weight.normal_()
    full = with_parent(points, tokens, levels)
    assert not torch.allclose(full, tiny(points, tokens, levels))
    # the parent is read from the whole prefix: cached decoding, a token at a time, agrees
    state = with_parent.start(with_parent.encode(points), use_cache=True)
    pieces = [with_parent.decode(tokens[:, :9], levels[:, :9], state)]
    pieces += [
        with_parent.decode(tokens[:, t : t + 1], levels[:, t : t + 1], state) for t in range(9, 60)
    ]
    torch.testing.assert_close(torch.cat(pieces, 1), full, atol=1e-5, rtol=1e-4)
    # the root's level has no parent: up to its E2 the outputs are the plain model's
    e2 = int((tokens[0] == 129).nonzero()[0])
    differ = (full - tiny(points, tokens, levels)).abs().amax(-1)[0] > 1e-4
    assert not differ[:e2].any() and differ[e2:].all()
    with pytest.raises(ValueError, match="needs Auto-Connect tokens"):
        RigFormerConfig.preset(
            "tiny", tokenizer="magic_hier", vocab_size=131, parent_embedding=True
        )
    with pytest.raises(ValueError, match="no parent embedding"):
        tiny.parent_vectors(tokens)
