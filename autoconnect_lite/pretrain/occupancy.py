"""Shape pre-training: RigFormer's point encoder learns where the inside of a mesh is.

The paper conditions RigFormer on a Michelangelo encoder pre-trained, before any rigging, to
reconstruct a shape's occupancy from surface points with normals. This module is the course's
version of that step: the very :class:`~autoconnect_lite.model.encoder.PointEncoder` RigFormer
uses (the same config, so its weights drop into a RigFormer unchanged), followed by a small
occupancy head. Each query point ``q`` attends to the encoder's latents and the head says
whether ``q`` is inside the mesh:

    p(inside | q, P, N) = sigmoid(f(q, E(P, N)))

trained with binary cross-entropy on queries of zoo characters: half near the surface (surface
samples moved by isotropic Gaussian noise, where inside and outside are hard to tell apart),
half uniform in the box around the normalized frame. A query's label is the mesh's own
inside test (:meth:`~autoconnect_lite.scoring.surface.SurfaceField.outside`, the one
``outside_rate`` uses).

``autoconnect-lite train-shape`` runs it and writes a checkpoint;
``train-rig --shape-encoder DIR`` starts a RigFormer's encoder from it (:func:`load_shape_encoder`)
before next-token training.

Explained in lesson 02.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F
from tqdm.auto import tqdm

from ..model.config import RigFormerConfig
from ..model.encoder import FourierFeatures, PointEncoder
from ..model.layers import MLP, CrossAttention
from ..model.rigformer import RigFormer
from ..runs import (
    JsonlLog,
    dataclass_from_dict,
    parameter_groups,
    read_checkpoint_config,
    read_checkpoint_weights,
    save_checkpoint_files,
    warmup_cosine,
    write_json,
)
from ..scoring.surface import SurfaceField, sample_surface
from ..zoo import VAL_SEED_START, character_specs, make_character
from .sample import shape_points

#: The ``kind`` of a shape pre-training checkpoint's ``config.json``.
KIND = "autoconnect-lite/shape-encoder"
#: The encoder's tensors in an occupancy checkpoint and in a RigFormer share this prefix.
ENCODER_PREFIX = "encoder."


@dataclass
class ShapePretrainConfig:
    """The recipe of a shape pre-training run.

    Attributes
    ----------
    preset : str
        The RigFormer preset whose encoder is trained (``course``, ``tiny``): its width,
        heads, latents, encoder layers and Fourier octaves, and its ``n_points``.
    train_count, val_count : int
        Zoo characters trained on (seeds from 0, the first half base shape and the rest
        ``varied``, as ``train-rig --shape mixed``) and held out (seeds from
        ``zoo.VAL_SEED_START``, the same mix).
    pool : int
        Surface samples and queries stored per character; each step draws the encoder's
        ``n_points`` and ``queries`` from them.
    queries : int
        Query points per character per step (and per validation character).
    near_fraction : float
        The share of queries near the surface; the rest are uniform in the box.
    near_sigma : float
        Standard deviation of the noise that moves surface samples off the surface
        (normalized units).
    box : float
        Half side of the cube the uniform queries fill (the normalized frame spans 0.5).
    solid_pieces : bool
        Label the queries of a mesh of several pieces by the union of its closed pieces
        (:class:`~autoconnect_lite.scoring.surface.SurfaceField`, ``solids=True``, as
        ``outside_rate`` and ``rig`` read meshes) instead of one vote over all its samples.
        It only changes ``varied`` characters (a base-shape character is one closed
        surface). ``False`` is how the shipped ``shape_encoder`` was labelled.
    batch_size, steps : int
    lr, min_lr : float
        Peak and final learning rate (linear warm-up, cosine decay).
    warmup_steps : int
    weight_decay : float
    """

    preset: str = "course"
    train_count: int = 2000
    val_count: int = 64
    pool: int = 4096
    queries: int = 1024
    near_fraction: float = 0.5
    near_sigma: float = 0.02
    box: float = 0.55
    solid_pieces: bool = False
    batch_size: int = 16
    steps: int = 3000
    lr: float = 5e-4
    min_lr: float = 5e-5
    warmup_steps: int = 100
    weight_decay: float = 0.01

    def __post_init__(self):
        for name in ("train_count", "val_count", "pool", "queries", "batch_size", "steps"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.queries > self.pool:
            raise ValueError(f"queries ({self.queries}) cannot exceed pool ({self.pool})")
        if not 0 <= self.near_fraction <= 1:
            raise ValueError(f"near_fraction must be in [0, 1], got {self.near_fraction}")
        if not (self.near_sigma > 0 and self.box > 0):
            raise ValueError("near_sigma and box must be > 0")

    def encoder_config(self) -> RigFormerConfig:
        """The RigFormer config of :attr:`preset` (the encoder's architecture)."""
        return RigFormerConfig.preset(self.preset)


class OccupancyNet(nn.Module):
    """A RigFormer point encoder and an occupancy head over its latents.

    Parameters
    ----------
    config : RigFormerConfig
        The encoder's architecture (``d_model``, ``n_heads``, ``n_latents``,
        ``encoder_layers``, ``n_freqs``, ``mlp_ratio``).
    """

    def __init__(self, config: RigFormerConfig):
        super().__init__()
        d = config.d_model
        self.encoder = PointEncoder(config)
        self.fourier = FourierFeatures(config.n_freqs)
        self.query_embed = nn.Linear(self.fourier.out_dim, d)
        self.ln_query = nn.LayerNorm(d)
        self.cross = CrossAttention(d, config.n_heads, 0.0)
        self.ln_mlp = nn.LayerNorm(d)
        self.mlp = MLP(d, config.mlp_ratio)
        self.ln_out = nn.LayerNorm(d)
        self.out = nn.Linear(d, 1)

    def forward(self, points: torch.Tensor, queries: torch.Tensor) -> torch.Tensor:
        """Occupancy logits.

        Parameters
        ----------
        points : (B, N, 6) float tensor
            Surface points with normals (normalized frame).
        queries : (B, Q, 3) float tensor

        Returns
        -------
        (B, Q) tensor: the logit of "inside" at each query.
        """
        latents = self.encoder(points)
        x = self.ln_query(self.query_embed(self.fourier(queries)))
        x = x + self.cross(x, self.cross.context_kv(latents))
        x = x + self.mlp(self.ln_mlp(x))
        return self.out(self.ln_out(x)).squeeze(-1)


@dataclass
class OccupancySet:
    """Characters' surface samples and labelled queries, as arrays.

    Attributes
    ----------
    points : (C, P, 6) float32 array
        ``pool`` surface samples with normals per character.
    queries : (C, P, 3) float32 array
        ``pool`` queries per character, the near ones first.
    inside : (C, P) bool array
        Whether each query is inside its mesh.
    near : int
        How many of each character's queries are near the surface.
    """

    points: np.ndarray
    queries: np.ndarray
    inside: np.ndarray
    near: int

    def __len__(self) -> int:
        return len(self.points)


def build_occupancy_set(
    count: int, seed_start: int, config: ShapePretrainConfig, progress: bool = True
) -> OccupancySet:
    """Zoo characters ``character_specs(count, seed_start)``, the first half base shape and
    the rest ``varied``, each with ``config.pool`` surface samples and labelled queries
    (seeded by the character's seed, so repeatable)."""
    pool = config.pool
    near = round(config.near_fraction * pool)
    points = np.zeros((count, pool, 6), np.float32)
    queries = np.zeros((count, pool, 3), np.float32)
    inside = np.zeros((count, pool), bool)
    for i, (family, seed) in enumerate(
        tqdm(character_specs(count, seed_start), desc="shape data", disable=not progress)
    ):
        shape = "base" if i < count // 2 else "varied"
        mesh = make_character(family, seed, shape=shape).mesh
        rng = np.random.default_rng(seed)
        p, n, _ = sample_surface(mesh, pool, rng)
        points[i] = np.concatenate([p, n], axis=1)
        q = np.concatenate(
            [
                p[:near] + rng.normal(scale=config.near_sigma, size=(near, 3)),
                rng.uniform(-config.box, config.box, size=(pool - near, 3)),
            ]
        )
        queries[i] = q
        field = SurfaceField.from_mesh(mesh, seed=seed, solids=config.solid_pieces)
        inside[i] = ~field.outside(q)
    return OccupancySet(points, queries, inside, near)


def _near_share(data: OccupancySet, queries: int) -> int:
    """How many of ``queries`` drawn queries are near ones (the pool's share)."""
    return round(queries * data.near / data.queries.shape[1])


def _draw(
    data: OccupancySet, index: np.ndarray, n_points: int, queries: int, rng: np.random.Generator
):
    """A batch: ``n_points`` of each character's samples and ``queries`` of its queries (the
    near share kept), as tensors."""
    near = _near_share(data, queries)
    pool = data.queries.shape[1]
    pts, qs, lab = [], [], []
    for c in index:
        pts.append(data.points[c, rng.choice(pool, n_points, replace=False)])
        pick = np.concatenate(
            [
                rng.choice(data.near, near, replace=False),
                data.near + rng.choice(pool - data.near, queries - near, replace=False),
            ]
        )
        qs.append(data.queries[c, pick])
        lab.append(data.inside[c, pick])
    return (
        torch.from_numpy(np.stack(pts)),
        torch.from_numpy(np.stack(qs)),
        torch.from_numpy(np.stack(lab)).float(),
    )


def occupancy_scores(model: OccupancyNet, data: OccupancySet, n_points: int, queries: int) -> dict:
    """Validation figures of an occupancy model on a set (fixed draws, seed 0).

    Returns
    -------
    dict
        ``loss`` (binary cross-entropy), ``accuracy`` (all queries), ``near_accuracy`` (the
        near ones) and ``iou`` (intersection over union of the predicted and true inside
        queries), means over the characters' queries.
    """
    rng = np.random.default_rng(0)
    was_training = model.training
    model.eval()
    losses, correct, near_correct, inter, union = [], [], [], 0.0, 0.0
    near = _near_share(data, queries)
    with torch.no_grad():
        for start in range(0, len(data), 16):
            index = np.arange(start, min(start + 16, len(data)))
            pts, qs, lab = _draw(data, index, n_points, queries, rng)
            logits = model(pts, qs)
            losses.append(float(F.binary_cross_entropy_with_logits(logits, lab)) * len(index))
            pred = logits > 0
            truth = lab > 0.5
            correct.append((pred == truth).float().mean(dim=1))
            near_correct.append((pred[:, :near] == truth[:, :near]).float().mean(dim=1))
            inter += float((pred & truth).sum())
            union += float((pred | truth).sum())
    model.train(was_training)
    return {
        "loss": sum(losses) / len(data),
        "accuracy": float(torch.cat(correct).mean()),
        "near_accuracy": float(torch.cat(near_correct).mean()),
        "iou": inter / max(union, 1.0),
    }


def occupancy_slice(
    model: OccupancyNet,
    mesh,
    n_points: int,
    axis: int = 1,
    at: float = 0.0,
    resolution: int = 96,
    half: float = 0.55,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted and true occupancy on a plane through a (normalized) mesh, for a picture.

    Parameters
    ----------
    model : OccupancyNet
    mesh : trimesh.Trimesh
        In the normalized frame.
    n_points : int
        Surface points the encoder reads (sampled with ``seed``).
    axis : int
        The axis the plane is perpendicular to (1: the plane ``y = at``, a front view).
    at : float
        Where the plane cuts that axis.
    resolution : int
        Grid cells per side.
    half : float
        Half side of the square grid, centred on the origin.
    seed : int

    Returns
    -------
    probability : (resolution, resolution) float array
        p(inside) at each cell; row ``i`` is the ``i``-th value of the higher remaining axis
        (z for ``axis`` 0 or 1), column ``j`` of the lower one.
    inside : (resolution, resolution) bool array
        The mesh's own inside test at the same cells.
    """
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis}")
    ticks = np.linspace(-half, half, resolution)
    rows, cols = np.meshgrid(ticks, ticks, indexing="ij")
    lower, higher = (a for a in range(3) if a != axis)
    grid = np.zeros((resolution * resolution, 3))
    grid[:, axis] = at
    grid[:, lower], grid[:, higher] = cols.ravel(), rows.ravel()
    points = torch.from_numpy(shape_points(mesh, n_points, seed))[None]
    with torch.no_grad():
        logits = model(points, torch.from_numpy(grid.astype(np.float32))[None])[0]
    probability = torch.sigmoid(logits).numpy().reshape(resolution, resolution)
    inside = ~SurfaceField.from_mesh(mesh, seed=seed).outside(grid)
    return probability, inside.reshape(resolution, resolution)


def save_shape_encoder(model: OccupancyNet, directory, config: ShapePretrainConfig, meta) -> Path:
    """Write an occupancy checkpoint (``model.safetensors`` + ``config.json``)."""
    return save_checkpoint_files(directory, model.state_dict(), KIND, asdict(config), meta)


def _recipe(directory) -> ShapePretrainConfig:
    """The recipe in a shape encoder checkpoint's ``config.json`` (its kind checked)."""
    raw, _ = read_checkpoint_config(directory, KIND, "shape encoder")
    return dataclass_from_dict(ShapePretrainConfig, raw, "ShapePretrainConfig")


def load_occupancy_net(directory, device="cpu") -> tuple[OccupancyNet, ShapePretrainConfig]:
    """An occupancy checkpoint written by :func:`save_shape_encoder`, and its recipe."""
    config = _recipe(directory)
    model = OccupancyNet(config.encoder_config())
    model.load_state_dict(read_checkpoint_weights(directory, device))
    return model.to(device).eval(), config


def load_shape_encoder(rigformer: RigFormer, directory) -> list[str]:
    """Copy a pre-trained encoder into a RigFormer (``rigformer.encoder``), in place.

    Parameters
    ----------
    rigformer : RigFormer
    directory : path-like
        A checkpoint of ``train-shape``.

    Returns
    -------
    list of str
        The RigFormer tensors that were set (every one of its encoder's).

    Raises
    ------
    ValueError
        When the checkpoint's encoder has another architecture than the RigFormer's (its
        preset named).
    """
    config = _recipe(directory)
    state = read_checkpoint_weights(directory, next(rigformer.parameters()).device)
    encoder = {
        k[len(ENCODER_PREFIX) :]: v for k, v in state.items() if k.startswith(ENCODER_PREFIX)
    }
    own = rigformer.encoder.state_dict()
    mismatched = sorted(k for k in own if k not in encoder or encoder[k].shape != own[k].shape)
    if mismatched or set(encoder) - set(own):
        raise ValueError(
            f"{directory}: the shape encoder (preset {config.preset!r}) does not fit this "
            f"RigFormer's encoder (first differing tensor: {(mismatched or sorted(encoder))[0]})"
        )
    rigformer.encoder.load_state_dict(encoder)
    return sorted(ENCODER_PREFIX + k for k in own)


def train_shape_encoder(
    config: ShapePretrainConfig,
    out,
    seed: int = 0,
    time_limit_min: float | None = None,
    progress: bool = True,
    log_every: int = 25,
    val_every: int = 500,
) -> dict:
    """Pre-train a point encoder on occupancy and write its checkpoint to ``out``.

    Parameters
    ----------
    config : ShapePretrainConfig
    out : path-like
        Checkpoint folder: ``model.safetensors``, ``config.json``, ``train_log.jsonl`` and
        ``summary.json``.
    seed : int
        Seed of the initialization and of the batches.
    time_limit_min : float, optional
        Stop (and save) after this many minutes of training even before ``config.steps``.
    progress : bool
    log_every, val_every : int
        Steps between log rows and validations.

    Returns
    -------
    dict
        The summary: steps, seconds, the final validation figures (those of the untrained
        encoder too, ``val_initial``).
    """
    out = Path(out)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    rig = config.encoder_config()
    t0 = time.perf_counter()
    train_set = build_occupancy_set(config.train_count, 0, config, progress)
    val_set = build_occupancy_set(config.val_count, VAL_SEED_START, config, progress)
    data_seconds = time.perf_counter() - t0
    model = OccupancyNet(rig)
    optimizer = torch.optim.AdamW(parameter_groups(model, config.weight_decay), lr=config.lr)
    out.mkdir(parents=True, exist_ok=True)
    log = JsonlLog(out / "train_log.jsonl")
    initial = occupancy_scores(model, val_set, rig.n_points, config.queries)
    log.write({"step": 0, **{f"val_{k}": v for k, v in initial.items()}})
    start = time.perf_counter()
    step, last, last_step = 0, initial, 0
    bar = tqdm(total=config.steps, desc="train-shape", disable=not progress)
    while step < config.steps:
        if time_limit_min is not None and time.perf_counter() - start > 60 * time_limit_min:
            break
        lr = warmup_cosine(step, config.lr, config.min_lr, config.warmup_steps, config.steps)
        for group in optimizer.param_groups:
            group["lr"] = lr
        index = rng.choice(len(train_set), config.batch_size, replace=False)
        pts, qs, lab = _draw(train_set, index, rig.n_points, config.queries, rng)
        loss = F.binary_cross_entropy_with_logits(model(pts, qs), lab)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimizer.step()
        step += 1
        bar.update(1)
        if step % log_every == 0:
            log.write({"step": step, "loss": loss.item(), "lr": lr})
        if step % val_every == 0 or step == config.steps:
            last, last_step = occupancy_scores(model, val_set, rig.n_points, config.queries), step
            log.write({"step": step, **{f"val_{k}": v for k, v in last.items()}})
            bar.set_postfix(iou=f"{last['iou']:.3f}")
    bar.close()
    seconds = time.perf_counter() - start
    if last_step != step:  # stopped by the time limit between validations
        last = occupancy_scores(model, val_set, rig.n_points, config.queries)
        log.write({"step": step, **{f"val_{k}": v for k, v in last.items()}})
    log.close()
    meta = {"step": step, "train_seconds": seconds, "data_seconds": data_seconds, "seed": seed}
    save_shape_encoder(model, out, config, meta)
    summary = {
        "preset": config.preset,
        "steps": step,
        "max_steps": config.steps,
        "completed": step >= config.steps,
        "train_seconds": seconds,
        "data_seconds": data_seconds,
        "train_characters": len(train_set),
        "val_characters": len(val_set),
        "encoder_parameters": sum(p.numel() for p in model.encoder.parameters()),
        "val_initial": initial,
        "val": last,
    }
    write_json(out / "summary.json", summary)
    return summary


__all__ = [
    "ENCODER_PREFIX",
    "KIND",
    "OccupancyNet",
    "OccupancySet",
    "ShapePretrainConfig",
    "build_occupancy_set",
    "load_occupancy_net",
    "load_shape_encoder",
    "occupancy_scores",
    "occupancy_slice",
    "save_shape_encoder",
    "train_shape_encoder",
]
