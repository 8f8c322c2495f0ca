"""Training data (cache, augmentation, batches) and the training loop (overfit, resume, DDP)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from autoconnect_lite.model import PRESETS, Augmentation, RigFormerConfig, load_checkpoint
from autoconnect_lite.paths import REPO_ROOT
from autoconnect_lite.pretrain import train as train_module
from autoconnect_lite.pretrain.augment import augment
from autoconnect_lite.pretrain.data import (
    ZOO_SOURCE,
    CharacterSet,
    cached_character_set,
    length_grouped_indices,
    make_batch,
    sample_surface,
    zoo_fingerprint,
)
from autoconnect_lite.pretrain.sample import predict_skeletons
from autoconnect_lite.pretrain.train import TrainOptions, learning_rate, train
from autoconnect_lite.pretrain.training_data import TrainingData, checkpoint_training_data
from autoconnect_lite.tokenizer import make_tokenizer, stream_level_ids, strip_padding
from autoconnect_lite.zoo import FAMILIES, VAL_SEED_START, character_specs, make_character


@pytest.fixture
def small_set(cache):
    return cached_character_set(3, 0, pool=512, progress=False)


def test_cached_set_is_built_once_and_loads_without_pickle(cache, small_set):
    files = list(cache.glob("*.npz"))
    assert len(files) == 1
    again = cached_character_set(3, 0, pool=512, progress=False)
    assert np.array_equal(again.points, small_set.points)
    with np.load(files[0], allow_pickle=False) as f:
        assert f["points"].shape == (3, 512, 3)
    family, seed = character_specs(3, 0)[1]
    gt = make_character(family, seed).skeleton
    assert (
        small_set.skeleton(1).allclose(gt)
        and small_set.families[1] == family == FAMILIES[1 % len(FAMILIES)]
    )
    with pytest.raises(ValueError, match="test split"):
        cached_character_set(2, 999_999, progress=False)
    np.savez(cache / "bad.npz", points=np.zeros(3))
    with pytest.raises(ValueError, match="missing"):
        CharacterSet.load(cache / "bad.npz")


def _zoo_copy(tmp_path) -> Path:
    copy = tmp_path / "zoo"
    for path in ZOO_SOURCE.rglob("*.py"):
        (copy / path.relative_to(ZOO_SOURCE)).parent.mkdir(parents=True, exist_ok=True)
        (copy / path.relative_to(ZOO_SOURCE)).write_bytes(path.read_bytes())
    return copy


def test_the_cache_fingerprint_hashes_the_zoo_code_and_changes_with_it(tmp_path):
    # A cache built by older zoo code must never be reused, so the name must follow the code.
    assert (ZOO_SOURCE / "generate.py").is_file()
    copy = _zoo_copy(tmp_path)
    assert zoo_fingerprint(copy) == zoo_fingerprint()
    splits = copy / "splits.py"
    text = splits.read_text()
    assert "VAL_SEED_START = 900_000" in text
    splits.write_text(text.replace("VAL_SEED_START = 900_000", "VAL_SEED_START = 900_001"))
    assert zoo_fingerprint(copy) != zoo_fingerprint()
    splits.write_text(text + "\nEXTRA = 1\n")  # a new statement is new code too
    assert zoo_fingerprint(copy) != zoo_fingerprint()
    with pytest.raises(FileNotFoundError, match="no zoo source"):
        zoo_fingerprint(tmp_path / "empty")


def test_the_cache_fingerprint_ignores_comments_docstrings_and_layout(tmp_path):
    # Editing the zoo's documentation must not rename (and so rebuild) the training caches.
    copy = _zoo_copy(tmp_path)
    generate = copy / "generate.py"
    text = generate.read_text()
    module_doc = text[text.index('"""') : text.index('"""', 3) + 3]
    assert len(module_doc) > 20
    edited = text.replace(module_doc, '"""Another module docstring, on one line."""', 1)
    edited = edited.replace("\ndef ", "\n# a new comment above a function\n\n\ndef ", 1)
    edited += "\n\n# a comment at the end\n"
    assert edited != text
    generate.write_text(edited)
    assert zoo_fingerprint(copy) == zoo_fingerprint()
    # a function's docstring rewritten
    builder = copy / "builder.py"
    btext = builder.read_text()
    start = btext.index("\n", btext.index("\ndef ") + 1) + 1  # the line after the first def
    assert btext[start:].startswith('    """')
    end = btext.index('"""', start + 7) + 3
    builder.write_text(btext[:start] + '    """Shorter."""' + btext[end:])
    assert zoo_fingerprint(copy) == zoo_fingerprint()


