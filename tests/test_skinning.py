"""Skinning: DESIGN §7 metrics, features, top-k, weight predictor, training, checkpoints, CLI."""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
import torch

from autoconnect_lite import Skeleton
from autoconnect_lite.cli import main
from autoconnect_lite.lbs import random_rotations, skinning_matrices
from autoconnect_lite.skinning import (
    SkinFeatures,
    SkinningConfig,
    SkinningModel,
    avg_l1,
    compute_features,
    load_skinning_model,
    pair_features,
    save_skinning_model,
    skinning_metrics,
    top_k_joints,
    weight_features,
)
from autoconnect_lite.skinning.evaluation import SkinRow, binding_error, skin_summary
from autoconnect_lite.skinning.features import N_PAIR_FEATURES, N_WEIGHT_FEATURES
from autoconnect_lite.skinning.train import TrainConfig, step_losses, train_skinning


@pytest.fixture(scope="module")
def tube():
    from conftest import make_tube_character

    ch = make_tube_character(n_joints=5)
    return ch, compute_features(ch)


@pytest.fixture(scope="module")
def trained(tube):
    ch, f = tube
    torch.manual_seed(0)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small matrices: one thread is fastest, and the CPU is shared
    try:
        model, log = train_skinning(
            TrainConfig(
                model=SkinningConfig(selection="geodesic", k=3), steps=200, batch_vertices=128
            ),
            data=[(f, ch.weights)],
            progress=False,
        )
    finally:
        torch.set_num_threads(threads)
    return model, log


# ---------------------------------------------------------------------- metrics
def test_skinning_metrics_by_hand():
    sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2]], [-1, 0, 1])
    x = np.array([[0.1, 0, 0.5], [0.1, 0, 1.5], [0.1, 0, 1.0]])
    gt = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0.5, 0.5]])
    pred = np.array([[0.97, 0.03, 0], [0.5, 0.5, 0], [0, 0.2, 0.8]])
    m = skinning_metrics(pred, gt, x, sk, n_poses=3, seed=7)
    # influences (>= 0.05): gt {0:0, 1:1, 2:1, 2:2} -> 4; pred {0:0, 1:0, 1:1, 2:1, 2:2} -> 5; hits 4
    assert m.precision == pytest.approx(4 / 5)
    assert m.recall == pytest.approx(4 / 4)
    # L1 rows: 0.06, 1.0, 0.6 -> mean 1.66 / 3
    assert m.avg_l1 == pytest.approx((0.06 + 1.0 + 0.6) / 3)
    # avg dist: poses are the i-th draws of random_rotations from default_rng(seed)
    rng = np.random.default_rng(7)
    per_pose = []
    for _ in range(3):
        mats = skinning_matrices(sk, random_rotations(3, rng))
        xh = np.c_[x, np.ones(3)]
        pose = lambda w, mats=mats, xh=xh: np.einsum("vj,jab,vb->va", w, mats[:, :3, :], xh)
        per_pose.append(np.linalg.norm(pose(pred) - pose(gt), axis=1).mean())
    assert m.avg_dist == pytest.approx(np.mean(per_pose))
    assert avg_l1(pred, gt) == m.avg_l1  # the same figure without posing the mesh


def test_avg_l1_names_bad_weights():
    gt, bad = np.eye(3), np.eye(3)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="pred_weights must have shape"):
        avg_l1(np.eye(2), gt)
    with pytest.raises(ValueError, match="pred_weights contain NaN or inf \\(vertex 1\\)"):
        avg_l1(bad, gt)
    with pytest.raises(ValueError, match="gt_weights must have shape \\(V, J\\)"):
        avg_l1(gt, np.ones(3))


def test_skinning_metrics_of_the_ground_truth_itself(tube):
    ch, _ = tube
    m = skinning_metrics(ch.weights, ch.weights, ch.vertices, ch.skeleton)
    assert (m.precision, m.recall, m.avg_l1, m.avg_dist) == (1.0, 1.0, 0.0, 0.0)


