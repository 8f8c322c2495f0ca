"""RigFormer pre-training: next-token prediction on augmented zoo characters (§3.1).

:func:`train` runs the whole recipe of a :class:`~autoconnect_lite.model.RigFormerConfig`:
AdamW with decoupled weight decay on matrices and embeddings, linear warm-up then cosine
decay, gradient-norm clipping, a tqdm bar, a JSONL log (one object per line: ``train`` rows
with loss, learning rate, gradient norm, throughput; ``val`` rows with the validation loss
and the metrics of greedy constrained decoding on held-out seeds), checkpoints
(``model.safetensors`` + ``config.json``) and a resume point beside them (the same weights
and ``optimizer.pt`` in ``resume/step-N/``, committed by ``train_state.json``; a run killed
while saving keeps the previous one whole, :func:`~autoconnect_lite.runs.save_resume_point`), length-grouped batches (:func:`~autoconnect_lite.pretrain.data.length_grouped_indices`,
so little compute goes to padding), and fixed seeds: the batch of step ``s`` on process ``r`` is drawn from
``numpy.random.default_rng((seed, r, s))``, so a resumed run continues exactly where it
stopped.

Launched by ``torchrun --nproc_per_node K -m autoconnect_lite train-rig ...`` it trains with
DistributedDataParallel: gloo on CPU, NCCL on GPUs (process ``r`` on GPU ``LOCAL_RANK``);
each process takes ``batch_size / K`` examples per step, process 0 validates, logs and saves.
On CUDA the forward pass runs under bf16 autocast; on the CPU in fp32, which measured faster
there (:mod:`autoconnect_lite.runs.devices`).

Explained in lesson 02.
"""

from __future__ import annotations

import datetime
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch.nn.parallel import DistributedDataParallel
from tqdm.auto import tqdm

from ..model import (
    Augmentation,
    RigFormer,
    RigFormerConfig,
    load_checkpoint,
    next_token_loss,
    save_checkpoint,
)
from ..model.checkpoint import lineage_from, warm_start
from ..runs import (
    CHECKPOINT_WEIGHTS,
    RUN_LOG,
    RUN_SUMMARY,
    JsonlLog,
    drop_resume_point,
    load_resume_point,
    parameter_groups,
    save_resume_point,
    warmup_cosine,
    write_json,
)
from ..runs.devices import autocast, distributed_backend, resolve_device
from ..tokenizer import Tokenizer, make_tokenizer
from .data import (
    CharacterSet,
    cached_character_set,
    joint_counts,
    length_grouped_indices,
    make_batch,
    zoo_fingerprint,
)
from .occupancy import load_shape_encoder
from .sample import SamplingOptions, evaluate_predictions, predict_skeletons
from .training_data import PRESETS as DATA_PRESETS
from .training_data import TrainingData

STATE = "train_state.json"
OPTIMIZER = "optimizer.pt"


def learning_rate(step: int, config: RigFormerConfig) -> float:
    """The pre-training schedule of a config: :func:`warmup_cosine` from ``lr`` to ``min_lr``
    over ``warmup_steps`` and ``max_steps``."""
    return warmup_cosine(step, config.lr, config.min_lr, config.warmup_steps, config.max_steps)


def make_optimizer(model: torch.nn.Module, config: RigFormerConfig) -> torch.optim.AdamW:
    """AdamW over :func:`parameter_groups` with the config's lr, betas and weight decay."""
    return torch.optim.AdamW(
        parameter_groups(model, config.weight_decay), lr=config.lr, betas=config.betas
    )