def test_surface_samples_lie_on_the_mesh_with_unit_normals(tube_character):
    mesh = tube_character.mesh
    p, n, w = sample_surface(mesh, 500, np.random.default_rng(0), tube_character.weights)
    _, dist, _ = mesh.nearest.on_surface(p)
    assert dist.max() < 1e-6
    assert np.allclose(np.linalg.norm(n, axis=1), 1)
    assert np.allclose(w.sum(axis=1), 1) and w.shape == (500, 4)


def _example(small_set, i=0):
    return (
        small_set.points[i].astype(float),
        small_set.normals[i].astype(float),
        small_set.skeleton(i),
        small_set.influence_idx[i].astype(np.int64),
        small_set.influence_val[i],
    )


def test_augmentations_move_points_and_skeleton_together(small_set):
    p, n, sk, idx, val = _example(small_set)
    rng = np.random.default_rng(1)
    # off: the normalized character itself
    p0, _, sk0 = augment(p, n, sk, idx, val, Augmentation(), rng)
    assert np.allclose(p0, p, atol=1e-6) and sk0.allclose(sk, atol=1e-6)
    # rotation about z then re-normalization: a similarity of the original
    p1, _, sk1 = augment(p, n, sk, idx, val, Augmentation(rotate_z_deg=180), rng)
    d0 = np.linalg.norm(p[:5, None] - sk.joints[None], axis=2)
    d1 = np.linalg.norm(p1[:5, None] - sk1.joints[None], axis=2)
    assert np.allclose(d1 / d1.mean(), d0 / d0.mean(), atol=1e-6)  # point-joint geometry kept
    # every augmentation: the result fits the unit cube and the tree is unchanged
    full = Augmentation(translate=0.3, rotate_z_deg=180, scale=0.2, bone_sigma_deg=25)
    for _ in range(5):
        p2, n2, sk2 = augment(p, n, sk, idx, val, full, rng)
        assert np.abs(p2).max() <= 0.5 + 1e-9 and np.array_equal(sk2.parents, sk.parents)
        assert np.allclose(np.linalg.norm(n2, axis=1), 1)
    with pytest.raises(ValueError, match="scale"):
        Augmentation(scale=1.5)


def test_bone_perturbation_rotates_one_subtree_rigidly(small_set):
    p, n, sk, idx, val = _example(small_set)
    _, _, sk2 = augment(
        p, n, sk, idx, val, Augmentation(bone_sigma_deg=40), np.random.default_rng(4)
    )
    moved = ~np.all(
        np.isclose(sk2.joints - sk2.joints[sk.root], sk.joints - sk.joints[sk.root], atol=1e-3),
        axis=1,
    )
    assert moved.any()
    # bone lengths keep their ratios (a rigid rotation, then one uniform re-normalization)
    keep = sk.bone_lengths > 1e-9
    ratio = sk2.bone_lengths[keep] / sk.bone_lengths[keep]
    assert np.allclose(ratio, ratio[0], rtol=1e-6)
    # the moved joints form the subtree below one joint
    top = min(np.flatnonzero(moved), key=lambda j: sk.levels[j])
    pivot = sk.parents[top]
    assert set(np.flatnonzero(moved)) <= set(sk.subtree(pivot).tolist())


def test_batches_are_padded_with_levels(small_set):
    tok = make_tokenizer("autoconnect")
    b = make_batch(small_set, [0, 1, 2], 128, tok, Augmentation(), np.random.default_rng(0))
    assert b["points"].shape == (3, 128, 6) and b["points"].dtype == torch.float32
    lengths = b["attention_mask"].sum(1).tolist()
    for i in range(3):
        seq = tok.encode(small_set.skeleton(i))
        assert lengths[i] == len(seq) and b["tokens"][i, : len(seq)].tolist() == seq
        assert b["level_ids"][i, : len(seq)].tolist() == stream_level_ids(seq, tok)
        assert (b["tokens"][i, len(seq) :] == tok.PAD).all()
        assert strip_padding(b["tokens"][i], tok.PAD) == seq
    with pytest.raises(ValueError, match="max_len"):
        make_batch(small_set, [0], 128, tok, Augmentation(), np.random.default_rng(0), max_len=20)


