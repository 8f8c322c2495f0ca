"""``autoconnect-lite bench training``: seconds and FLOPs per pre-training step, per width.

For each width in ``--widths`` (a preset with ``d_model`` set to it and as many heads as
keep the preset's head size), a short :func:`~autoconnect_lite.pretrain.train.train` run of
``--warmup + --steps`` optimizer steps, logged every step; a step's seconds are the mean over
the timed steps (the log's clock, rounded to 0.1 s, read after the warm-up steps and at the
end). The floating-point operations of one step (forward and backward, counted by
``torch.utils.flop_counter``) are counted on one batch of the first training characters, the
same for every width. Lesson 02's appendix (``notebooks/appendix_pretraining.ipynb`` §3)
compares widths at equal compute with these figures:
the shipped ``scaling/step_times.json`` is this benchmark's ``--json`` output.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

HELP = "seconds and FLOPs per pre-training step for RigFormer widths"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="course", help="RigFormerConfig preset")
    parser.add_argument(
        "--widths", default="64,128,256", help="comma-separated d_model values (default 64,128,256)"
    )
    parser.add_argument("--batch-size", type=int, default=16, help="batch of one step")
    parser.add_argument("--steps", type=int, default=20, help="timed steps per width")
    parser.add_argument("--warmup", type=int, default=5, help="untimed steps first")
    parser.add_argument(
        "--characters", type=int, help="training characters (default: the preset's, as in a run)"
    )
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--json", help="also write the figures to this JSON file")


def flops_batch(config, data, batch_size: int) -> dict:
    """A training batch of the first ``batch_size`` characters of ``data`` (a
    :class:`~autoconnect_lite.pretrain.training_data.TrainingData`) for ``config`` (the
    same for every width: the data and the tokenizer do not depend on it)."""
    import numpy as np

    from ..pretrain.data import cached_character_set, make_batch
    from ..tokenizer import make_tokenizer

    characters = cached_character_set(
        data.train_count, data.train_seed_start, progress=False, shape=data.zoo_shape
    )
    tokenizer = make_tokenizer(config.tokenizer, config.bits)
    rng = np.random.default_rng(0)
    return make_batch(
        characters,
        range(batch_size),
        config.n_points,
        tokenizer,
        config.augment,
        rng,
        config.max_len,
    )


def step_flops(model, batch: dict) -> int:
    """Floating-point operations of one training step's forward and backward pass of
    ``model`` on ``batch`` (:func:`flops_batch`)."""
    from torch.utils.flop_counter import FlopCounterMode

    from ..model import next_token_loss

    counter = FlopCounterMode(display=False)
    with counter:
        logits = model(batch["points"], batch["tokens"], batch["level_ids"])
        next_token_loss(logits, batch["tokens"], batch["attention_mask"]).backward()
    return int(counter.get_total_flops())


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import torch

    from ..model import RigFormer, RigFormerConfig
    from ..pretrain.train import TrainOptions, train
    from ..pretrain.training_data import TrainingData
    from ..runs import RUN_LOG

    widths = [int(w) for w in args.widths.split(",") if w.strip()]
    if not widths or min(widths) < 1:
        raise ValueError(f"--widths must list positive integers, got {args.widths!r}")
    preset = RigFormerConfig.preset(args.preset)
    data = TrainingData.preset(args.preset)
    characters = args.characters or data.train_count
    if args.steps < 2 or args.warmup < 0 or characters < args.batch_size:
        raise ValueError("need --steps >= 2, --warmup >= 0 and --characters >= --batch-size")
    torch.set_num_threads(args.threads)
    data = data.replace(train_count=characters, val_count=1)
    batch = flops_batch(preset, data, args.batch_size)
    rows = []
    for width in widths:
        config = RigFormerConfig.preset(
            args.preset,
            d_model=width,
            n_heads=max(1, width // preset.head_dim),
            batch_size=args.batch_size,
            max_steps=args.warmup + args.steps,
            warmup_steps=0,
        )
        with tempfile.TemporaryDirectory() as folder:
            options = TrainOptions(
                out=folder,
                log_every=1,
                val_every=0,
                save_every=0,
                val_decode=1,
                progress=False,
                data=data,
            )
            train(config, options)
            log = [json.loads(line) for line in (Path(folder) / RUN_LOG).open()]
        # seconds[k]: the clock after step k (step 0: the start)
        seconds = np.array([0.0] + [r["seconds"] for r in log if r["kind"] == "train"])
        per_step = float(seconds[-1] - seconds[args.warmup]) / args.steps
        torch.manual_seed(0)
        model = RigFormer(config)
        row = {
            "d_model": width,
            "n_layers": config.n_layers,
            "n_heads": config.n_heads,
            "parameters": model.n_parameters(),
            "seconds_per_step": round(per_step, 4),
            "gflops_per_step": round(step_flops(model, batch) / 1e9, 3),
        }
        rows.append(row)
        print(
            f"width {width:>4} x {config.n_layers} layers ({row['parameters']:>10,} parameters): "
            f"{per_step:.3f} s/step, {row['gflops_per_step']:.1f} GFLOP/step "
            f"(batch {args.batch_size}, {args.threads} thread(s), mean of {args.steps} steps)"
        )
    if args.json:
        figures = {
            "preset": args.preset,
            "batch_size": args.batch_size,
            "threads": args.threads,
            "steps": args.steps,
            "warmup": args.warmup,
            "characters": characters,
            "widths": rows,
        }
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0