@dataclass
class TrainOptions:
    """How to run :func:`train` (the recipe itself is the config).

    Attributes
    ----------
    out : path-like
        Checkpoint and log folder.
    seed : int
        Seed of the initialization and of the batches.
    resume : bool
        Continue from ``out``'s saved state when there is one.
    log_every, val_every, save_every : int
        Steps between train log rows, validations and checkpoints (0 = only at the end).
    val_decode : int
        Validation characters decoded greedily for the metrics (the loss uses all).
    time_limit_min : float or None
        Stop (and save) after this many minutes of this launch even before ``max_steps``
        (a resumed run gets the minutes again: each launch of a long run is one session).
    progress : bool
        tqdm bar on process 0.
    init : path-like or None
        A checkpoint to start from (warm start, :func:`~autoconnect_lite.model.checkpoint.warm_start`):
        its weights, the config's own schedule from step 0; the model's parts the checkpoint
        lacks (local shape tokens) keep their initialization. Ignored when resuming.
    shape_encoder : path-like or None
        A shape pre-training checkpoint (``train-shape``,
        :func:`~autoconnect_lite.pretrain.occupancy.load_shape_encoder`): the point encoder
        starts from it, the rest of the model from its initialization. Not with ``init``;
        ignored when resuming.
    keep_optimizer : bool
        Keep the resume point (``resume/`` and ``train_state.json``) after a completed run
        (it is always kept when a run stops early, so it can be resumed).
    device : str
        ``auto``, ``cpu``, ``cuda``, ``cuda:N`` or ``mps``; under torchrun on GPUs each
        process takes the GPU of its ``LOCAL_RANK``.
    data : TrainingData or None
        The zoo characters trained and validated on; None: those of the preset the config
        is named after (:meth:`TrainingData.preset`), the default data for any other name.
        Saved in every checkpoint's ``meta["data"]``.
    """

    out: str | Path
    seed: int = 0
    resume: bool = False
    log_every: int = 10
    val_every: int = 250
    save_every: int = 250
    val_decode: int = 16
    time_limit_min: float | None = None
    progress: bool = True
    init: str | Path | None = None
    shape_encoder: str | Path | None = None
    keep_optimizer: bool = False
    device: str = "cpu"
    data: TrainingData | None = None

    def starting_points(self) -> dict[str, str | None]:
        """``init`` and ``shape_encoder`` as the run's meta and summary record them."""
        return {
            name: None if value is None else str(value)
            for name, value in (("init", self.init), ("shape_encoder", self.shape_encoder))
        }

    def training_data(self, config: RigFormerConfig) -> TrainingData:
        """:attr:`data`, or the data of ``config``'s preset when it is None."""
        if self.data is not None:
            return self.data
        return TrainingData.preset(config.name) if config.name in DATA_PRESETS else TrainingData()


#: How long the other processes wait for process 0 to build a character cache (20,000 zoo
#: characters take about 15 CPU minutes; gloo's default 30-minute timeout was once too short
#: on a busy 2-core machine).
CACHE_WAIT = datetime.timedelta(hours=4)


def _distributed(device: torch.device) -> tuple[int, int, torch.device]:
    """(rank, world size, this process's device); initializes the process group when
    launched by torchrun: NCCL on GPUs, each process on the GPU of its ``LOCAL_RANK``."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world == 1:
        return 0, 1, device
    if device.type == "cuda":
        device = resolve_device(f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}")
        torch.cuda.set_device(device)
    if not dist.is_initialized():
        dist.init_process_group(distributed_backend(device), timeout=CACHE_WAIT)
    return dist.get_rank(), dist.get_world_size(), device


def _barrier(world: int) -> None:
    if world > 1:
        dist.barrier()


def _broadcast_text(text: str, world: int, device: torch.device, size: int = 64) -> str:
    """Process 0's ``text`` (ASCII, at most ``size`` characters) on every process."""
    if world == 1:
        return text
    buf = torch.zeros(size, dtype=torch.uint8)
    raw = text.encode("ascii")[:size]
    buf[: len(raw)] = torch.tensor(list(raw), dtype=torch.uint8)
    buf = buf.to(device)  # NCCL broadcasts GPU tensors
    dist.broadcast(buf, src=0)
    buf = buf.cpu()
    return bytes(buf[buf > 0].tolist()).decode("ascii")


