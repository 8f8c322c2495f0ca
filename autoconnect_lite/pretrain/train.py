"""RigFormer pre-training: next-token prediction on augmented zoo characters (§3.1).

:func:`train` runs the whole recipe of a :class:`~autoconnect_lite.model.RigFormerConfig`:
AdamW with decoupled weight decay on matrices and embeddings, linear warm-up then cosine
decay, gradient-norm clipping, a tqdm bar, a JSONL log (one object per line: ``train`` rows
with loss, learning rate, gradient norm, throughput; ``val`` rows with the validation loss
and the metrics of greedy constrained decoding on held-out seeds), checkpoints
(``model.safetensors`` + ``config.json``, and ``optimizer.pt`` + ``train_state.json`` to
resume), length-grouped batches (:func:`~autoconnect_lite.pretrain.data.length_grouped_indices`,
so little compute goes to padding), and fixed seeds: the batch of step ``s`` on process ``r`` is drawn from
``numpy.random.default_rng((seed, r, s))``, so a resumed run continues exactly where it
stopped.

Launched by ``torchrun --nproc_per_node K -m autoconnect_lite train-rig ...`` it trains with
DistributedDataParallel: gloo on CPU, NCCL on GPUs; each process takes ``batch_size / K``
examples per step, process 0 validates, logs and saves.

Explained in lesson 02.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from .data import (
    Augmentation,
    cached_character_set,
    joint_counts,
    length_grouped_indices,
    make_batch,
    zoo_fingerprint,
)
from ..model import RigFormer, RigFormerConfig, load_checkpoint, next_token_loss, save_checkpoint
from ..model.checkpoint import WEIGHTS
from ..tokenizer import make_tokenizer

LOG = "train_log.jsonl"
STATE = "train_state.json"
OPTIMIZER = "optimizer.pt"
SUMMARY = "summary.json"


def warmup_cosine(step: int, lr: float, min_lr: float, warmup: int, total: int) -> float:
    """Linear warm-up from 0 to ``lr`` over ``warmup`` steps, then cosine decay to ``min_lr``
    at step ``total`` (and ``min_lr`` after it)."""
    if step < warmup:
        return lr * (step + 1) / warmup
    span = max(total - warmup, 1)
    progress = min((step - warmup) / span, 1.0)
    return min_lr + 0.5 * (lr - min_lr) * (1 + math.cos(math.pi * progress))


def learning_rate(step: int, config: RigFormerConfig) -> float:
    """The pre-training schedule of a config: :func:`warmup_cosine` from ``lr`` to ``min_lr``
    over ``warmup_steps`` and ``max_steps``."""
    return warmup_cosine(step, config.lr, config.min_lr, config.warmup_steps, config.max_steps)


def parameter_groups(model: torch.nn.Module, weight_decay: float) -> list[dict]:
    """AdamW parameter groups: weight decay on tensors of 2 or more dimensions only (matrices
    and embeddings), none on biases and norms."""
    params = [p for p in model.parameters() if p.requires_grad]
    return [
        {"params": [p for p in params if p.dim() >= 2], "weight_decay": weight_decay},
        {"params": [p for p in params if p.dim() < 2], "weight_decay": 0.0},
    ]


def make_optimizer(model: torch.nn.Module, config: RigFormerConfig) -> torch.optim.AdamW:
    """AdamW over :func:`parameter_groups` with the config's lr, betas and weight decay."""
    return torch.optim.AdamW(parameter_groups(model, config.weight_decay), lr=config.lr,
                             betas=config.betas)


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
        Stop (and save) after this many minutes even before ``max_steps``.
    progress : bool
        tqdm bar on process 0.
    keep_optimizer : bool
        Keep ``optimizer.pt`` and ``train_state.json`` after a completed run (they are always
        kept when a run stops early, so it can be resumed).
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
    keep_optimizer: bool = False


def _distributed() -> tuple[int, int]:
    """(rank, world size); initializes the process group when launched by torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world == 1:
        return 0, 1
    import torch.distributed as dist

    if not dist.is_initialized():
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    return dist.get_rank(), dist.get_world_size()


def _barrier(world: int) -> None:
    if world > 1:
        import torch.distributed as dist

        dist.barrier()


def _broadcast_text(text: str, world: int, size: int = 64) -> str:
    """Process 0's ``text`` (ASCII, at most ``size`` characters) on every process."""
    if world == 1:
        return text
    import torch.distributed as dist

    buf = torch.zeros(size, dtype=torch.uint8)
    raw = text.encode("ascii")[:size]
    buf[: len(raw)] = torch.tensor(list(raw), dtype=torch.uint8)
    dist.broadcast(buf, src=0)
    return bytes(buf[buf > 0].tolist()).decode("ascii")


