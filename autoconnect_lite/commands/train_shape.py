"""``autoconnect-lite train-shape``: pre-train RigFormer's point encoder on occupancy (inside or
outside the mesh) of zoo characters, and write its checkpoint for ``train-rig --shape-encoder``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HELP = "pre-train RigFormer's shape encoder on occupancy (for train-rig --shape-encoder)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..pretrain.occupancy import ShapePretrainConfig

    d = ShapePretrainConfig()
    parser.add_argument("--out", type=Path, required=True, help="checkpoint folder to write")
    parser.add_argument(
        "--preset", default=d.preset, help=f"the RigFormer preset's encoder (default {d.preset})"
    )
    parser.add_argument(
        "--train-count",
        type=int,
        default=d.train_count,
        help=f"zoo training characters, half base shape, half varied (default {d.train_count})",
    )
    parser.add_argument("--val-count", type=int, default=d.val_count)
    parser.add_argument("--steps", type=int, default=d.steps)
    parser.add_argument("--batch-size", type=int, default=d.batch_size)
    parser.add_argument("--queries", type=int, default=d.queries, help="queries per character")
    parser.add_argument("--lr", type=float, default=d.lr)
    parser.add_argument(
        "--solid-pieces",
        action="store_true",
        help="label a mesh of several pieces by the union of its closed pieces, as rig and "
        "outside_rate read it (the shipped shape_encoder was labelled without)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads")
    parser.add_argument(
        "--time-limit", type=float, default=None, help="stop and save after this many minutes"
    )
    parser.add_argument("--val-every", type=int, default=500)
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    import torch

    from ..pretrain.occupancy import ShapePretrainConfig, train_shape_encoder

    torch.set_num_threads(max(1, args.threads))
    config = ShapePretrainConfig(
        preset=args.preset,
        train_count=args.train_count,
        val_count=args.val_count,
        steps=args.steps,
        batch_size=args.batch_size,
        queries=args.queries,
        lr=args.lr,
        solid_pieces=args.solid_pieces,
    )
    summary = train_shape_encoder(
        config,
        args.out,
        seed=args.seed,
        time_limit_min=args.time_limit,
        progress=not args.no_progress,
        val_every=args.val_every,
    )
    print(json.dumps(summary, indent=2))
    print(f"wrote {args.out}")
    return 0