def test_skinning_metrics_seed_fixes_the_poses(tube):
    ch, _ = tube
    pred = np.roll(ch.weights, 1, axis=1)
    a = skinning_metrics(pred, ch.weights, ch.vertices, ch.skeleton, seed=0)
    b = skinning_metrics(pred, ch.weights, ch.vertices, ch.skeleton, seed=0)
    c = skinning_metrics(pred, ch.weights, ch.vertices, ch.skeleton, seed=1)
    assert a == b
    assert a.avg_dist != c.avg_dist and a.avg_l1 == c.avg_l1


def test_skinning_metrics_rejects_bad_input(tube):
    ch, _ = tube
    with pytest.raises(ValueError, match="pred_weights must have shape"):
        skinning_metrics(ch.weights[:, :2], ch.weights, ch.vertices, ch.skeleton)
    bad = ch.weights.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="gt_weights contain NaN"):
        skinning_metrics(ch.weights, bad, ch.vertices, ch.skeleton)


def test_binding_error_by_hand():
    gt = np.array([[0.5, 0.5, 0.0], [0.0, 0.02, 0.98]])
    # vertex 0 selected {0}: misses joint 1; vertex 1 selected {2}: 0.02 is no influence
    assert binding_error(np.array([[0], [2]]), gt) == pytest.approx(1 / 3)
    assert binding_error(np.array([[0, 1], [2, 0]]), gt) == 0.0


def test_summary_reports_near_contact_characters_apart():
    rows = [
        SkinRow(
            "a/1",
            {"precision": 1, "recall": 1, "avg_l1": 0.2, "avg_dist": 0.01, "binding_error": 0},
            0.0,
        ),
        SkinRow(
            "b/2",
            {
                "precision": 0.5,
                "recall": 0.5,
                "avg_l1": 0.6,
                "avg_dist": 0.03,
                "binding_error": 0.2,
            },
            0.3,
        ),
    ]
    s = skin_summary(rows)
    assert s["avg_l1"] == pytest.approx(0.4) and s["count"] == 2
    assert s["near_contact_avg_l1"] == pytest.approx(0.6) and s["near_contact_count"] == 1


# ---------------------------------------------------------------------- features, model
def test_features_and_cache_round_trip(tube, tmp_path):
    ch, f = tube
    assert f.distances.shape == (ch.n_vertices, 5, 4)
    assert (f.distances[..., 3] >= f.distances[..., 0] - 1e-6).all()  # volumetric >= Euclidean
    pairs = pair_features(f)
    assert pairs.shape == (ch.n_vertices, 5, N_PAIR_FEATURES)
    assert torch.isfinite(pairs).all()
    f.save(tmp_path / "f.npz", weights=ch.weights)
    g = SkinFeatures.load(tmp_path / "f.npz")
    for name in ("positions", "normals", "joints", "parents", "end_joint", "distances"):
        np.testing.assert_array_equal(getattr(f, name), getattr(g, name))
    np.savez(tmp_path / "old.npz", version=np.int64(0))
    with pytest.raises(ValueError, match="version"):
        SkinFeatures.load(tmp_path / "old.npz")


