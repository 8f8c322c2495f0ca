"""``autoconnect-lite evaluate-skin``: a skinning checkpoint's mean metrics on zoo characters."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from ..zoo.splits import TEST_SEED_START
from . import add_device_argument

HELP = "score a skinning checkpoint on zoo test characters (precision, recall, avg_l1, avg_dist)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--checkpoint",
        type=Path,
        default=None,
        help="checkpoint folder (default: data_samples/checkpoints/skinning)",
    )
    parser.add_argument(
        "--zoo-seed-start",
        type=int,
        default=TEST_SEED_START,
        help=f"first zoo seed (the test split starts at {TEST_SEED_START:,})",
    )
    parser.add_argument(
        "--count", type=int, default=32, help="characters, cycling over the families"
    )
    parser.add_argument("--json", type=Path, default=None, help="write the flat mean metrics here")
    parser.add_argument(
        "--rows",
        type=Path,
        default=None,
        help="also write every character's figures here (evaluate.Report rows JSON)",
    )
    parser.add_argument("--families", nargs="*", default=None, help="zoo families (all by default)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    from ..zoo.knobs import add_knob_arguments

    add_knob_arguments(parser)
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    import torch

    from ..devices import resolve_device
    from ..paths import CHECKPOINTS
    from ..skinning import load_checkpoint
    from ..skinning.evaluation import evaluate_zoo, reports

    device = resolve_device(args.device)
    torch.set_num_threads(max(1, args.threads))
    directory = args.checkpoint or CHECKPOINTS / "skinning"
    model = load_checkpoint(directory, device=device)
    summary, rows = evaluate_zoo(
        model,
        args.zoo_seed_start,
        args.count,
        args.families,
        pose=args.pose,
        detail=args.detail,
        shape=args.shape,
    )
    everything, near = reports(rows)
    print(everything.table())
    if len(near):
        print(near.table())
    if args.rows:
        args.rows.parent.mkdir(parents=True, exist_ok=True)
        everything.rows_to_json(args.rows)
    print(
        f"checkpoint {directory} ({model.config.selection} selection, "
        f"zoo pose {args.pose}, detail {args.detail}, shape {args.shape})"
    )
    clean = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in summary.items()}
    text = json.dumps(clean, indent=2, allow_nan=False)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
        print(f"wrote {args.json}")
    else:
        print(text)
    return 0