def test_length_grouped_batches_hold_similar_lengths():
    rng = np.random.default_rng(0)
    lengths = rng.integers(10, 80, size=1000)
    spans = [np.ptp(lengths[length_grouped_indices(lengths, 16, rng)]) for _ in range(50)]
    assert max(spans) < 20  # a random batch would span ~65
    seen = np.concatenate([length_grouped_indices(lengths, 16, rng) for _ in range(400)])
    assert len(np.unique(seen)) > 900  # (nearly) every character is drawn


def test_learning_rate_warms_up_then_decays():
    cfg = RigFormerConfig.preset("tiny", warmup_steps=10, max_steps=100, lr=1e-3, min_lr=1e-4)
    lrs = [learning_rate(s, cfg) for s in range(120)]
    assert lrs[0] == pytest.approx(1e-4) and lrs[9] == pytest.approx(1e-3)
    assert all(a >= b for a, b in itertools.pairwise(lrs[9:]))
    assert lrs[100] == pytest.approx(1e-4) and lrs[119] == pytest.approx(1e-4)


#: One training and one validation character: what the tiny runs below learn.
ONE = TrainingData(train_count=1, val_count=1)


def _tiny(**kw):
    base = {
        "max_steps": 150,
        "warmup_steps": 10,
        "lr": 1e-2,
        "min_lr": 1e-3,
        "batch_size": 4,
    }
    base.update(kw)
    return RigFormerConfig.preset("tiny", **base)


def test_a_tiny_model_overfits_one_character(cache, tmp_path):
    torch.set_num_threads(1)
    summary = train(
        _tiny(),
        TrainOptions(
            out=tmp_path / "run", val_every=0, save_every=0, progress=False, val_decode=1, data=ONE
        ),
    )
    assert summary["completed"] and summary["final_train_loss"] < 0.05
    rows = [
        json.loads(line) for line in (tmp_path / "run" / "train_log.jsonl").read_text().splitlines()
    ]
    train_rows = [r for r in rows if r["kind"] == "train"]
    assert train_rows[-1]["loss"] < train_rows[0]["loss"] / 20
    assert rows[-1]["kind"] == "val" and {"val_loss", "val_cd_j2j", "val_valid_rate"} <= set(
        rows[-1]
    )
    assert not (tmp_path / "run" / "optimizer.pt").exists()  # completed runs drop the resume state
    assert not (tmp_path / "run" / "train_state.json").exists()
    model = load_checkpoint(tmp_path / "run")
    data = cached_character_set(1, 0, progress=False)
    pts = np.concatenate([data.points[0, :256], data.normals[0, :256]], axis=1)
    pred = predict_skeletons(model, pts)[0]
    assert pred.valid and pred.tokens == make_tokenizer("autoconnect").encode(data.skeleton(0))


class _Killed(BaseException):
    """Stands for the process being killed (not an ``Exception``, so nothing catches it)."""


def _train_killed_after(steps: int, cfg, options, monkeypatch) -> None:
    """Train, the process killed once ``steps`` steps are done (before step ``steps + 1``)."""
    real_step = train_module._train_step

    def killed(run):
        if run.step == steps:
            raise _Killed
        return real_step(run)

    monkeypatch.setattr(train_module, "_train_step", killed)
    with pytest.raises(_Killed):
        train(cfg, options)
    monkeypatch.setattr(train_module, "_train_step", real_step)


def _assert_same_weights(a_dir, b_dir):
    a, b = load_checkpoint(a_dir), load_checkpoint(b_dir)
    for (name, x), y in zip(a.state_dict().items(), b.state_dict().values(), strict=True):
        torch.testing.assert_close(x, y, atol=0, rtol=0, msg=name)


def _log_steps(run_dir):
    rows = [json.loads(line) for line in (run_dir / "train_log.jsonl").read_text().splitlines()]
    return [r["step"] for r in rows if r["kind"] == "train"]


