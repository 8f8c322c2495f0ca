"""``autoconnect-lite train-refiner``: train the learned joint refinement on a RigFormer's own
predictions for zoo training characters, and write its checkpoint."""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path

from ..paths import CHECKPOINTS, shown_path
from ..runs import write_json

HELP = "train the learned joint refinement (--refine learned) on a RigFormer's predictions"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--rigformer",
        type=Path,
        help="the RigFormer checkpoint whose predictions it learns to correct (default: "
        "rig's, data_samples/checkpoints/rigformer_shape)",
    )
    parser.add_argument("--out", type=Path, required=True, help="checkpoint folder to write")
    parser.add_argument(
        "--characters",
        type=int,
        default=1000,
        help="training characters (zoo seeds 0 ..), sampled as DPO's preference data is "
        "(greedy first, then candidates at --temperature), and cached with it",
    )
    parser.add_argument(
        "--sampled", type=int, default=8, help="candidates sampled per character (cached)"
    )
    parser.add_argument(
        "--use", type=int, default=3, help="candidates per character learned from (greedy first)"
    )
    parser.add_argument("--temperature", type=float, default=0.5, help="sampling temperature")
    parser.add_argument("--steps", type=int, default=3000, help="optimizer steps")
    parser.add_argument("--batch", type=int, default=512, help="joints per step")
    parser.add_argument("--lr", type=float, default=1e-3, help="AdamW learning rate")
    parser.add_argument("--width", type=int, default=64, help="width of the point network")
    parser.add_argument("--neighbours", type=int, default=64, help="surface points per joint")
    parser.add_argument("--seed", type=int, default=0, help="torch seed")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")


def run(args: argparse.Namespace) -> int:
    import torch

    from ..dpo.preferences import PreferenceConfig, cached_preference_set
    from ..model.checkpoint import read_config, weights_digest
    from ..pretrain.joint_refiner import (
        RefinerConfig,
        RefinerTraining,
        examples_from_candidates,
        save_refiner,
        train_refiner,
    )
    from ..rigging.pipeline import DEFAULT_RIGFORMER
    from ..tokenizer import make_tokenizer

    args.rigformer = args.rigformer or CHECKPOINTS / DEFAULT_RIGFORMER
    if not 1 <= args.use <= args.sampled:
        raise ValueError(f"--use must be between 1 and --sampled ({args.sampled}), got {args.use}")
    torch.set_num_threads(max(1, args.threads))
    sampling = PreferenceConfig(
        count=args.characters, candidates=args.sampled, temperature=args.temperature
    )
    rig_config, _ = read_config(args.rigformer)
    tokenizer = make_tokenizer(rig_config.tokenizer, rig_config.bits)
    prefs, caches = cached_preference_set(args.rigformer, sampling)
    print("candidates: " + ", ".join(str(p) for p in caches))
    specs = list(zip(prefs.families.tolist(), prefs.seeds.tolist(), strict=True))
    examples = examples_from_candidates(
        specs, prefs.points, prefs.candidate_tokens[:, : args.use], tokenizer
    )
    config = RefinerConfig(
        width=args.width, neighbours=args.neighbours, rigformer=weights_digest(args.rigformer)
    )
    training = RefinerTraining(steps=args.steps, batch=args.batch, lr=args.lr, seed=args.seed)
    model, log = train_refiner(examples, config, training)
    log["command"] = _command(args)
    log["rigformer"] = shown_path(args.rigformer)
    log["characters"] = args.characters
    log["candidates_used"] = args.use
    out = save_refiner(
        model,
        args.out,
        {"steps": args.steps, "seconds": log["seconds"], "rigformer": shown_path(args.rigformer)},
    )
    write_json(out / "training_log.json", log)
    print(json.dumps({k: log[k] for k in ("joints", "steps", "seconds", "final_loss")}, indent=2))
    print(f"wrote {out}")
    return 0


def _command(args: argparse.Namespace) -> str:
    """The command line that trains this refiner again."""
    names = ("rigformer", "out", "characters", "sampled", "use", "temperature", "steps")
    names += ("batch", "lr", "width", "neighbours", "seed", "threads")
    parts = ["autoconnect-lite", "train-refiner"]
    for name in names:
        value = getattr(args, name)
        parts += [f"--{name}", shown_path(value) if isinstance(value, Path) else str(value)]
    return shlex.join(parts)
