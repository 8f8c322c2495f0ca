"""``autoconnect-lite train-rig``: pre-train a RigFormer on zoo characters.

The shipped checkpoint was made by (two processes; the run stopped at its time limit and was
finished by the same command with ``--resume``)::

    OMP_NUM_THREADS=1 torchrun --standalone --nproc_per_node 2 -m autoconnect_lite train-rig \\
        --preset course --out data_samples/checkpoints/rigformer --threads 1 --steps 8000 \\
        --train-count 12000 --shape mixed --time-limit 115

and its predecessor ``rigformer_5400`` by the same two processes with the preset's own schedule
and data (no ``--steps``, ``--train-count`` or ``--shape``: 5,400 steps over 2,000 base-shape
characters) and ``--out data_samples/checkpoints/rigformer_5400``.

On the varied zoo (stylized proportions, surfaces of separate pieces), add
``--shape varied`` (the training data's ``zoo_shape``; its character caches are files of their
own).

Multi-process (DDP, gloo on CPU / NCCL on GPUs)::

    torchrun --nproc_per_node 2 -m autoconnect_lite train-rig --preset course --out runs/x
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from ..tokenizer import TOKENIZERS
from ..zoo.generate import FAMILIES
from ..zoo.splits import VAL_SEED_START
from . import add_device_argument

HELP = "pre-train a RigFormer (next-token prediction on augmented zoo characters)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="course", help="tiny | course | paper (default course)")
    parser.add_argument("--out", required=True, help="checkpoint and log folder")
    parser.add_argument(
        "--tokenizer",
        choices=tuple(TOKENIZERS),
        help="token scheme (default: the preset's, autoconnect)",
    )
    parser.add_argument("--steps", type=int, help="optimizer steps (default: the preset's)")
    parser.add_argument("--warmup-steps", type=int, help="linear warm-up steps")
    parser.add_argument("--batch-size", type=int, help="global batch size")
    parser.add_argument("--lr", type=float, help="peak learning rate")
    parser.add_argument("--max-len", type=int, help="longest token sequence (position table)")
    parser.add_argument("--train-count", type=int, help="training characters (seeds from 0)")
    parser.add_argument(
        "--val-count", type=int, help=f"validation characters (seeds from {VAL_SEED_START:,})"
    )
    parser.add_argument(
        "--hold-out",
        choices=FAMILIES,
        help="train and validate without this zoo family (test it with evaluate-rig --families)",
    )
    parser.add_argument(
        "--density-count",
        type=int,
        help="dense zoo characters added at the three joint densities in turn (coarse, "
        "standard, digits; needs --set n_densities=3)",
    )
    from ..pretrain.training_data import TRAINING_SHAPES
    from ..zoo.knobs import add_shape_argument

    add_shape_argument(parser, default=None, choices=TRAINING_SHAPES)
    parser.add_argument("--no-augment", action="store_true", help="switch every augmentation off")
    parser.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="any other RigFormerConfig or TrainingData field, e.g. --set n_latents=128 "
        "(repeatable; the value is read as JSON, else as text)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--resume", action="store_true", help="continue the run saved in --out")
    parser.add_argument(
        "--init",
        metavar="CHECKPOINT",
        help="start from this checkpoint's weights (a warm start; its architecture, plus the "
        "--set fields that add parts, such as local_tokens=128)",
    )
    parser.add_argument(
        "--shape-encoder",
        metavar="CHECKPOINT",
        help="start the point encoder from a shape pre-training checkpoint (train-shape), "
        "the rest of the model from its initialization; not with --init",
    )
    parser.add_argument("--log-every", type=int, default=10)
    parser.add_argument("--val-every", type=int, default=250)
    parser.add_argument("--save-every", type=int, default=250)
    parser.add_argument(
        "--val-decode",
        type=int,
        default=16,
        help="validation characters decoded for metrics at each validation",
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        help="stop and save after this many minutes of this launch (a resumed run gets them again)",
    )
    parser.add_argument("--threads", type=int, help="torch CPU threads per process")
    parser.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    add_device_argument(parser)


def parse_settings(settings: list[str]) -> dict:
    """``["n_latents=128", "dropout=0.1"]`` -> ``{"n_latents": 128, "dropout": 0.1}``.

    Values are parsed as JSON (numbers, lists, objects), anything else is kept as text. Field
    names are checked against :class:`~autoconnect_lite.model.RigFormerConfig` and
    :class:`~autoconnect_lite.pretrain.training_data.TrainingData`.
    """
    import dataclasses

    from ..model import RigFormerConfig
    from ..model.config import LEGACY_DATA_KEYS

    known = {f.name for f in dataclasses.fields(RigFormerConfig)} | LEGACY_DATA_KEYS
    out = {}
    for item in settings:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"--set needs FIELD=VALUE, got {item!r}")
        if name not in known:
            raise ValueError(
                f"--set {name}: not a RigFormerConfig field (fields: {', '.join(sorted(known))})"
            )
        try:
            out[name] = json.loads(text)
        except json.JSONDecodeError:
            out[name] = text
    return out


def run(args: argparse.Namespace) -> int:
    from ..model import Augmentation, RigFormerConfig
    from ..model.checkpoint import read_config
    from ..model.config import LEGACY_DATA_KEYS
    from ..pretrain.train import STATE, TrainOptions, train
    from ..pretrain.training_data import PRESETS as DATA_PRESETS
    from ..pretrain.training_data import TrainingData, checkpoint_training_data
    from ..runs.devices import resolve_device

    device = resolve_device(args.device)  # a device that is not there stops here
    if args.threads:
        torch.set_num_threads(args.threads)
    overrides = {
        "tokenizer": args.tokenizer,
        "max_steps": args.steps,
        "warmup_steps": args.warmup_steps,
        "batch_size": args.batch_size,
        "lr": args.lr,
        "max_len": args.max_len,
    }
    data_overrides = {
        "train_count": args.train_count,
        "val_count": args.val_count,
        "zoo_shape": args.shape,
        "held_out_family": args.hold_out,
        "density_count": args.density_count,
    }
    overrides = {k: v for k, v in overrides.items() if v is not None}
    data_overrides = {k: v for k, v in data_overrides.items() if v is not None}
    for name, value in parse_settings(args.settings).items():
        (data_overrides if name in LEGACY_DATA_KEYS else overrides)[name] = value
    if args.no_augment:
        overrides["augment"] = Augmentation()
    if args.tokenizer:
        from ..tokenizer import make_tokenizer

        overrides["vocab_size"] = make_tokenizer(args.tokenizer).vocab_size
    if args.resume and (Path(args.out) / STATE).is_file():
        config, _ = read_config(args.out)
        data = checkpoint_training_data(args.out)
        if overrides:
            config = config.replace(**overrides)
    elif args.init:
        config, _ = read_config(args.init)
        data = checkpoint_training_data(args.init)
        config = config.replace(**overrides)
    else:
        config = RigFormerConfig.preset(args.preset, **overrides)
        data = DATA_PRESETS.get(args.preset, TrainingData())
    data = data.replace(**data_overrides)
    options = TrainOptions(
        out=args.out,
        seed=args.seed,
        resume=args.resume,
        log_every=args.log_every,
        val_every=args.val_every,
        save_every=args.save_every,
        val_decode=args.val_decode,
        time_limit_min=args.time_limit,
        progress=not args.no_progress,
        device=str(device),
        init=args.init,
        shape_encoder=args.shape_encoder,
        data=data,
    )
    summary = train(config, options)
    if summary:
        print(json.dumps(summary, indent=2))
    return 0