def test_weight_features_place_the_vertex_along_its_handle():
    # a chain of 3 joints up the z axis; joint j's handle ends at j + 1, the last is a leaf
    rng = np.random.default_rng(0)
    joints = np.array([[0, 0, 0], [0, 0, 0.4], [0, 0, 0.8]], dtype=np.float32)
    positions = rng.uniform(-0.2, 1.0, (40, 3)).astype(np.float32)
    f = SkinFeatures(
        positions,
        np.tile(np.float32([1, 0, 0]), (40, 1)),
        joints,
        np.array([-1, 0, 1]),
        np.tile(np.int16([1, 2, 2]), (40, 1)),
        rng.uniform(0, 1, (40, 3, 4)).astype(np.float32),
    )
    sel = np.tile(np.arange(3), (40, 1))
    w = weight_features(f, sel)
    assert w.shape == (40, 3, N_WEIGHT_FEATURES)
    np.testing.assert_array_equal(w[..., :N_PAIR_FEATURES], pair_features(f, sel))
    t, rel, off = w[..., 20].numpy(), w[..., 21:24].numpy(), w[..., 24:27].numpy()
    # joint 0's segment runs from z = 0 to 0.4: t is the clamped height along it
    np.testing.assert_allclose(t[:, 0], np.clip(positions[:, 2] / 0.4, 0, 1), atol=1e-6)
    np.testing.assert_allclose(t[:, 1], np.clip((positions[:, 2] - 0.4) / 0.4, 0, 1), atol=1e-6)
    assert (t[:, 2] == 0).all()  # a leaf's handle is its point
    np.testing.assert_allclose(rel, positions[:, None] - joints[None], atol=1e-6)
    closest = joints[None] + t[..., None] * (joints[[1, 2, 2]] - joints)[None]
    np.testing.assert_allclose(off, positions[:, None] - closest, atol=1e-6)


def test_top_k_contains_the_argmax():
    rng = np.random.default_rng(0)
    probs = rng.random((50, 9))
    sel = top_k_joints(probs, 6)
    assert sel.shape == (50, 6)
    assert (sel[:, 0] == probs.argmax(axis=1)).all()
    assert all(len(set(r)) == 6 for r in sel.tolist())
    dists = rng.random((50, 9))
    assert (top_k_joints(dists, 6, largest=False)[:, 0] == dists.argmin(axis=1)).all()
    assert top_k_joints(probs[:, :4], 6).shape == (50, 4)  # fewer joints than k


@pytest.mark.parametrize("selection", ["geodesic", "knn"])
def test_predicted_weights_are_a_partition_of_unity(tube, selection):
    ch, f = tube
    model = SkinningModel(SkinningConfig(selection=selection, k=3))
    w, sel = model.predict(f, chunk=100)
    assert w.shape == (ch.n_vertices, 5) and sel.shape == (ch.n_vertices, 3)
    assert (w >= 0).all()
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-9)
    outside = np.ones_like(w, dtype=bool)
    np.put_along_axis(outside, sel, False, axis=1)
    assert (w[outside] == 0).all()  # only selected joints carry weight
    if selection == "knn":
        np.testing.assert_array_equal(sel, top_k_joints(f.euclidean(), 3, largest=False))


def test_predict_weights_a_given_selection_and_refuses_a_wrong_one(tube):
    ch, f = tube
    model = SkinningModel(SkinningConfig(selection="geodesic", k=3))
    given = np.tile(np.array([4, 0, 2]), (ch.n_vertices, 1))
    w, sel = model.predict(f, chunk=64, selected=given)
    np.testing.assert_array_equal(sel, given)  # the model's own selection is not used
    assert (w[:, [1, 3]] == 0).all() and np.allclose(w.sum(axis=1), 1.0)
    # the weights over a selection are the predictor's, whoever selected
    own_w, own_sel = model.predict(f)
    again, _ = model.predict(f, selected=own_sel)
    np.testing.assert_allclose(again, own_w, atol=1e-6)
    with pytest.raises(ValueError, match=r"selected must be \(\d+, k\)"):
        model.predict(f, selected=given[:-1])
    with pytest.raises(ValueError, match=r"outside 0\.\.4"):
        model.predict(f, selected=given + 1)


def test_knn_model_has_no_probability_module(tube):
    _, f = tube
    with pytest.raises(ValueError, match="no bone probability module"):
        SkinningModel(SkinningConfig(selection="knn")).influence_logits(f)
    with pytest.raises(ValueError, match="selection must be one of"):
        SkinningConfig(selection="nearest")


