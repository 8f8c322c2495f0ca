"""The learned refinement: a small network that reads the surface points around each joint
and moves the joint by an offset.

The centring (:mod:`.refine`) puts each joint on its limb's centre line and keeps where
along the limb the model put it; what is left of the model's error is mostly along the
bones, which geometry alone cannot decide. This network learns it from the RigFormer's own
mistakes: on training characters, each decoded and centred joint is paired with the nearest
true joint, and the network learns the offset from the one to the other,

    j' = j + f(local points around j, the joint's bones),

where the local points are the ``neighbours`` points of the shape condition (positions
relative to ``j`` and normals) nearest to it, read by a point network with a max pool
(PointNet), and the joint's own features are its position, the vector to its parent, its
bone direction, the sum of the vectors to its children and its number of children
(:func:`joint_neighbourhoods`). Training mirrors the characters left to right (zoo characters
and the DESIGN §1 frame put +X to one side). The snap follows, so a joint the offset pushed
out of the body comes back inside.

It corrects one RigFormer's errors, so it is trained on that checkpoint's predictions
(``autoconnect-lite train-refiner``); its config records which. Explained in lesson 02;
``--refine learned`` in ``rig``, ``evaluate-rig`` and ``compare-rigs``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import nn
from tqdm.auto import tqdm

from ..model.checkpoint import ancestry, weights_digest
from ..paths import CHECKPOINTS
from ..runs import (
    dataclass_from_dict,
    read_checkpoint_config,
    read_checkpoint_weights,
    save_checkpoint_files,
)
from ..scoring.surface import SurfaceField
from ..skeleton import Skeleton
from ..tokenizer import TokenizationError
from ..zoo import make_character
from .refine import bone_directions, place_joints

#: The ``kind`` in a joint refiner checkpoint's config.json.
REFINER_KIND = "autoconnect-lite/joint-refiner"
#: The refiner used for a RigFormer no shipped refiner was trained on (:func:`refiner_for`):
#: the one trained on the shipped ``rigformer``'s predictions (``rigformer_shape``'s is
#: ``joint_refiner_shape``).
DEFAULT_REFINER = CHECKPOINTS / "joint_refiner"
#: Per-joint features: position (3), to parent (3), bone direction (3), to children (3),
#: number of children (1).
N_JOINT_FEATURES = 13
#: Offsets are learned in units of 1 / OFFSET_SCALE of the character's size (so ~0.3 each).
OFFSET_SCALE = 10.0


@dataclass(frozen=True)
class RefinerConfig:
    """The network's shape.

    Attributes
    ----------
    width : int
        Width of the point network (its pooled feature is ``2 * width``).
    neighbours : int
        Surface points read around each joint.
    rigformer : str
        The weights digest of the RigFormer whose predictions it was trained on (a record,
        empty when unknown).
    """

    width: int = 64
    neighbours: int = 64
    rigformer: str = ""

    def __post_init__(self):
        if self.width < 1 or self.neighbours < 1:
            raise ValueError(
                f"width and neighbours must be >= 1, got {self.width} and {self.neighbours}"
            )

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> RefinerConfig:
        return dataclass_from_dict(cls, data, "RefinerConfig")


@dataclass(frozen=True)
class RefinerTraining:
    """How the refiner is trained (``train-refiner``).

    Attributes
    ----------
    steps, batch : int
        Optimizer steps and joints per step.
    lr, weight_decay : float
        AdamW, the learning rate on a cosine schedule to 0.
    max_target : float
        Joints farther than this from every true joint are left out (no counterpart to
        learn from: an extra joint the model wrote).
    seed : int
    """

    steps: int = 3000
    batch: int = 512
    lr: float = 1e-3
    weight_decay: float = 1e-4
    max_target: float = 0.1
    seed: int = 0

    def __post_init__(self):
        if self.steps < 1 or self.batch < 1:
            raise ValueError(f"steps and batch must be >= 1, got {self.steps} and {self.batch}")
        if not (self.lr > 0 and self.max_target > 0):
            raise ValueError(f"lr and max_target must be > 0, got {self.lr} and {self.max_target}")


def joint_neighbourhoods(
    skeleton: Skeleton, points: np.ndarray, neighbours: int
) -> tuple[np.ndarray, np.ndarray]:
    """What the refiner reads about each joint.

    Parameters
    ----------
    skeleton : Skeleton
        J joints, normalized frame.
    points : (N, 6) float array
        Surface points and normals (the RigFormer's shape condition), N >= ``neighbours``.
    neighbours : int

    Returns
    -------
    features : (J, 13) float32 array
        Position, vector to the parent (zero at the root), bone direction (from
        :func:`.refine.bone_directions`), sum of the vectors to the children, child count.
    local : (J, neighbours, 6) float32 array
        The nearest surface points, positions relative to the joint, and their normals.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 6:
        raise ValueError(f"points must be (N, 6) positions and normals, got {points.shape}")
    if len(points) < neighbours:
        raise ValueError(f"{len(points)} surface points cannot give {neighbours} neighbours")
    joints = skeleton.joints.astype(np.float64)
    parents = np.asarray(skeleton.parents)
    to_parent = np.where(parents[:, None] >= 0, joints[np.maximum(parents, 0)] - joints, 0.0)
    to_children = np.zeros_like(joints)
    has_parent = parents >= 0
    np.add.at(to_children, parents[has_parent], joints[has_parent] - joints[parents[has_parent]])
    n_children = np.bincount(parents[has_parent], minlength=len(joints)).astype(np.float64)
    features = np.concatenate(
        [joints, to_parent, bone_directions(skeleton), to_children, n_children[:, None]], axis=1
    )
    _, idx = cKDTree(points[:, :3]).query(joints, k=neighbours)
    local = points[idx.reshape(len(joints), neighbours)].copy()
    local[..., :3] -= joints[:, None, :]
    return features.astype(np.float32), local.astype(np.float32)


class JointRefiner(nn.Module):
    """Offsets of joints from the surface points around them (a PointNet per joint)."""

    def __init__(self, config: RefinerConfig = RefinerConfig()):
        super().__init__()
        self.config = config
        w = config.width
        self.point = nn.Sequential(nn.Linear(6 + 3, w), nn.ReLU(), nn.Linear(w, 2 * w), nn.ReLU())
        self.head = nn.Sequential(
            nn.Linear(2 * w + N_JOINT_FEATURES, 2 * w),
            nn.ReLU(),
            nn.Linear(2 * w, w),
            nn.ReLU(),
            nn.Linear(w, 3),
        )

    def forward(self, features: torch.Tensor, local: torch.Tensor) -> torch.Tensor:
        """(B, 13) features and (B, K, 6) local points -> (B, 3) offsets × OFFSET_SCALE.

        Each local point is read with its joint's bone direction, then max-pooled.
        """
        bone = features[:, None, 6:9].expand(-1, local.shape[1], -1)
        pooled = self.point(torch.cat([local, bone], dim=-1)).max(dim=1).values
        return self.head(torch.cat([pooled, features], dim=-1))

    @torch.no_grad()
    def offsets(self, skeleton: Skeleton, points: np.ndarray) -> np.ndarray:
        """(J, 3) float64 offsets, normalized units, for a skeleton on its shape's points."""
        features, local = joint_neighbourhoods(skeleton, points, self.config.neighbours)
        was_training = self.training
        self.eval()
        out = self(torch.from_numpy(features), torch.from_numpy(local))
        self.train(was_training)
        return out.double().numpy() / OFFSET_SCALE

    def refine(self, skeleton: Skeleton, points: np.ndarray) -> Skeleton:
        """The skeleton with every joint moved by its offset (tree and names kept)."""
        return skeleton.with_joints(skeleton.joints + self.offsets(skeleton, points))


@dataclass(frozen=True)
class RefinerExamples:
    """Training joints: what the refiner reads and where the nearest true joint is.

    Attributes
    ----------
    features : (M, 13) float32 array
    local : (M, K, 6) float32 array
    targets : (M, 3) float32 array
        Nearest true joint minus the joint, normalized units.
    """

    features: np.ndarray
    local: np.ndarray
    targets: np.ndarray

    @classmethod
    def from_predictions(
        cls, predictions, truths, points, neighbours: int = RefinerConfig.neighbours
    ) -> RefinerExamples:
        """Examples from refined predicted skeletons and their characters' true skeletons.

        Parameters
        ----------
        predictions : sequence of S Skeleton
            Predictions after the refinement the network will follow (the centring).
        truths : sequence of S Skeleton
        points : sequence of S (N, 6) arrays
            Each prediction's shape condition.
        neighbours : int
        """
        feats, locals_, targets = [], [], []
        for pred, gt, pts in zip(predictions, truths, points, strict=True):
            f, loc = joint_neighbourhoods(pred, pts, neighbours)
            _, nearest = cKDTree(gt.joints).query(pred.joints)
            feats.append(f)
            locals_.append(loc)
            targets.append((gt.joints[nearest] - pred.joints).astype(np.float32))
        if not feats:
            raise ValueError("no predictions to learn from")
        return cls(np.concatenate(feats), np.concatenate(locals_), np.concatenate(targets))


def examples_from_candidates(
    specs, points: np.ndarray, candidate_tokens: np.ndarray, tokenizer, progress: bool = True
) -> RefinerExamples:
    """Training examples from a RigFormer's candidates on zoo training characters.

    Each candidate that decodes is centred (``place_joints(..., "center")``, what the
    refiner follows) on its character's surface and paired with the character's true joints.

    Parameters
    ----------
    specs : sequence of S (family, seed)
        The zoo characters (:func:`~autoconnect_lite.zoo.make_character`).
    points : (S, N, 6) array
        Each character's shape condition (what the candidates were generated from).
    candidate_tokens : (S, C, L) int array
        Token sequences, right-padded with ``tokenizer.PAD``.
    tokenizer : Tokenizer
    progress : bool
    """
    preds, truths, clouds = [], [], []
    for (family, seed), pts, tokens in tqdm(
        list(zip(specs, points, candidate_tokens, strict=True)),
        desc="refiner examples",
        disable=not progress,
    ):
        character = make_character(family, int(seed))
        field = SurfaceField.from_mesh(character.mesh)
        for row in tokens:
            try:
                skeleton = tokenizer.decode([int(t) for t in row if t != tokenizer.PAD])
            except TokenizationError:
                continue
            preds.append(place_joints(skeleton, field, "center"))
            truths.append(character.skeleton)
            clouds.append(pts)
    return RefinerExamples.from_predictions(preds, truths, clouds)


def mirrored(
    features: torch.Tensor, local: torch.Tensor, targets: torch.Tensor, flip: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The examples with ``flip`` (B,) bool mirrored ``x -> -x`` (copies)."""
    features, local, targets = features.clone(), local.clone(), targets.clone()
    features[flip, 0:12:3] *= -1  # the x of position, to parent, bone, to children
    local[flip, :, 0] *= -1
    local[flip, :, 3] *= -1
    targets[flip, 0] *= -1
    return features, local, targets


def train_refiner(
    examples: RefinerExamples,
    config: RefinerConfig = RefinerConfig(),
    training: RefinerTraining = RefinerTraining(),
    progress: bool = True,
) -> tuple[JointRefiner, dict]:
    """Fit the refiner to the offsets of the examples (smooth L1, mirrored half the time).

    Returns
    -------
    model : JointRefiner
        In eval mode.
    log : dict
        ``joints`` (examples kept), ``mean_target``, ``steps``, ``seconds``, ``losses``
        (every 100 steps) and ``final_loss`` (mean of the last 10 % of steps).
    """
    if examples.local.shape[1] != config.neighbours:
        raise ValueError(
            f"examples read {examples.local.shape[1]} neighbours, the config {config.neighbours}"
        )
    torch.manual_seed(training.seed)
    keep = np.linalg.norm(examples.targets, axis=1) < training.max_target
    features = torch.from_numpy(examples.features[keep])
    local = torch.from_numpy(examples.local[keep])
    targets = torch.from_numpy(examples.targets[keep]) * OFFSET_SCALE
    model = JointRefiner(config)
    opt = torch.optim.AdamW(model.parameters(), training.lr, weight_decay=training.weight_decay)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(opt, training.steps)
    generator = torch.Generator().manual_seed(training.seed)
    losses, start = [], time.perf_counter()
    for _ in tqdm(range(training.steps), desc="train-refiner", disable=not progress):
        idx = torch.randint(0, len(features), (training.batch,), generator=generator)
        flip = torch.rand(training.batch, generator=generator) < 0.5
        f, loc, t = mirrored(features[idx], local[idx], targets[idx], flip)
        loss = nn.functional.smooth_l1_loss(model(f, loc), t, beta=0.1)
        opt.zero_grad()
        loss.backward()
        opt.step()
        schedule.step()
        losses.append(loss.item())
    tail = max(1, training.steps // 10)
    log = {
        "joints": int(keep.sum()),
        "mean_target": float(np.linalg.norm(examples.targets[keep], axis=1).mean()),
        "steps": training.steps,
        "seconds": round(time.perf_counter() - start, 1),
        "losses": losses[::100],
        "final_loss": float(np.mean(losses[-tail:])),
    }
    return model.eval(), log


def save_refiner(model: JointRefiner, directory, meta: dict | None = None) -> Path:
    """Write the refiner's ``model.safetensors`` and ``config.json`` into ``directory``."""
    return save_checkpoint_files(
        directory, model.state_dict(), REFINER_KIND, model.config.to_dict(), meta
    )


def load_refiner(directory=DEFAULT_REFINER) -> JointRefiner:
    """Read a refiner written by :func:`save_refiner` (no pickle), in eval mode.

    Raises
    ------
    FileNotFoundError
        When a file is missing.
    ValueError
        When the folder holds another kind of checkpoint or weights that do not fit.
    """
    directory = Path(directory)
    config, _ = read_checkpoint_config(directory, REFINER_KIND, "joint refiner")
    model = JointRefiner(RefinerConfig.from_dict(config))
    try:
        model.load_state_dict(read_checkpoint_weights(directory), strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise ValueError(
            f"{directory / 'model.safetensors'} does not match its config.json: {first}"
        ) from None
    return model.eval()


def shipped_refiner() -> JointRefiner:
    """The default shipped refiner (:data:`DEFAULT_REFINER`), loaded once."""
    return _loaded_refiner(DEFAULT_REFINER)


def shipped_refiners() -> dict[str, Path]:
    """The refiners shipped under ``data_samples/checkpoints``, by the weights digest of the
    RigFormer each was trained on (its config's ``rigformer``)."""
    found = {}
    for folder in sorted(CHECKPOINTS.iterdir()):
        try:
            config, _ = read_checkpoint_config(folder, REFINER_KIND, "joint refiner")
        except (FileNotFoundError, ValueError):  # another kind of checkpoint, or not one
            continue
        if config.get("rigformer"):
            found[config["rigformer"]] = folder
    return found


def refiner_for(model) -> JointRefiner:
    """The learned refiner for a RigFormer: the shipped one trained on this model's own
    errors (matched by the weights digest of :attr:`RigFormer.source`, the checkpoint it was
    loaded from), else the one of the nearest checkpoint it was trained on top of (its
    :func:`~autoconnect_lite.model.ancestry`: a DPO start or a warm start, which move the
    joints little); else the default :func:`shipped_refiner` (a model trained in memory, as
    in lesson 02, or one with no refined ancestor).

    ``rig``, ``evaluate-rig`` and ``compare-rigs`` refine each model's joints with its own.
    """
    if model.source is None:
        return shipped_refiner()
    refiners = shipped_refiners()
    for digest in (weights_digest(model.source), *ancestry(model.source)):
        if digest in refiners:
            return _loaded_refiner(refiners[digest])
    return shipped_refiner()


@lru_cache(maxsize=4)
def _loaded_refiner(folder: Path) -> JointRefiner:
    """A shipped refiner, loaded once per folder."""
    return load_refiner(folder)


__all__ = [
    "DEFAULT_REFINER",
    "JointRefiner",
    "RefinerConfig",
    "RefinerExamples",
    "RefinerTraining",
    "examples_from_candidates",
    "joint_neighbourhoods",
    "load_refiner",
    "mirrored",
    "refiner_for",
    "save_refiner",
    "shipped_refiner",
    "shipped_refiners",
    "train_refiner",
]
