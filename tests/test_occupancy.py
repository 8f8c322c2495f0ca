"""Shape pre-training: occupancy data, the occupancy network, its checkpoint, and a RigFormer
whose encoder starts from it."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from autoconnect_lite.model import RigFormer, RigFormerConfig
from autoconnect_lite.paths import CHECKPOINTS
from autoconnect_lite.pretrain.occupancy import (
    OccupancyNet,
    ShapePretrainConfig,
    build_occupancy_set,
    load_occupancy_net,
    load_shape_encoder,
    occupancy_scores,
    train_shape_encoder,
)
from autoconnect_lite.pretrain.train import TrainOptions, train

TINY = ShapePretrainConfig(
    preset="tiny", train_count=16, val_count=8, pool=512, queries=128, batch_size=8, steps=60
)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("shape")
    summary = train_shape_encoder(TINY, out, progress=False, val_every=30)
    return out, summary


def test_the_labels_tell_inside_from_outside():
    data = build_occupancy_set(8, 0, TINY, progress=False)
    assert data.points.shape == (8, 512, 6) and data.queries.shape == (8, 512, 3)
    assert data.near == 256
    far = np.abs(data.queries).max(axis=2) > 0.5  # outside the normalized frame's box
    assert far.any() and not data.inside[far].any()
    # a sample moved a little inward along its normal is inside, outward outside
    p, n = data.points[..., :3], data.points[..., 3:]
    assert data.near > 0 and data.inside[:, : data.near].mean() > 0.2
    from autoconnect_lite.scoring.surface import SurfaceField
    from autoconnect_lite.zoo import make_character

    field = SurfaceField.from_mesh(make_character("biped", 0).mesh)
    assert field.outside(p[0] + 0.01 * n[0]).mean() > 0.9
    assert field.outside(p[0] - 0.01 * n[0]).mean() < 0.1


def test_solid_pieces_relabel_only_the_varied_characters():
    # the first half of the set is base shape (one closed surface each), the rest varied
    one = build_occupancy_set(16, 0, TINY, progress=False)
    union = build_occupancy_set(16, 0, dataclasses.replace(TINY, solid_pieces=True), progress=False)
    np.testing.assert_array_equal(one.queries, union.queries)
    np.testing.assert_array_equal(one.inside[:8], union.inside[:8])
    # inside a body next to a piece pushed into it: outside for the one vote, inside for the union
    assert (union.inside[8:] & ~one.inside[8:]).any()
    assert not (one.inside[8:] & ~union.inside[8:]).any()


def test_the_network_gives_one_logit_per_query():
    model = OccupancyNet(RigFormerConfig.preset("tiny"))
    logits = model(torch.randn(2, 64, 6), torch.rand(2, 10, 3) - 0.5)
    assert logits.shape == (2, 10)


def test_pre_training_learns_occupancy(trained):
    out, summary = trained
    assert summary["steps"] == 60 and summary["completed"]
    # the untrained head is near chance; training lowers the loss and lifts the accuracy
    assert summary["val"]["loss"] < summary["val_initial"]["loss"] - 0.05
    assert summary["val"]["accuracy"] > summary["val_initial"]["accuracy"]
    rows = [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]
    assert rows[0]["step"] == 0 and rows[-1]["step"] == 60
    assert {"model.safetensors", "config.json", "summary.json"} <= {p.name for p in out.iterdir()}


def test_the_checkpoint_reloads_to_the_same_figures(trained):
    out, summary = trained
    model, config = load_occupancy_net(out)
    assert config == TINY
    val = build_occupancy_set(TINY.val_count, 900_000, TINY, progress=False)
    again = occupancy_scores(model, val, RigFormerConfig.preset("tiny").n_points, TINY.queries)
    assert again["loss"] == pytest.approx(summary["val"]["loss"], rel=1e-5)


def test_a_rigformer_encoder_starts_from_it(trained):
    out, _ = trained
    occupancy, _ = load_occupancy_net(out)
    rig = RigFormer(RigFormerConfig.preset("tiny"))
    names = load_shape_encoder(rig, out)
    assert names and all(n.startswith("encoder.") for n in names)
    points = torch.randn(1, 64, 6)
    with torch.no_grad():
        assert torch.equal(rig.encoder(points), occupancy.encoder(points))


def test_an_encoder_of_another_width_is_refused(trained):
    out, _ = trained
    with pytest.raises(ValueError, match=r"preset 'tiny'.*does not fit"):
        load_shape_encoder(RigFormer(RigFormerConfig.preset("course")), out)


def test_a_rigformer_checkpoint_is_not_a_shape_encoder():
    with pytest.raises(ValueError, match="not a shape encoder checkpoint"):
        load_shape_encoder(RigFormer(RigFormerConfig.preset("tiny")), CHECKPOINTS / "rigformer")


def test_train_rig_takes_a_shape_encoder_or_a_warm_start_not_both(trained, tmp_path):
    out, _ = trained
    options = TrainOptions(out=tmp_path, init=CHECKPOINTS / "rigformer", shape_encoder=out)
    with pytest.raises(ValueError, match="not both"):
        train(RigFormerConfig.preset("tiny"), options)


def test_a_bad_recipe_is_refused():
    with pytest.raises(ValueError, match="queries"):
        ShapePretrainConfig(pool=64, queries=128)
    with pytest.raises(ValueError, match="near_fraction"):
        ShapePretrainConfig(near_fraction=1.5)


def test_the_shipped_shape_encoder_gives_its_logged_validation_figures():
    folder = CHECKPOINTS / "shape_encoder"
    summary = json.loads((folder / "summary.json").read_text())
    model, config = load_occupancy_net(folder)
    assert config.preset == "course" and summary["steps"] == config.steps
    val = build_occupancy_set(config.val_count, 900_000, config, progress=False)
    figures = occupancy_scores(
        model, val, RigFormerConfig.preset("course").n_points, config.queries
    )
    for key in ("loss", "accuracy", "near_accuracy", "iou"):
        assert figures[key] == pytest.approx(summary["val"][key], rel=1e-4), key
    assert figures["accuracy"] > summary["val_initial"]["accuracy"] + 0.2
    readme = (folder / "README.md").read_text()
    assert "autoconnect-lite train-shape --out data_samples/checkpoints/shape_encoder" in readme
    # it fits the shipped RigFormer's encoder
    rig = RigFormer(RigFormerConfig.preset("course"))
    assert load_shape_encoder(rig, folder)


def test_train_shape_then_train_rig_on_top_from_the_command_line(cache, tmp_path):
    from autoconnect_lite.cli import main
    from autoconnect_lite.model import load_checkpoint

    shape = tmp_path / "shape"
    argv = ["train-shape", "--out", str(shape), "--preset", "tiny", "--train-count", "4"]
    argv += ["--val-count", "2", "--steps", "3", "--batch-size", "2", "--queries", "64"]
    assert main([*argv, "--threads", "1", "--no-progress"]) == 0
    occupancy, _ = load_occupancy_net(shape)
    rig = tmp_path / "rig"
    argv = ["train-rig", "--preset", "tiny", "--out", str(rig), "--shape-encoder", str(shape)]
    argv += ["--steps", "2", "--train-count", "2", "--val-count", "1", "--val-decode", "0"]
    assert main([*argv, "--lr", "0", "--no-progress", "--threads", "1"]) == 0
    # at learning rate 0 the encoder is still the pre-trained one
    trained = load_checkpoint(rig).encoder.state_dict()
    for name, value in occupancy.encoder.state_dict().items():
        assert torch.equal(trained[name], value), name
    summary = json.loads((rig / "summary.json").read_text())
    assert summary["shape_encoder"] == str(shape)