def test_training_learns_the_tube(tube, trained):
    ch, f = tube
    model, log = trained
    torch.manual_seed(0)
    untrained = SkinningModel(model.config)
    before = step_losses(untrained, f, ch.weights)
    after = step_losses(model, f, ch.weights)
    assert after["bce"] < 0.5 * before["bce"] and after["kl"] < 0.5 * before["kl"]
    w, sel = model.predict(f)
    m = skinning_metrics(w, ch.weights, ch.vertices, ch.skeleton)
    assert m.recall > 0.9 and m.avg_l1 < 0.3
    assert binding_error(sel, ch.weights) < 0.05
    assert log["steps"] == 200 and set(log["final_losses"]) == {"bce", "kl", "loss"}


def test_checkpoint_round_trip(tube, trained, tmp_path):
    _, f = tube
    model, _ = trained
    save_skinning_model(model, tmp_path / "ck")
    again = load_skinning_model(tmp_path / "ck")
    assert again.config == model.config
    np.testing.assert_array_equal(again.predict(f)[0], model.predict(f)[0])
    with pytest.raises(FileNotFoundError, match=r"model\.safetensors is missing"):
        (tmp_path / "ck" / "model.safetensors").unlink()
        load_skinning_model(tmp_path / "ck")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "config.json").write_text(json.dumps({"kind": "rigformer"}))
    (tmp_path / "other" / "model.safetensors").write_bytes(b"")
    with pytest.raises(ValueError, match="not a skinning checkpoint"):
        load_skinning_model(tmp_path / "other")
    # a checkpoint of the previous weight predictor (20 features per pair) is named as such
    save_skinning_model(model, tmp_path / "old")
    raw = json.loads((tmp_path / "old" / "config.json").read_text())
    del raw["config"]["n_weight_features"]
    (tmp_path / "old" / "config.json").write_text(json.dumps(raw))
    with pytest.raises(ValueError, match=r"older autoconnect-lite.*train-skin"):
        load_skinning_model(tmp_path / "old")


# ---------------------------------------------------------------------- commands
def test_train_and_evaluate_commands(tmp_path, capsys):
    zoo = pytest.importorskip("autoconnect_lite.zoo")
    family = zoo.FAMILIES[0]
    out = tmp_path / "ck"
    rc = main(
        [
            "train-skin",
            "--selection",
            "knn",
            "--out",
            str(out),
            "--characters",
            "1",
            "--steps",
            "3",
            "--batch-vertices",
            "64",
            "--validation",
            "0",
            "--families",
            family,
            "--cache",
            str(tmp_path / "cache"),
        ]
    )
    assert rc == 0
    for name in ("model.safetensors", "config.json", "training_log.json", "README.md"):
        assert (out / name).is_file()
    log = json.loads((out / "training_log.json").read_text())
    assert log["command"].startswith("autoconnect-lite train-skin --selection knn")
    assert list((tmp_path / "cache").glob(f"{family}_0_*.npz"))  # features were cached
    rc = main(
        [
            "evaluate-skin",
            "--checkpoint",
            str(out),
            "--zoo-seed-start",
            "1000000",
            "--count",
            "1",
            "--families",
            family,
            "--json",
            str(tmp_path / "e.json"),
            "--rows",
            str(tmp_path / "rows.json"),
        ]
    )
    assert rc == 0
    rows = json.loads((tmp_path / "rows.json").read_text())["rows"]
    assert [r["id"] for r in rows] == [f"{family}/1000000"]
    summary = json.loads((tmp_path / "e.json").read_text())
    for key in (
        "precision",
        "recall",
        "avg_l1",
        "avg_dist",
        "binding_error",
        "count",
        "near_contact_avg_l1",
        "near_contact_count",
    ):
        assert key in summary
    assert all(isinstance(v, (int, float)) or v is None for v in summary.values())
    assert 0 <= summary["precision"] <= 1 and summary["count"] == 1
    capsys.readouterr()
    assert main(["evaluate-skin", "--checkpoint", str(tmp_path / "missing")]) == 2
    assert "missing" in capsys.readouterr().err