@torch.no_grad()
def validation_loss(
    model: RigFormer, data, tokenizer, batch_size: int = 16, seed: int = 0
) -> float:
    """Mean next-token loss over a character set, without augmentation (token-weighted)."""
    was = model.training
    model.eval()
    device = next(model.parameters()).device
    rng = np.random.default_rng(seed)
    total, count = 0.0, 0
    for start in range(0, len(data), batch_size):
        idx = range(start, min(start + batch_size, len(data)))
        b = make_batch(
            data, idx, model.config.n_points, tokenizer, Augmentation(), rng, model.config.max_len
        )
        b = {k: v.to(device) for k, v in b.items()}
        with autocast(device):
            logits = model(b["points"], b["tokens"], b["level_ids"]).float()
        n = int(b["attention_mask"][:, 1:].sum())
        total += float(next_token_loss(logits, b["tokens"], b["attention_mask"])) * n
        count += n
    model.train(was)
    return total / max(count, 1)


@dataclass
class _Run:
    """One pre-training run in progress: what :func:`_set_up` builds and every step uses."""

    config: RigFormerConfig
    options: TrainOptions
    data: TrainingData
    rank: int
    world: int
    out: Path
    tokenizer: Tokenizer
    train_set: CharacterSet
    val_set: CharacterSet
    model: RigFormer
    device: torch.device
    net: torch.nn.Module
    optimizer: torch.optim.AdamW
    log: JsonlLog | None  # process 0 only
    step: int
    t_start: float  # the clock of the whole run: now minus the training time before a resume
    lengths: np.ndarray  # (C,) joints of every training character, for length grouping
    lineage: list[str]  # meta["lineage"]: the weights digests of init and its ancestry
    last_loss: float = float("nan")
    t_launch: float = field(default_factory=time.perf_counter)  # when this launch began

    @property
    def seconds(self) -> float:
        """Training time so far (including the time before a resume), rounded to 0.1 s."""
        return round(time.perf_counter() - self.t_start, 1)


def _set_up(config: RigFormerConfig, options: TrainOptions) -> _Run:
    """Processes, tokenizer, cached character sets, model and optimizer (resumed when asked),
    and, on process 0, the output folder and its log."""
    rank, world, device = _distributed(resolve_device(options.device))
    if config.batch_size % world:
        raise ValueError(f"batch_size {config.batch_size} is not divisible by {world} processes")
    if options.init is not None and options.shape_encoder is not None:
        raise ValueError("start from a checkpoint (init) or from a shape encoder, not both")
    out = Path(options.out)
    torch.manual_seed(options.seed)
    tokenizer = make_tokenizer(config.tokenizer, config.bits)
    if tokenizer.vocab_size != config.vocab_size:
        raise ValueError(
            f"config vocab_size {config.vocab_size} does not match the {config.tokenizer!r} "
            f"tokenizer's {tokenizer.vocab_size}"
        )

    data = options.training_data(config)
    # rank 0 builds the caches, named by the zoo code's fingerprint; the others read them
    fingerprint = _broadcast_text(zoo_fingerprint() if rank == 0 else "", world, device)

    def character_sets(build: bool):
        return [
            cached_character_set(
                count,
                start,
                fingerprint=fingerprint,
                build=build,
                progress=options.progress and build,
                shape=data.zoo_shape,
                families=data.training_families,
            )
            for count, start in (
                (data.train_count, data.train_seed_start),
                (data.val_count, data.val_seed_start),
            )
        ]

    def density_set(build: bool):
        return cached_character_set(
            data.density_count,
            data.density_seed_start,
            fingerprint=fingerprint,
            build=build,
            progress=options.progress and build,
            shape="mixed",
            families=data.training_families,
            densities=True,
        )

    if data.density_count and not config.n_densities:
        raise ValueError(
            f"the training data holds {data.density_count} characters at several joint "
            "densities; the model needs a density condition (n_densities = 3)"
        )
    if rank == 0:
        train_set, val_set = character_sets(build=True)
    _barrier(world)
    if rank != 0:
        train_set, val_set = character_sets(build=False)
    if data.density_count:
        if rank == 0:
            train_set = CharacterSet.concatenate([train_set, density_set(build=True)])
        _barrier(world)
        if rank != 0:
            train_set = CharacterSet.concatenate([train_set, density_set(build=False)])

    model = RigFormer(config).to(device)
    optimizer = make_optimizer(model, config)
    step, elapsed = 0, 0.0
    point = load_resume_point(out, STATE) if options.resume else None
    if point is None and options.init is not None:
        warm_start(model, options.init)
    if point is None and options.shape_encoder is not None:
        load_shape_encoder(model, options.shape_encoder)
    if point is not None:
        state, files = point
        model.load_state_dict(load_checkpoint(files, device=device).state_dict())
        optimizer.load_state_dict(
            torch.load(files / OPTIMIZER, weights_only=True, map_location=device)
        )
        step, elapsed = int(state["step"]), float(state["train_seconds"])
    model.train()
    if world > 1:
        ids = [device.index] if device.type == "cuda" else None
        net: torch.nn.Module = DistributedDataParallel(model, device_ids=ids)
    else:
        net = model
    log = None
    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        # a resumed log drops the rows an interrupted run wrote after its last checkpoint
        log = JsonlLog(out / RUN_LOG, resume_step=step if options.resume else None)
    return _Run(
        config,
        options,
        data,
        rank,
        world,
        out,
        tokenizer,
        train_set,
        val_set,
        model,
        device,
        net,
        optimizer,
        log,
        step,
        time.perf_counter() - elapsed,
        joint_counts(train_set),
        [] if options.init is None else lineage_from(options.init),
    )