@torch.no_grad()
def validation_loss(model: RigFormer, data, tokenizer, batch_size: int = 16, seed: int = 0) -> float:
    """Mean next-token loss over a character set, without augmentation (token-weighted)."""
    was = model.training
    model.eval()
    rng = np.random.default_rng(seed)
    total, count = 0.0, 0
    for start in range(0, len(data), batch_size):
        idx = range(start, min(start + batch_size, len(data)))
        b = make_batch(data, idx, model.config.n_points, tokenizer, Augmentation(), rng,
                       model.config.max_len)
        logits = model(b["points"], b["tokens"], b["level_ids"])
        n = int(b["attention_mask"][:, 1:].sum())
        total += float(next_token_loss(logits, b["tokens"], b["attention_mask"])) * n
        count += n
    model.train(was)
    return total / max(count, 1)


def train(config: RigFormerConfig, options: TrainOptions) -> dict:
    """Pre-train a RigFormer; returns the run summary (also written to ``summary.json``).

    Parameters
    ----------
    config : RigFormerConfig
        Architecture and recipe (``max_steps``, ``batch_size``, ``lr`` ...).
    options : TrainOptions

    Returns
    -------
    dict
        ``steps``, ``completed`` (reached ``max_steps``), ``train_seconds``,
        ``final_train_loss`` and the last validation row (``val``), among others.
    """
    rank, world = _distributed()
    if config.batch_size % world:
        raise ValueError(f"batch_size {config.batch_size} is not divisible by {world} processes")
    out = Path(options.out)
    torch.manual_seed(options.seed)
    tokenizer = make_tokenizer(config.tokenizer, config.bits)
    if tokenizer.vocab_size != config.vocab_size:
        raise ValueError(
            f"config vocab_size {config.vocab_size} does not match the {config.tokenizer!r} "
            f"tokenizer's {tokenizer.vocab_size}"
        )
    aug = Augmentation(**config.augment)

    # rank 0 builds the caches, named by the zoo code's fingerprint; the others read them
    fingerprint = _broadcast_text(zoo_fingerprint() if rank == 0 else "", world)

    def character_sets(build: bool):
        return [
            cached_character_set(count, start, fingerprint=fingerprint, build=build,
                                 progress=options.progress and build)
            for count, start in ((config.train_count, config.train_seed_start),
                                 (config.val_count, config.val_seed_start))
        ]

    if rank == 0:
        train_set, val_set = character_sets(build=True)
    _barrier(world)
    if rank != 0:
        train_set, val_set = character_sets(build=False)

    model = RigFormer(config)
    optimizer = make_optimizer(model, config)
    step, elapsed = 0, 0.0
    if options.resume and (out / STATE).is_file():
        state = json.loads((out / STATE).read_text())
        model.load_state_dict(load_checkpoint(out).state_dict())
        optimizer.load_state_dict(torch.load(out / OPTIMIZER, weights_only=True))
        step, elapsed = int(state["step"]), float(state["train_seconds"])
    model.train()
    net = model
    if world > 1:
        from torch.nn.parallel import DistributedDataParallel

        net = DistributedDataParallel(model)

    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        if not options.resume or not (out / LOG).is_file():
            (out / LOG).write_text("")
        else:  # drop rows an interrupted run wrote after its last checkpoint
            rows = (out / LOG).read_text().splitlines()
            kept = [r for r in rows if r.strip() and json.loads(r)["step"] <= step]
            (out / LOG).write_text("".join(r + "\n" for r in kept))
    log = (out / LOG).open("a") if rank == 0 else None
    per_rank = config.batch_size // world
    lengths = joint_counts(train_set)
    bar = tqdm(total=config.max_steps, initial=step, desc="train-rig",
               disable=not (options.progress and rank == 0))
    last_loss, last_val = float("nan"), None
    t_start = time.perf_counter() - elapsed
    stopped_early = False

    def write(row: dict) -> None:
        log.write(json.dumps(row) + "\n")
        log.flush()

    def save() -> None:
        meta = {"step": step, "train_seconds": round(time.perf_counter() - t_start, 1),
                "world_size": world, "seed": options.seed}
        save_checkpoint(model, out, meta)
        torch.save(optimizer.state_dict(), out / OPTIMIZER)
        (out / STATE).write_text(json.dumps(meta) + "\n")

    while step < config.max_steps:
        lr = learning_rate(step, config)
        for group in optimizer.param_groups:
            group["lr"] = lr
        rng = np.random.default_rng((options.seed, rank, step))
        idx = length_grouped_indices(lengths, per_rank, rng)
        t0 = time.perf_counter()
        batch = make_batch(train_set, idx, config.n_points, tokenizer, aug, rng, config.max_len)
        logits = net(batch["points"], batch["tokens"], batch["level_ids"])
        loss = next_token_loss(logits, batch["tokens"], batch["attention_mask"])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = float(torch.nn.utils.clip_grad_norm_(
            model.parameters(), config.grad_clip if config.grad_clip > 0 else float("inf")))
        optimizer.step()
        step += 1
        last_loss = float(loss.detach())
        if not math.isfinite(last_loss):
            raise FloatingPointError(f"training loss became {last_loss} at step {step}")
        dt = time.perf_counter() - t0
        bar.update(1)
        bar.set_postfix(loss=f"{last_loss:.3f}", lr=f"{lr:.2e}")
        if rank == 0:
            if step % options.log_every == 0 or step == 1:
                write({"kind": "train", "step": step, "loss": round(last_loss, 5), "lr": lr,
                       "grad_norm": round(grad_norm, 4),
                       "tokens_per_s": round(int(batch["attention_mask"].sum()) * world / dt, 1),
                       "seconds": round(time.perf_counter() - t_start, 1)})
            if options.val_every and (step % options.val_every == 0):
                last_val = _validate(model, val_set, tokenizer, options, step, t_start)
                write(last_val)
            if options.save_every and step % options.save_every == 0:
                save()
        too_long = options.time_limit_min is not None and (
            time.perf_counter() - t_start > 60 * options.time_limit_min)
        if world > 1:  # every process stops at the same step
            import torch.distributed as dist

            flag = torch.tensor([int(too_long)])
            dist.all_reduce(flag)
            too_long = bool(flag.item())
        if too_long and step < config.max_steps:
            stopped_early = True
            break
    bar.close()
    summary = {}
    if rank == 0:
        if last_val is None or last_val["step"] != step:
            last_val = _validate(model, val_set, tokenizer, options, step, t_start)
            write(last_val)
        save()
        completed = step >= config.max_steps
        if completed and not options.keep_optimizer:  # nothing left to resume
            (out / OPTIMIZER).unlink(missing_ok=True)
            (out / STATE).unlink(missing_ok=True)
        summary = {
            "preset": config.name, "tokenizer": config.tokenizer, "steps": step,
            "max_steps": config.max_steps, "completed": completed, "stopped_early": stopped_early,
            "train_seconds": round(time.perf_counter() - t_start, 1), "world_size": world,
            "batch_size": config.batch_size, "parameters": model.n_parameters(),
            "train_characters": len(train_set), "final_train_loss": round(last_loss, 5),
            "val": last_val, "weights": WEIGHTS,
        }
        (out / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n")
        log.close()
    _barrier(world)
    if world > 1:
        import torch.distributed as dist

        dist.destroy_process_group()
    return summary


def _validate(model, val_set, tokenizer, options: TrainOptions, step: int, t_start: float) -> dict:
    """Validation row: loss on every validation character, metrics on the first few."""
    from .sample import SamplingOptions, evaluate_predictions, predict_skeletons

    row = {"kind": "val", "step": step,
           "val_loss": round(validation_loss(model, val_set, tokenizer), 5)}
    n = min(options.val_decode, len(val_set))
    if n:
        rng = np.random.default_rng(0)
        points = [val_set.point_cloud(i, model.config.n_points, rng) for i in range(n)]
        opts = SamplingOptions(constrained=model.config.has_grammar)
        preds = predict_skeletons(model, np.stack(points), 1, opts)
        means = evaluate_predictions(preds, [val_set.skeleton(i) for i in range(n)])
        row.update({f"val_{k}": None if math.isnan(v) else round(v, 5) for k, v in means.items()})
    row["seconds"] = round(time.perf_counter() - t_start, 1)
    return row