def test_field_views_draw_one_panel_per_field(tube):
    pytest.importorskip("pyvista")
    from autoconnect_lite.skinning.figures import PANEL_SIZE, field_views

    ch, f = tube
    view = field_views(
        ch.vertices,
        ch.mesh.faces,
        {"euclidean": f.distances[:, 1, 0], "volumetric": f.distances[:, 1, 3]},
        skeleton=ch.skeleton,
        highlight=1,
        bar="distance",
    )
    try:
        img = view.image()
        assert img.shape[1] == 2 * PANEL_SIZE[0]
        left, right = img[:, : PANEL_SIZE[0]], img[:, PANEL_SIZE[0] :]
        for panel in (left, right):  # something was drawn in both panels
            assert (panel != panel[0, 0]).any(axis=2).mean() > 0.01
    finally:
        view.close()
    with pytest.raises(ValueError, match="one value per vertex"):
        field_views(ch.vertices, ch.mesh.faces, {"bad": np.zeros(3)})


def test_the_field_picker_shows_the_field_and_joint_picked(tube):
    pytest.importorskip("pyvista")
    from autoconnect_lite.skinning.figures import FieldPicker, field_views

    ch, f = tube
    fields = {"Euclidean": f.distances[:, :, 0], "volumetric": f.distances[:, :, 3]}
    picker = FieldPicker(ch.vertices, ch.mesh.faces, fields, ch.skeleton, joint=1)
    try:
        first = picker.view.image()
        picker.field.value = "volumetric"
        assert (picker.view.image() != first).any(axis=2).mean() > 0.01  # another field
        picker.field.value = "Euclidean"
        np.testing.assert_array_equal(picker.view.image(), first)  # redrawn, not drifted
        picker.joint.value = ch.skeleton.names[3]
        # the same picture field_views draws of that joint's field, on the joint's scale
        top = max(np.percentile(d[:, 3], 95) for d in fields.values())
        name = f"Euclidean distance to {ch.skeleton.names[3]}"
        fresh = field_views(
            ch.vertices,
            ch.mesh.faces,
            {name: fields["Euclidean"][:, 3]},
            skeleton=ch.skeleton,
            highlight=3,
            clim=(0.0, top),
            bar="distance",
        )
        np.testing.assert_array_equal(picker.view.image(), fresh.image())
        fresh.close()
        assert picker.view.mode == "static"  # the tests' headless setting
        still = base64.b64decode(picker._repr_mimebundle_()["image/png"])
        assert still == picker.view.png()  # a page without a kernel shows the field picked
    finally:
        picker.view.close()
    with pytest.raises(ValueError, match="must have shape"):
        FieldPicker(ch.vertices, ch.mesh.faces, {"bad": np.zeros(3)}, ch.skeleton)


# ---------------------------------------------------------------------- fast path = reference
def _reference_end_joint(points, sk):
    """The straightforward nearest-segment loop and (V, J, J) end-point match."""
    from autoconnect_lite.skeleton import handle_segments, segment_distances

    starts, ends, owner = handle_segments(sk)
    seg_d, _ = segment_distances(np.asarray(points, dtype=np.float64), starts, ends)
    dist = np.full((len(points), sk.n_joints), np.inf)
    best = np.zeros((len(points), sk.n_joints), dtype=np.int64)
    for s, j in enumerate(owner):
        closer = seg_d[:, s] < dist[:, j]
        dist[closer, j] = seg_d[closer, s]
        best[closer, j] = s
    end_pts = ends[best]
    gaps = np.linalg.norm(end_pts[:, :, None] - sk.joints[None, None], axis=3)  # (V, J, J)
    end_joint = np.argmin(gaps, axis=2)
    return dist, end_pts, end_joint


