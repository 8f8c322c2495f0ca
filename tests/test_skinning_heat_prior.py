"""The weight predictor with a bone-heat prior (``SkinningConfig.heat_prior``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from autoconnect_lite.cli import main
from autoconnect_lite.skinning import (
    SkinFeatures,
    SkinningConfig,
    SkinningModel,
    compute_features,
    load_skinning_model,
    predict_weights,
    save_skinning_model,
    skinning_metrics,
)
from autoconnect_lite.skinning.bone_heat import bone_heat_weights
from autoconnect_lite.skinning.features import N_WEIGHT_FEATURES, cached_zoo_features
from autoconnect_lite.skinning.model import HEAT_EPS
from autoconnect_lite.skinning.train import TrainConfig, step_losses, train_skinning


@pytest.fixture(scope="module")
def tube():
    from conftest import make_tube_character

    ch = make_tube_character(n_joints=5)
    return ch, compute_features(ch, heat=True)


@pytest.fixture(scope="module")
def trained(tube):
    ch, f = tube
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small matrices: one thread is fastest, and the CPU is shared
    try:
        model, log = train_skinning(
            TrainConfig(
                model=SkinningConfig(selection="geodesic", k=3, heat_prior=True),
                steps=150,
                batch_vertices=128,
            ),
            data=[(f, ch.weights)],
            progress=False,
        )
    finally:
        torch.set_num_threads(threads)
    return model, log


def test_features_carry_the_bone_heat_of_the_whole_mesh(tube, tmp_path):
    ch, f = tube
    np.testing.assert_allclose(f.heat, bone_heat_weights(ch.mesh, ch.skeleton), atol=1e-6)
    assert compute_features(ch).heat is None  # only computed when asked for
    part = f.subset(np.arange(0, ch.n_vertices, 3))
    np.testing.assert_array_equal(part.heat, f.heat[::3])
    f.save(tmp_path / "f.npz")
    np.testing.assert_array_equal(SkinFeatures.load(tmp_path / "f.npz").heat, f.heat)


def test_the_prior_adds_one_input_and_starts_the_predictor_at_bone_heat(tube):
    _, f = tube
    torch.manual_seed(0)
    plain = SkinningModel(SkinningConfig(k=3))
    torch.manual_seed(0)
    prior = SkinningModel(SkinningConfig(k=3, heat_prior=True))
    assert plain.weights.encode[0].in_features == N_WEIGHT_FEATURES
    assert prior.weights.encode[0].in_features == N_WEIGHT_FEATURES + 1
    w, sel = prior.predict(f)
    assert w.shape == (f.n_vertices, f.n_joints) and sel.shape == (f.n_vertices, 3)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-6)
    # an untrained scorer gives nearly equal logits: the weights are the prior's
    heat = np.take_along_axis(f.heat, sel, axis=1) + HEAT_EPS
    heat /= heat.sum(axis=1, keepdims=True)
    assert np.abs(np.take_along_axis(w, sel, axis=1) - heat).mean() < 0.02
    plain_w, _ = plain.predict(f)
    assert np.abs(plain_w - w).mean() > 0.05  # the plain model does not see the heat


def test_the_heat_reaches_the_network(tube):
    _, f = tube
    torch.manual_seed(0)
    model = SkinningModel(SkinningConfig(k=3, heat_prior=True))
    sel = model.select(f)
    before = model.log_weights(f, sel)
    flipped = SkinFeatures(**{**f.__dict__, "heat": f.heat[:, ::-1].copy()})
    assert (model.log_weights(flipped, sel) - before).abs().max() > 0.5
    with pytest.raises(ValueError, match=r"corrects bone heat.*heat=True"):
        model.log_weights(SkinFeatures(**{**f.__dict__, "heat": None}), sel)


def test_training_with_the_prior_learns_the_tube(tube, trained):
    ch, f = tube
    model, log = trained
    untrained = SkinningModel(model.config)
    assert (
        step_losses(model, f, ch.weights)["kl"] < 0.5 * step_losses(untrained, f, ch.weights)["kl"]
    )
    w, _ = model.predict(f)
    assert skinning_metrics(w, ch.weights, ch.vertices, ch.skeleton).avg_l1 < 0.3
    assert log["train_config"]["model"]["heat_prior"] is True


def test_a_heat_prior_checkpoint_round_trips_and_predict_weights_uses_it(tube, trained, tmp_path):
    ch, f = tube
    model, _ = trained
    save_skinning_model(model, tmp_path / "ck")
    assert json.loads((tmp_path / "ck" / "config.json").read_text())["config"]["heat_prior"]
    again = load_skinning_model(tmp_path / "ck")
    assert again.config == model.config and again.config.heat_prior
    np.testing.assert_array_equal(again.predict(f)[0], model.predict(f)[0])
    # predict_weights computes the mesh's bone heat for such a model
    np.testing.assert_allclose(
        predict_weights(again, ch.mesh, ch.skeleton), model.predict(f)[0], atol=1e-5
    )
    # a checkpoint written before the option loads as a model without the prior
    raw = json.loads((tmp_path / "ck" / "config.json").read_text())
    del raw["config"]["heat_prior"]
    plain = SkinningModel(SkinningConfig(**{**raw["config"], "heat_prior": False}))
    save_skinning_model(plain, tmp_path / "old")
    (tmp_path / "old" / "config.json").write_text(json.dumps(raw))
    assert load_skinning_model(tmp_path / "old").config.heat_prior is False
    with pytest.raises(ValueError, match="heat_prior must be true or false"):
        SkinningConfig(heat_prior="yes")


def test_the_cache_adds_bone_heat_to_a_file_without_it(tmp_path):
    plain, w = cached_zoo_features("fish", 5, 16, tmp_path, 200)
    assert plain.heat is None
    with_heat, w2 = cached_zoo_features("fish", 5, 16, tmp_path, 200, heat=True)
    assert len(list(tmp_path.iterdir())) == 1  # the same file, now with the heat
    np.testing.assert_array_equal(w, w2)
    fresh, _ = cached_zoo_features("fish", 5, 16, None, 200, heat=True)
    np.testing.assert_allclose(with_heat.heat, fresh.heat, atol=1e-6)  # the same vertices
    np.testing.assert_allclose(with_heat.heat.sum(axis=1), 1.0, atol=1e-5)


def test_train_skin_heat_prior_writes_a_checkpoint_that_records_it(tmp_path, capsys):
    out = tmp_path / "ck"
    rc = main(
        [
            "train-skin",
            "--heat-prior",
            "--out",
            str(out),
            "--characters",
            "1",
            "--steps",
            "2",
            "--validation",
            "0",
            "--resolution",
            "16",
            "--max-vertices",
            "200",
            "--families",
            "fish",
            "--cache",
            str(tmp_path / "cache"),
        ]
    )
    assert rc == 0
    assert load_skinning_model(out).config.heat_prior
    log = json.loads((out / "training_log.json").read_text())
    assert "--heat-prior" in log["command"] and "bone-heat prior" in (out / "README.md").read_text()
    capsys.readouterr()


@pytest.mark.real_rigs
def test_bench_selection_gives_a_heat_prior_checkpoint_its_bone_heat(real_rigs, tmp_path):
    from autoconnect_lite.paths import checkpoint_dir
    from autoconnect_lite.skinning.real_rigs import checkpoint_method, score_real_rigs

    fox = real_rigs / "Fox.glb"
    out = tmp_path / "selection.json"
    ckpt = checkpoint_dir("skinning_heat")
    argv = ["bench", "selection", "--real-rigs", str(fox), "--checkpoints", str(ckpt)]
    assert main([*argv, "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    method = checkpoint_method(load_skinning_model(ckpt), "skinning_heat")
    report = score_real_rigs([fox], [method], n_poses=1, progress=False)["skinning_heat"]
    got = figures["predictors"]["skinning_heat"]["avg_l1"]["geodesic"]
    assert got == pytest.approx(report.means()["avg_l1"], abs=1e-9)