def _train_step(run: _Run) -> dict:
    """One optimizer step on this process's share of the batch; returns its ``train`` row."""
    config = run.config
    lr = learning_rate(run.step, config)
    for group in run.optimizer.param_groups:
        group["lr"] = lr
    rng = np.random.default_rng((run.options.seed, run.rank, run.step))
    idx = length_grouped_indices(run.lengths, config.batch_size // run.world, rng)
    t0 = time.perf_counter()
    batch = make_batch(
        run.train_set, idx, config.n_points, run.tokenizer, config.augment, rng, config.max_len
    )
    batch = {k: v.to(run.device, non_blocking=True) for k, v in batch.items()}
    with autocast(run.device):
        density = batch["density"] if config.n_densities else None
        logits = run.net(batch["points"], batch["tokens"], batch["level_ids"], density)
    loss = next_token_loss(logits.float(), batch["tokens"], batch["attention_mask"])
    run.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    grad_norm = float(
        torch.nn.utils.clip_grad_norm_(
            run.model.parameters(), config.grad_clip if config.grad_clip > 0 else float("inf")
        )
    )
    run.optimizer.step()
    run.step += 1
    run.last_loss = float(loss.detach())
    if not math.isfinite(run.last_loss):
        raise FloatingPointError(f"training loss became {run.last_loss} at step {run.step}")
    dt = time.perf_counter() - t0
    return {
        "kind": "train",
        "step": run.step,
        "loss": round(run.last_loss, 5),
        "lr": lr,
        "grad_norm": round(grad_norm, 4),
        "tokens_per_s": round(int(batch["attention_mask"].sum()) * run.world / dt, 1),
        "seconds": run.seconds,
    }


def _validate(run: _Run) -> dict:
    """The ``val`` row: loss on every validation character, metrics on the first few."""
    model, val_set = run.model, run.val_set
    row = {
        "kind": "val",
        "step": run.step,
        "val_loss": round(validation_loss(model, val_set, run.tokenizer), 5),
    }
    n = min(run.options.val_decode, len(val_set))
    if n:
        rng = np.random.default_rng(0)
        points = [val_set.point_cloud(i, model.config.n_points, rng) for i in range(n)]
        opts = SamplingOptions(constrained=model.config.has_grammar)
        preds = predict_skeletons(model, np.stack(points), 1, opts)
        means = evaluate_predictions(preds, [val_set.skeleton(i) for i in range(n)])
        row.update({f"val_{k}": None if math.isnan(v) else round(v, 5) for k, v in means.items()})
    row["seconds"] = run.seconds
    return row


def _save(run: _Run) -> None:
    """The checkpoint (``model.safetensors`` + ``config.json``) and the resume point (the
    same weights and ``optimizer.pt``, committed together by ``train_state.json``)."""
    meta = {
        "step": run.step,
        "train_seconds": run.seconds,
        "world_size": run.world,
        "seed": run.options.seed,
        **run.options.starting_points(),
        "lineage": run.lineage,
        "data": run.data.to_dict(),
    }

    def write(folder: Path) -> None:
        save_checkpoint(run.model, folder, meta)
        torch.save(run.optimizer.state_dict(), folder / OPTIMIZER)

    save_resume_point(run.out, STATE, meta, write)
    save_checkpoint(run.model, run.out, meta)


def _out_of_time(run: _Run) -> bool:
    """Whether the time limit has passed; every process gets the same answer."""
    limit = run.options.time_limit_min
    too_long = limit is not None and time.perf_counter() - run.t_launch > 60 * limit
    if run.world > 1:  # every process stops at the same step
        flag = torch.tensor([int(too_long)], device=run.device)  # NCCL reduces on the GPU
        dist.all_reduce(flag)
        too_long = bool(flag.item())
    return too_long


def _finish(run: _Run, last_val: dict | None, stopped_early: bool) -> dict:
    """Final validation and save, ``summary.json``; process 0 returns the summary."""
    summary = {}
    if run.rank == 0:
        log = run.log
        assert log is not None  # process 0 keeps the log
        if last_val is None or last_val["step"] != run.step:
            last_val = _validate(run)
            log.write(last_val)
        _save(run)
        completed = run.step >= run.config.max_steps
        if completed and not run.options.keep_optimizer:  # nothing left to resume
            drop_resume_point(run.out, STATE)
        config = run.config
        summary = {
            "preset": config.name,
            "tokenizer": config.tokenizer,
            "steps": run.step,
            "max_steps": config.max_steps,
            "completed": completed,
            "stopped_early": stopped_early,
            "train_seconds": run.seconds,
            "world_size": run.world,
            "batch_size": config.batch_size,
            "parameters": run.model.n_parameters(),
            "train_characters": len(run.train_set),
            "zoo_shape": run.data.zoo_shape,
            **run.options.starting_points(),
            "final_train_loss": round(run.last_loss, 5),
            "val": last_val,
            "weights": CHECKPOINT_WEIGHTS,
        }
        write_json(run.out / RUN_SUMMARY, summary)
        log.close()
    _barrier(run.world)
    if run.world > 1:
        dist.destroy_process_group()
    return summary


def train(config: RigFormerConfig, options: TrainOptions) -> dict:
    """Pre-train a RigFormer; returns the run summary (also written to ``summary.json``).

    The run is four parts: :func:`_set_up`, then :func:`_train_step` until ``max_steps``
    (logging, validating with :func:`_validate` and saving as ``options`` says, stopping
    early at the time limit), then :func:`_finish`.

    Parameters
    ----------
    config : RigFormerConfig
        Architecture and recipe (``max_steps``, ``batch_size``, ``lr`` ...).
    options : TrainOptions

    Returns
    -------
    dict
        ``steps``, ``completed`` (reached ``max_steps``), ``train_seconds``,
        ``final_train_loss`` and the last validation row (``val``), among others; empty on
        processes other than 0.
    """
    run = _set_up(config, options)
    bar = tqdm(
        total=config.max_steps,
        initial=run.step,
        desc="train-rig",
        disable=not (options.progress and run.rank == 0),
    )
    last_val, stopped_early = None, False
    while run.step < config.max_steps:
        row = _train_step(run)
        bar.update(1)
        bar.set_postfix(loss=f"{run.last_loss:.3f}", lr=f"{row['lr']:.2e}")
        if run.rank == 0:
            log = run.log
            assert log is not None  # process 0 keeps the log
            if run.step % options.log_every == 0 or run.step == 1:
                log.write(row)
            if options.val_every and run.step % options.val_every == 0:
                last_val = _validate(run)
                log.write(last_val)
            if options.save_every and run.step % options.save_every == 0:
                _save(run)
        if _out_of_time(run) and run.step < config.max_steps:
            stopped_early = True
            break
    bar.close()
    return _finish(run, last_val, stopped_early)
