"""Joint density: the zoo's characters at three densities, the model's density condition,
and asking ``rig``/``evaluate-rig`` for one."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from autoconnect_lite.model import PRESETS, RigFormer, save_checkpoint, warm_start
from autoconnect_lite.model.config import DENSITIES, STANDARD_DENSITY
from autoconnect_lite.model.likelihood import sequence_log_likelihoods
from autoconnect_lite.pretrain.data import CharacterSet, cached_character_set, make_batch
from autoconnect_lite.pretrain.density import (
    DIGIT_PREFIXES,
    character_at_density,
    coarse_mask,
    keep_joints,
)
from autoconnect_lite.pretrain.sample import SamplingOptions, predict_skeletons
from autoconnect_lite.scoring.reports import Report
from autoconnect_lite.skeleton import Skeleton, SkeletonError
from autoconnect_lite.tokenizer import make_tokenizer
from autoconnect_lite.zoo import make_character
from autoconnect_lite.zoo.generate import joint_names


def test_cut_joints_hand_their_children_to_the_nearest_kept_ancestor():
    # root - a - b - c, and b - d: keeping root, c, d re-parents both to the root
    sk = Skeleton(np.arange(15.0).reshape(5, 3), [-1, 0, 1, 2, 2], ["r", "a", "b", "c", "d"])
    short, owner = keep_joints(sk, [True, False, False, True, True])
    assert short.parents.tolist() == [-1, 0, 0]
    assert short.names == ("r", "c", "d")
    assert owner.tolist() == [0, 0, 0, 1, 2]
    assert np.array_equal(short.joints, sk.joints[[0, 3, 4]])
    with pytest.raises(SkeletonError, match="root must be kept"):
        keep_joints(sk, [False, True, True, True, True])
    with pytest.raises(SkeletonError, match="one flag per joint"):
        keep_joints(sk, [True, True])


def test_coarse_thins_axial_chains_and_keeps_the_limbs():
    names = ["hips", "spine_1", "spine_2", "spine_3", "head", "leg_1", "leg_2", "leg_3", "foot"]
    parents = [-1, 0, 1, 2, 3, 0, 5, 6, 7]
    sk = Skeleton(np.random.default_rng(0).normal(size=(9, 3)), parents, names)
    keep = coarse_mask(sk)
    # the spine run (spine_1..3) keeps its last and every second above it; the leg is whole
    assert keep.tolist() == [True, True, False, True, True, True, True, True, True]


@pytest.mark.parametrize("family", ["biped", "quadruped", "snake", "octopus"])
def test_a_character_at_each_density_shares_one_dense_surface(family):
    chars = {d: character_at_density(family, 7, d) for d in DENSITIES}
    dense = make_character(family, 7, detail="dense")
    base = make_character(family, 7)
    for density, ch in chars.items():
        assert np.array_equal(ch.mesh.vertices, dense.mesh.vertices), density
        assert np.allclose(ch.weights.sum(axis=1), 1.0)
        assert set(ch.skeleton.names) <= set(dense.skeleton.names)
    standard = chars["standard"].skeleton
    assert standard.names == base.skeleton.names == joint_names(family, 7)
    extra = set(chars["digits"].skeleton.names) - set(standard.names)
    assert all(n.startswith(DIGIT_PREFIXES) for n in extra)
    assert chars["coarse"].skeleton.n_joints <= standard.n_joints
    if family in ("biped", "quadruped"):  # hands and feet get their digits
        assert len(extra) >= 24
    if family in ("snake", "octopus"):  # a body or tentacles of many joints get thinned
        assert chars["coarse"].skeleton.n_joints < 0.7 * standard.n_joints


def test_density_sets_are_cached_with_their_densities_and_join_plain_ones(cache):
    plain = cached_character_set(2, 0, pool=256, progress=False)
    dense = cached_character_set(3, 12_000, pool=256, progress=False, densities=True)
    assert plain.densities is None and dense.densities.tolist() == [0, 1, 2]  # seed % 3
    again = cached_character_set(3, 12_000, pool=256, progress=False, densities=True)
    assert np.array_equal(again.densities, dense.densities)
    assert len(list(cache.glob("zoo_densities_12000_3_*_d*.npz"))) == 1
    joined = CharacterSet.concatenate([plain, dense])
    assert joined.densities.tolist() == [STANDARD_DENSITY] * 2 + [0, 1, 2]
    family, seed = joined.families[4], int(joined.seeds[4])
    assert (
        joined.skeleton(4).n_joints
        == character_at_density(family, seed, "digits").skeleton.n_joints
    )
    tok = make_tokenizer("autoconnect")
    batch = make_batch(
        joined, [0, 2, 4], 64, tok, PRESETS["tiny"].augment, np.random.default_rng(0)
    )
    assert batch["density"].tolist() == [STANDARD_DENSITY, 0, 2]


def _tiny(**changes) -> RigFormer:
    torch.manual_seed(0)
    return RigFormer(PRESETS["tiny"].replace(**changes)).eval()


def test_the_density_condition_starts_silent_and_then_steers_the_model(tmp_path):
    plain = _tiny()
    save_checkpoint(plain, tmp_path / "plain")
    conditioned = _tiny(n_densities=3, max_len=plain.config.max_len + 16)
    missing = warm_start(conditioned, tmp_path / "plain")
    assert missing == ["density_emb.weight"]
    # the longer position table starts with the checkpoint's rows
    rows = plain.config.max_len
    assert torch.equal(conditioned.pos_emb.weight[:rows], plain.pos_emb.weight)
    points = torch.randn(3, plain.config.n_points, 6)
    tokens = torch.tensor([[130, 5, 6, 7, 129]] * 3)
    levels = torch.zeros_like(tokens)
    density = torch.tensor([0, 1, 2])
    with torch.no_grad():
        before = conditioned(points, tokens, levels, density)
        assert torch.allclose(before, plain(points, tokens, levels), atol=1e-5)
        torch.nn.init.normal_(conditioned.density_emb.weight, std=1.0)
        after = conditioned(points, tokens, levels, density)
        standard = conditioned(points, tokens, levels)  # no density: the standard one
    assert not torch.allclose(after[0], after[2], atol=1e-3)
    assert torch.allclose(standard[1], after[1], atol=1e-5)
    with pytest.raises(ValueError, match=r"one index in \[0, 2\]"):
        conditioned(points, tokens, levels, torch.tensor([0, 1, 3]))


def test_a_model_without_the_condition_refuses_another_density_in_one_line():
    model = _tiny()
    pts = np.random.default_rng(0).normal(size=(model.config.n_points, 6)).astype(np.float32)
    assert predict_skeletons(model, pts, 1, SamplingOptions(max_length=12))  # standard: fine
    for refuse in (
        lambda: predict_skeletons(model, pts, 1, SamplingOptions(density="coarse")),
        lambda: sequence_log_likelihoods(model, pts, [[130, 5, 6, 7, 129]], density="digits"),
    ):
        with pytest.raises(ValueError, match="needs a RigFormer trained with a density condition"):
            refuse()
    with pytest.raises(ValueError, match="the densities are coarse, standard, digits"):
        SamplingOptions(density="fingers")


def test_training_on_several_densities_needs_the_condition_then_evaluates_each(
    cache, tmp_path, capsys
):
    from autoconnect_lite.cli import main

    common = ["--preset", "tiny", "--steps", "2", "--train-count", "2", "--val-count", "1"]
    common += ["--val-decode", "0", "--no-progress", "--threads", "1", "--density-count", "3"]
    assert main(["train-rig", "--out", str(tmp_path / "plain"), *common]) != 0
    assert "the model needs a density condition (n_densities = 3)" in capsys.readouterr().err
    out = tmp_path / "dense"
    assert main(["train-rig", "--out", str(out), *common, "--set", "n_densities=3"]) == 0
    config = json.loads((out / "config.json").read_text())
    assert config["config"]["n_densities"] == 3 and config["meta"]["data"]["density_count"] == 3
    for density in DENSITIES:
        path = tmp_path / f"{density}.json"
        argv = ["evaluate-rig", "--checkpoint", str(out), "--count", "2", "--no-progress"]
        argv += ["--refine", "none", "--density", density, "--json", str(path), "--rows"]
        assert main(argv) == 0
        written = json.loads(path.read_text())
        summary, rows = written["mean"], Report.from_rows_json(path).rows
        assert written["density"] == density and summary["joint_ratio"] > 0
        # every row names its character and its joints at the density asked for
        family, seed = rows[1].id.split("/")
        target = character_at_density(family, int(seed), density).skeleton.n_joints
        assert len(rows) == 2 and rows[1].values["true_joints"] == target


def test_the_shipped_density_checkpoint_is_rigs_default_warm_started_with_the_condition():
    from pathlib import Path

    from autoconnect_lite.model import ancestry, read_config, weights_digest
    from autoconnect_lite.paths import checkpoint_dir
    from autoconnect_lite.pretrain.training_data import checkpoint_training_data
    from autoconnect_lite.rigging.pipeline import DEFAULT_RIGFORMER, DENSITY_RIGFORMER

    folder = checkpoint_dir(DENSITY_RIGFORMER)
    config, meta = read_config(folder)
    first, first_meta = read_config(folder / "stage1")  # the first stage's record
    base_dir = checkpoint_dir(DEFAULT_RIGFORMER)
    base, _ = read_config(base_dir)
    # two stages: rig's default -> the first stage (its run folder) -> this one
    assert first_meta["init"] == f"data_samples/checkpoints/{DEFAULT_RIGFORMER}"
    stage1_run = Path(meta["init"])
    assert stage1_run.name == "stage1"
    # its lineage, by weights: the first stage, then rig's default
    assert ancestry(folder)[1:] == ancestry(folder / "stage1") == [weights_digest(base_dir)]
    plain = checkpoint_training_data(base_dir)
    readme = (folder / "README.md").read_text()
    for stage, stage_folder in ((config, folder), (first, folder / "stage1")):
        assert stage.n_densities == len(DENSITIES)
        # the same network as rig's default but for the condition and a longer position table
        assert (
            stage.replace(
                n_densities=0,
                max_len=base.max_len,
                max_steps=base.max_steps,
                warmup_steps=base.warmup_steps,
                lr=base.lr,
                min_lr=base.min_lr,
            )
            == base
        )
        data = checkpoint_training_data(stage_folder)
        assert data.density_count > 0 and data.train_count <= plain.train_count
        assert data.replace(density_count=0, train_count=plain.train_count) == plain
        # the recipe the README gives is the one the config records
        for flag in (
            f"--steps {stage.max_steps}",
            f"--density-count {data.density_count}",
            f"--train-count {data.train_count}",
            f"--set max_len={stage.max_len}",
            f"--lr {stage.lr:g}",
        ):
            assert flag in readme, flag
    assert f"--init data_samples/checkpoints/{DEFAULT_RIGFORMER} " in readme
    assert f"--init {meta['init']} " in readme
    # each density file scores the density it names, against the characters at it
    for density in DENSITIES:
        written = json.loads((folder / f"density_val128_{density}.json").read_text())
        assert written["density"] == density and written["dense_surfaces"] == 1
        assert len(written["rows"]) == 128
        rows = Report.from_rows_json(folder / f"density_val128_{density}.json").rows
        family, seed = rows[0].id.split("/")
        assert int(seed) == 900_000
        want = character_at_density(family, int(seed), density).skeleton.n_joints
        assert rows[0].values["true_joints"] == want


def test_rig_asked_for_a_coarse_snake_loads_the_density_checkpoint_and_thins_it():
    from autoconnect_lite.rigging import rig_mesh
    from autoconnect_lite.rigging.pipeline import (
        DEFAULT_RIGFORMER,
        DENSITY_RIGFORMER,
        default_rigformer,
    )

    assert default_rigformer("standard") == DEFAULT_RIGFORMER  # better there than the density model
    assert default_rigformer("coarse") == default_rigformer("digits") == DENSITY_RIGFORMER
    snake = make_character("snake", 1_000_004)  # a test character
    standard = rig_mesh(snake.mesh, progress=False)
    coarse = rig_mesh(snake.mesh, progress=False, density="coarse")
    assert coarse.normalized.skeleton.n_joints < standard.normalized.skeleton.n_joints
    with pytest.raises(ValueError, match="the densities are coarse, standard, digits"):
        rig_mesh(snake.mesh, progress=False, density="fingers")