def test_ten_steps_a_kill_and_ten_resumed_steps_equal_twenty_straight(cache, tmp_path, monkeypatch):
    torch.set_num_threads(1)
    cfg = _tiny(max_steps=20, warmup_steps=4)  # the cosine part of the schedule is crossed
    opts = {
        "val_every": 0,
        "save_every": 10,
        "log_every": 1,
        "progress": False,
        "val_decode": 0,
        "data": ONE,
    }
    train(cfg, TrainOptions(out=tmp_path / "straight", **opts))

    _train_killed_after(12, cfg, TrainOptions(out=tmp_path / "resumed", **opts), monkeypatch)
    assert _log_steps(tmp_path / "resumed")[-1] == 12  # logged past its step-10 checkpoint
    summary = train(cfg, TrainOptions(out=tmp_path / "resumed", resume=True, **opts))
    assert summary["steps"] == 20 and summary["completed"]
    assert _log_steps(tmp_path / "resumed") == list(range(1, 21))  # rows 11, 12 written once
    _assert_same_weights(tmp_path / "straight", tmp_path / "resumed")
    assert not (tmp_path / "resumed" / "train_state.json").exists()  # completed: nothing to resume
    assert not (tmp_path / "resumed" / "resume").exists()


def test_the_time_limit_counts_this_launch_not_the_run(cache, tmp_path, monkeypatch):
    # each launch of a long run is one session: --time-limit gives it the minutes again
    torch.set_num_threads(1)
    cfg = _tiny(max_steps=12, warmup_steps=4)
    opts = {"val_every": 0, "save_every": 4, "progress": False, "val_decode": 0, "data": ONE}
    _train_killed_after(6, cfg, TrainOptions(out=tmp_path / "run", **opts), monkeypatch)
    state_file = tmp_path / "run" / "train_state.json"
    state = json.loads(state_file.read_text())
    state["train_seconds"] = 10 * 3600.0  # ten hours of earlier sessions
    state_file.write_text(json.dumps(state))
    summary = train(cfg, TrainOptions(out=tmp_path / "run", resume=True, time_limit_min=1, **opts))
    assert summary["completed"] and not summary["stopped_early"] and summary["steps"] == 12
    assert summary["train_seconds"] >= 10 * 3600  # the run's own clock still counts them


def test_a_run_killed_while_saving_keeps_its_previous_resume_point(cache, tmp_path, monkeypatch):
    torch.set_num_threads(1)
    cfg = _tiny(max_steps=12, warmup_steps=4)
    opts = {"val_every": 0, "save_every": 4, "progress": False, "val_decode": 0, "data": ONE}
    train(cfg, TrainOptions(out=tmp_path / "straight", **opts))

    real_save, saves = torch.save, []

    def killed_in_the_second_save(obj, f, *args, **kwargs):
        saves.append(f)
        if len(saves) == 2:  # step 8: its weights are written, the optimizer state is not
            Path(f).write_bytes(b"half an optimizer")
            raise _Killed
        return real_save(obj, f, *args, **kwargs)

    monkeypatch.setattr(torch, "save", killed_in_the_second_save)
    run = tmp_path / "killed"
    with pytest.raises(_Killed):
        train(cfg, TrainOptions(out=run, **opts))
    monkeypatch.setattr(torch, "save", real_save)
    state = json.loads((run / "train_state.json").read_text())
    assert state["step"] == 4 and (run / state["files"] / "optimizer.pt").is_file()
    summary = train(cfg, TrainOptions(out=run, resume=True, **opts))
    assert summary["steps"] == 12
    _assert_same_weights(tmp_path / "straight", run)
    assert not (run / "resume").exists()  # the half-written step-8 folder went with the rest


def test_a_state_file_naming_a_missing_resume_point_is_refused(cache, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "train_state.json").write_text('{"step": 5, "files": "resume/step-00000005"}')
    with pytest.raises(ValueError, match="step-00000005"):
        train(_tiny(max_steps=6), TrainOptions(out=run, resume=True, progress=False, data=ONE))


