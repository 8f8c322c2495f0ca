"""The learned joint refinement: what it reads, how it is trained, saved and applied."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from autoconnect_lite import Skeleton
from autoconnect_lite.paths import CHECKPOINTS
from autoconnect_lite.pretrain.joint_refiner import (
    DEFAULT_REFINER,
    REFINER_KIND,
    JointRefiner,
    RefinerConfig,
    RefinerExamples,
    RefinerTraining,
    joint_neighbourhoods,
    load_refiner,
    mirrored,
    refiner_for,
    save_refiner,
    shipped_refiners,
    train_refiner,
)
from autoconnect_lite.pretrain.refine import REFINEMENTS, refine_skeleton
from autoconnect_lite.pretrain.sample import shape_points


def _chain() -> Skeleton:
    return Skeleton([[0.0, 0.0, 0.0], [0.0, 0.2, 0.0], [0.1, 0.4, 0.0]], [-1, 0, 1])


def _cloud(n=256, seed=0) -> np.ndarray:
    mesh = trimesh.creation.box(extents=(0.3, 0.8, 0.2))
    return shape_points(mesh, n, seed)


def test_the_features_of_a_chain():
    sk = _chain()
    features, local = joint_neighbourhoods(sk, _cloud(), neighbours=16)
    assert features.shape == (3, 13) and local.shape == (3, 16, 6)
    np.testing.assert_allclose(features[:, :3], sk.joints)
    np.testing.assert_allclose(features[0, 3:6], 0.0)  # the root has no parent
    np.testing.assert_allclose(features[2, 3:6], [-0.1, -0.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(features[0, 9:12], [0.0, 0.2, 0.0], atol=1e-6)  # to its child
    assert features[:, 12].tolist() == [1.0, 1.0, 0.0]
    # the local points are the nearest ones, relative to the joint, nearest within reach
    dist = np.linalg.norm(local[..., :3], axis=-1)
    cloud = _cloud()
    for j in range(3):
        all_dist = np.linalg.norm(cloud[:, :3] - sk.joints[j], axis=1)
        np.testing.assert_allclose(np.sort(dist[j]), np.sort(all_dist)[:16], atol=1e-6)


def test_bad_points_are_refused():
    with pytest.raises(ValueError, match=r"points must be \(N, 6\)"):
        joint_neighbourhoods(_chain(), np.zeros((100, 3)), 16)
    with pytest.raises(ValueError, match="cannot give 64 neighbours"):
        joint_neighbourhoods(_chain(), _cloud(32), 64)


def test_mirroring_the_examples_is_mirroring_the_character():
    sk, cloud = _chain(), _cloud()
    flip = np.array([-1.0, 1.0, 1.0])
    mirrored_sk = sk.with_joints(sk.joints * flip)
    mirrored_cloud = cloud * np.concatenate([flip, flip]).astype(np.float32)
    f, loc = joint_neighbourhoods(sk, cloud, 16)
    target = torch.randn(3, 3)
    mf, mloc, mt = mirrored(
        torch.from_numpy(f), torch.from_numpy(loc), target, torch.ones(3, dtype=torch.bool)
    )
    f2, loc2 = joint_neighbourhoods(mirrored_sk, mirrored_cloud, 16)
    np.testing.assert_allclose(mf.numpy(), f2, atol=1e-6)
    np.testing.assert_allclose(np.sort(mloc.numpy(), axis=1), np.sort(loc2, axis=1), atol=1e-6)
    np.testing.assert_allclose(mt[:, 0].numpy(), -target[:, 0].numpy())
    # and the originals are left alone
    np.testing.assert_allclose(f, joint_neighbourhoods(sk, cloud, 16)[0])


def _shifted_examples(n=400, seed=0) -> RefinerExamples:
    """Joints pushed off the middle of a box along x: the offset back is readable from the
    points around them (the box's walls are nearer on one side)."""
    rng = np.random.default_rng(seed)
    cloud = _cloud(512)
    preds, truths, clouds = [], [], []
    for _ in range(n):
        gt = _chain()
        shift = np.zeros((3, 3))
        shift[:, 0] = rng.uniform(-0.08, 0.08, 3)
        preds.append(gt.with_joints(gt.joints + shift))
        truths.append(gt)
        clouds.append(cloud)
    return RefinerExamples.from_predictions(preds, truths, clouds, neighbours=16)


def test_training_learns_an_offset_the_points_show():
    examples = _shifted_examples()
    assert examples.features.shape == (1200, 13)
    np.testing.assert_allclose(examples.targets[:, 1:], 0.0, atol=1e-6)
    config = RefinerConfig(width=16, neighbours=16)
    model, log = train_refiner(examples, config, RefinerTraining(steps=300, batch=128), False)
    assert log["joints"] == 1200 and log["final_loss"] < log["losses"][0]
    test = _shifted_examples(50, seed=1)
    with torch.no_grad():
        pred = model(torch.from_numpy(test.features), torch.from_numpy(test.local)).numpy() / 10
    before = np.abs(test.targets).mean()
    after = np.abs(test.targets - pred).mean()
    assert after < 0.6 * before, (before, after)  # a refiner that learned nothing: 1.0


def test_a_saved_refiner_loads_and_gives_the_same_offsets(tmp_path):
    torch.manual_seed(0)
    model = JointRefiner(RefinerConfig(width=8, neighbours=16, rigformer="abc"))
    save_refiner(model, tmp_path / "r")
    again = load_refiner(tmp_path / "r")
    assert again.config == model.config
    np.testing.assert_allclose(again.offsets(_chain(), _cloud()), model.offsets(_chain(), _cloud()))
    with pytest.raises(ValueError, match="joint refiner"):
        load_refiner(CHECKPOINTS / "skinning")


def test_learned_refinement_is_the_centring_plus_the_offsets():
    assert "learned" in REFINEMENTS
    mesh = trimesh.creation.box(extents=(0.3, 0.8, 0.2))
    sk = _chain().with_joints(_chain().joints * 0.5)
    points = _cloud(256)
    zero = JointRefiner(RefinerConfig(width=8, neighbours=16))
    torch.nn.init.zeros_(zero.head[-1].weight)
    torch.nn.init.zeros_(zero.head[-1].bias)
    centred = refine_skeleton(sk, mesh, "center")
    learned = refine_skeleton(sk, mesh, "learned", points, zero)
    np.testing.assert_allclose(learned.joints, centred.joints, atol=1e-9)
    with pytest.raises(ValueError, match="pass points"):
        refine_skeleton(sk, mesh, "learned")


def test_the_shipped_refiner_belongs_to_the_shipped_rigformer():
    from autoconnect_lite.model import weights_digest

    refiner = load_refiner(DEFAULT_REFINER)
    assert refiner.config.rigformer == weights_digest(CHECKPOINTS / "rigformer"), (
        "the refiner corrects one RigFormer's errors: retrain it (autoconnect-lite "
        "train-refiner, data_samples/checkpoints/joint_refiner/README.md) with the RigFormer"
    )


def test_each_model_is_refined_by_the_refiner_trained_on_its_errors():
    from autoconnect_lite.model import (
        RigFormer,
        ancestry,
        dpo_reference,
        load_checkpoint,
        read_config,
        weights_digest,
    )
    from autoconnect_lite.paths import REPO_ROOT
    from autoconnect_lite.runs import read_checkpoint_config

    refiners = shipped_refiners()
    assert DEFAULT_REFINER in refiners.values()
    for digest, folder in refiners.items():
        # each names the shipped RigFormer it was trained on, whose weights it still matches
        _, meta = read_checkpoint_config(folder, REFINER_KIND, "joint refiner")
        model = load_checkpoint(REPO_ROOT / meta["rigformer"])
        assert weights_digest(model.source) == digest, (
            f"retrain {folder.name} on {meta['rigformer']}"
        )
        assert refiner_for(model).config.rigformer == digest
    # a DPO checkpoint is refined by the refiner of the checkpoint it was post-trained from,
    # and a warm-started one (the density model) by its nearest refined ancestor's
    dpo = load_checkpoint(CHECKPOINTS / "rigformer_dpo")
    assert refiner_for(dpo).config.rigformer == weights_digest(dpo_reference(dpo.source))
    from autoconnect_lite.rigging.pipeline import DEFAULT_RIGFORMER, DENSITY_RIGFORMER

    density = load_checkpoint(CHECKPOINTS / DENSITY_RIGFORMER)
    default = weights_digest(CHECKPOINTS / DEFAULT_RIGFORMER)
    assert default in ancestry(density.source) and weights_digest(density.source) not in refiners
    assert refiner_for(density).config.rigformer == default
    config, _ = read_config(CHECKPOINTS / "rigformer")
    in_memory = RigFormer(config)  # trained in memory, as in lesson 02: no refiner of its own
    assert in_memory.source is None
    assert refiner_for(in_memory).config == load_refiner(DEFAULT_REFINER).config