def _reference_predict(model, f):
    """Every pair scored in float32, top k, and the weight predictor's [pair, context] input."""
    with torch.no_grad():
        sel = top_k_joints(model.probability(pair_features(f)), model.config.k)
        wp = model.weights
        h = wp.encode(weight_features(f, sel))
        ctx = h.max(dim=1).values
        logits = wp.score(torch.cat([h, ctx[:, None].expand_as(h)], dim=2)).squeeze(-1)
        w = torch.softmax(logits, dim=1).double().numpy()
    out = np.zeros((f.n_vertices, f.n_joints))
    np.put_along_axis(out, sel, w / w.sum(axis=1, keepdims=True), axis=1)
    return out, sel


@pytest.fixture(scope="module")
def dragon():
    from autoconnect_lite.zoo import make_character

    ch = make_character("dragon", 1_000_000)  # 4,652 vertices, 56 joints (a branchy tree)
    return ch, compute_features(ch)


def test_features_match_the_reference_loops(dragon):
    from autoconnect_lite.skeleton import nearest_handle_segment

    ch, f = dragon
    some = np.arange(0, ch.n_vertices, 4)  # the reference holds (V, J, J, 3) floats
    dist, end_pts, end_joint = _reference_end_joint(ch.vertices[some], ch.skeleton)
    got_d, got_ends = nearest_handle_segment(ch.vertices[some], ch.skeleton)
    np.testing.assert_array_equal(got_d, dist)
    np.testing.assert_array_equal(got_ends, end_pts)
    np.testing.assert_array_equal(f.end_joint[some], end_joint)
    np.testing.assert_array_equal(f.euclidean()[some], np.minimum(dist, 2.0).astype(np.float32))


@pytest.mark.parametrize("bfloat16", [True, False])
def test_predict_matches_the_reference(dragon, monkeypatch, bfloat16):
    from autoconnect_lite.paths import checkpoint_dir
    from autoconnect_lite.skinning import model as model_module

    # the screen's result does not depend on the CPU, only its speed: run it everywhere
    monkeypatch.setattr(model_module, "_fast_bfloat16", lambda: bfloat16)
    f = dragon[1].subset(np.arange(0, dragon[0].n_vertices, 4))
    model = load_skinning_model(checkpoint_dir("skinning"))
    ref_w, ref_sel = _reference_predict(model, f)
    w, sel = model.predict(f)
    np.testing.assert_array_equal(sel, ref_sel)  # same joints, best first
    assert np.abs(w - ref_w).max() < 1e-5
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-9)


def test_a_screen_that_misses_falls_back_to_float32(dragon, monkeypatch):
    from autoconnect_lite.paths import checkpoint_dir
    from autoconnect_lite.skinning import model as model_module

    monkeypatch.setattr(model_module, "_fast_bfloat16", lambda: True)
    _, f = dragon
    part = f.subset(np.arange(300))
    model = load_skinning_model(checkpoint_dir("skinning"))
    exact = model.select(part)
    bad = model.probability.screen
    monkeypatch.setattr(model.probability, "screen", lambda x: 0.5 * bad(x))  # far too flat
    np.testing.assert_array_equal(model._screened_select(part), exact)


def test_a_mixed_training_set_takes_every_zoo_setting_in_turn():
    from autoconnect_lite.skinning.train import MIX, training_characters, validation_characters

    assert set(MIX) == {(p, d) for p in ("rest", "contact") for d in ("base", "dense")}
    cfg = TrainConfig(n_characters=8, n_validation=4, settings=MIX)
    chars = training_characters(cfg)
    assert [(p, d) for _, _, p, d, _ in chars] == list(MIX) * 2
    assert [s for _, s, *_ in chars] == list(range(8))  # the seeds do not change
    assert [(p, d) for _, _, p, d, _ in validation_characters(cfg)] == list(MIX)
    plain = TrainConfig(n_characters=3, pose="contact", detail="dense")
    assert {(p, d) for _, _, p, d, _ in training_characters(plain)} == {("contact", "dense")}