def test_ddp_two_cpu_processes_train_a_few_steps(cache, tmp_path):
    cached_character_set(4, 0, progress=False)
    cached_character_set(2, VAL_SEED_START, progress=False)
    env = dict(os.environ, OMP_NUM_THREADS="1", AUTOCONNECT_CACHE=str(cache))
    cmd = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--standalone",
        "--nproc_per_node",
        "2",
        "-m",
        "autoconnect_lite",
        "train-rig",
        "--preset",
        "tiny",
        "--out",
        str(tmp_path / "ddp"),
        "--steps",
        "3",
        "--train-count",
        "4",
        "--val-count",
        "2",
        "--val-decode",
        "1",
        "--no-progress",
        "--threads",
        "1",
    ]
    result = subprocess.run(
        cmd, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=240, check=False
    )
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads((tmp_path / "ddp" / "summary.json").read_text())
    assert summary["world_size"] == 2 and summary["steps"] == 3 and summary["completed"]
    load_checkpoint(tmp_path / "ddp")


def test_train_rig_sets_any_config_field(cache, tmp_path, capsys):
    from autoconnect_lite.cli import main

    out = tmp_path / "knobs"
    common = [
        "train-rig",
        "--preset",
        "tiny",
        "--out",
        str(out),
        "--steps",
        "2",
        "--train-count",
        "2",
        "--val-count",
        "1",
        "--val-decode",
        "0",
        "--no-progress",
        "--threads",
        "1",
    ]
    assert main(common + ["--set", "n_latents=8", "--set", "augment={}"]) == 0
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["n_latents"] == 8 and config["max_steps"] == 2
    assert config["augment"] == dataclasses.asdict(Augmentation())
    assert main(common + ["--set", "colour=red"]) == 2
    assert "--set colour: not a RigFormerConfig field" in capsys.readouterr().err
    assert main(common + ["--set", "n_latents"]) == 2
    assert "--set needs FIELD=VALUE" in capsys.readouterr().err


@pytest.fixture(scope="module")
def shared_cache(tmp_path_factory):
    """One data cache for the preset runs below (they use the same two characters)."""
    return tmp_path_factory.mktemp("preset_cache")


#: What shrinks any preset to a model and batch this machine trains in a second; the
#: recipe itself (augmentations, optimizer, schedule, sequence limits) stays the preset's.
SHRINK = [
    "d_model=32",
    "n_heads=2",
    "n_layers=1",
    "n_points=128",
    "n_latents=8",
    "encoder_layers=1",
    "batch_size=2",
]


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_every_preset_builds_and_trains_for_a_step(preset, shared_cache, tmp_path, monkeypatch):
    from autoconnect_lite.cli import main

    monkeypatch.setenv("AUTOCONNECT_CACHE", str(shared_cache))
    args = [
        "train-rig",
        "--preset",
        preset,
        "--out",
        str(tmp_path / preset),
        "--steps",
        "1",
        "--train-count",
        "2",
        "--val-count",
        "1",
        "--val-decode",
        "0",
        "--no-progress",
        "--threads",
        "1",
    ]
    for setting in SHRINK:
        args += ["--set", setting]
    assert main(args) == 0
    config = RigFormerConfig.from_dict(
        json.loads((tmp_path / preset / "config.json").read_text())["config"]
    )
    assert config.augment == PRESETS[preset].augment
    summary = json.loads((tmp_path / preset / "summary.json").read_text())
    assert summary["steps"] == 1 and np.isfinite(summary["final_train_loss"])


def test_augmentation_refuses_unknown_keys_in_one_line(capsys):
    with pytest.raises(ValueError, match=r"unknown augmentation keys \['rotate_z'\]"):
        RigFormerConfig(augment={"rotate_z": True, "scale": 0.1})
    from autoconnect_lite.cli import main

    assert (
        main(
            [
                "train-rig",
                "--preset",
                "tiny",
                "--out",
                "unused",
                "--set",
                'augment={"rotate_z": true}',
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert "unknown augmentation keys ['rotate_z']" in err and len(err.splitlines()) == 1


def test_the_unsorted_ablation_sees_a_fresh_sibling_order_in_every_example(small_set):
    from autoconnect_lite.pretrain.data import make_example

    unsorted = make_tokenizer("autoconnect_unsorted")
    biped = 0  # its root has legs and a spine: siblings to order
    seqs = {
        tuple(
            make_example(small_set, biped, 64, unsorted, Augmentation(), np.random.default_rng(s))[
                1
            ]
        )
        for s in range(6)
    }
    assert len(seqs) > 1  # the order changes from example to example ...
    sorted_tok = make_tokenizer("autoconnect")
    canonical = {
        tuple(sorted_tok.encode(unsorted.decode(list(s)))) for s in seqs
    }  # ... the tree does not
    assert len(canonical) == 1


def test_a_held_out_family_is_never_trained_or_validated_on(cache, tmp_path, capsys):
    from autoconnect_lite.cli import main

    assert TrainingData.preset("tiny", held_out_family="fish").training_families == tuple(
        f for f in FAMILIES if f != "fish"
    )
    with pytest.raises(ValueError, match="held_out_family must be one of"):
        TrainingData.preset("tiny", held_out_family="unicorn")
    everything = cached_character_set(3, 0, pool=64, progress=False)
    assert cached_character_set(
        3, 0, pool=64, progress=False, families=FAMILIES
    ).seeds.tolist() == (everything.seeds.tolist())  # all families: the default set and its file
    out = tmp_path / "held_out"
    args = [
        "train-rig",
        "--preset",
        "tiny",
        "--out",
        str(out),
        "--steps",
        "1",
        "--hold-out",
        "fish",
    ]
    args += ["--train-count", "9", "--val-count", "2", "--val-decode", "0", "--no-progress"]
    assert main(args) == 0
    assert checkpoint_training_data(out).held_out_family == "fish"
    assert "held_out_family" not in json.loads((out / "config.json").read_text())["config"]
    seen = [np.load(f)["families"].tolist() for f in sorted(cache.glob("zoo_only-*.npz"))]
    assert len(seen) == 2 and all(fams and "fish" not in fams for fams in seen)
    assert set(seen[0]) | set(seen[1]) == set(FAMILIES) - {"fish"}
    evaluate = ["evaluate-rig", "--checkpoint", str(out), "--count", "2", "--families", "fish"]
    assert main([*evaluate, "--no-progress", "--per-character"]) == 0
    printed = capsys.readouterr().out
    assert "fish/1000000" in printed and "fish/1000001" in printed and "biped/" not in printed


def test_train_rig_warm_starts_a_model_with_local_tokens(cache, tmp_path):
    from autoconnect_lite.cli import main
    from autoconnect_lite.model import load_checkpoint

    common = ["--steps", "2", "--train-count", "2", "--val-count", "1", "--val-decode", "0"]
    common += ["--no-progress", "--threads", "1"]
    plain = tmp_path / "plain"
    assert main(["train-rig", "--preset", "tiny", "--out", str(plain), *common]) == 0
    local = tmp_path / "local"
    args = ["train-rig", "--init", str(plain), "--out", str(local), "--lr", "0", *common]
    assert main([*args, "--set", "local_tokens=8", "--set", "local_k=4"]) == 0
    start, after = load_checkpoint(plain), load_checkpoint(local)
    assert after.config.local_tokens == 8 and after.config.n_latents == start.config.n_latents
    # at learning rate 0 the plain parts keep the weights they started from
    plain_state = start.state_dict()
    for name, value in after.state_dict().items():
        if name in plain_state:
            assert torch.equal(value, plain_state[name]), name
    summary = json.loads((local / "summary.json").read_text())
    assert summary["init"] == str(plain) and summary["steps"] == 2
    # its lineage names what it was trained on top of by weights, so it survives a copy
    from autoconnect_lite.model import ancestry, weights_digest

    assert ancestry(plain) == [] and ancestry(local) == [weights_digest(plain)]
    # the warm-started model is evaluated like any other; the JSON names its refinement
    for refine in ("none", "snap", "center"):
        out_json = tmp_path / f"eval_{refine}.json"
        argv = ["evaluate-rig", "--checkpoint", str(local), "--count", "2", "--no-progress"]
        assert main([*argv, "--refine", refine, "--json", str(out_json)]) == 0
        summary = json.loads(out_json.read_text())
        assert summary["refine"] == refine and 0 <= summary["outside_rate"] <= 1
        assert summary["checkpoint"] == str(local)
        assert summary["joint_ratio"] > 0 and summary["count"] == 2