def test_train_skin_mix_refuses_a_single_setting_beside_it(tmp_path, capsys):
    rc = main(["train-skin", "--out", str(tmp_path / "ck"), "--mix", "--pose", "contact"])
    assert rc == 2
    assert "--mix" in capsys.readouterr().err
    assert not (tmp_path / "ck").exists()


def test_compare_skin_pairs_the_same_characters_and_reports_relative_changes(tmp_path, capsys):
    zoo = pytest.importorskip("autoconnect_lite.zoo")
    family = zoo.FAMILIES[0]
    for selection in ("knn", "geodesic"):
        common = ["--characters", "1", "--steps", "3", "--batch-vertices", "64"]
        common += ["--validation", "0", "--families", family, "--cache", str(tmp_path / "c")]
        assert (
            main(
                [
                    "train-skin",
                    "--selection",
                    selection,
                    "--out",
                    str(tmp_path / selection),
                    *common,
                ]
            )
            == 0
        )
    out = tmp_path / "compare.json"
    args = ["compare-skin", "--checkpoints", str(tmp_path / "knn"), str(tmp_path / "geodesic")]
    assert (
        main([*args, "--count", "2", "--no-progress", "--resamples", "200", "--json", str(out)])
        == 0
    )
    result = json.loads(out.read_text())
    assert result["baseline"] == "knn" and result["characters"]["count"] == 2
    change = result["changes"]["geodesic"]["avg_l1"]
    a, b = (result["summaries"][n]["avg_l1"] for n in ("knn", "geodesic"))
    assert change["mean_change"] == pytest.approx(b - a)
    assert change["relative_change"] == pytest.approx(b / a - 1)
    assert change["relative_low"] <= change["relative_change"] <= change["relative_high"]
    assert "avg_l1" in capsys.readouterr().out
    assert main(["compare-skin", "--checkpoints", str(tmp_path / "knn"), "--count", "1"]) == 2
    assert "two skinning checkpoints" in capsys.readouterr().err


def test_a_relative_change_interval_covers_the_truth_and_refuses_a_zero_baseline():
    from autoconnect_lite.scoring.reports import paired_relative_change

    rng = np.random.default_rng(0)
    a = rng.uniform(0.5, 1.5, 400)
    b = a * 0.8 + rng.normal(0, 0.05, 400)  # 20 % lower
    change, lo, hi = paired_relative_change(a, b, n=2000)
    assert lo < -0.2 < hi and lo < change < hi < -0.15
    with pytest.raises(ValueError, match="baseline mean"):
        paired_relative_change([0.0, 0.0], [1.0, 2.0])


def test_end_joints_mix_drops_them_in_every_other_round_of_the_families():
    from autoconnect_lite.skinning.train import training_characters

    cfg = TrainConfig(n_characters=32, end_joints="mix", families=("biped", "fish"))
    ends = [e for *_, e in training_characters(cfg)]
    assert ends == (["keep"] * 2 + ["drop"] * 2) * 8  # each family both ways
    assert {e for *_, e in training_characters(TrainConfig(n_characters=4))} == {"keep"}
    with pytest.raises(ValueError, match="end_joints must be one of"):
        TrainConfig(end_joints="trim")


def test_features_without_end_joints_are_cached_under_their_own_name(tmp_path):
    from autoconnect_lite.skinning.features import cached_zoo_features

    kept, _ = cached_zoo_features("fish", 5, 16, tmp_path, 200)
    dropped, w = cached_zoo_features("fish", 5, 16, tmp_path, 200, end_joints="drop")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert len(names) == 2 and any("_noends_" in n for n in names)
    assert dropped.n_joints < kept.n_joints and w.shape == (200, dropped.n_joints)
    again, _ = cached_zoo_features("fish", 5, 16, tmp_path, 200, end_joints="drop")
    np.testing.assert_array_equal(again.distances, dropped.distances)
    with pytest.raises(ValueError, match="end_joints must be one of"):
        cached_zoo_features("fish", 5, 16, None, end_joints="tips")
