"""``autoconnect-lite train-dpo``: reward-guided DPO post-training of a RigFormer.

``--init`` defaults to the shipped ``rigformer``, the start of the shipped ``rigformer_dpo``
(DPO-Positive on the course's pairs that pull the mode, from 5,000 training characters)::

    autoconnect-lite train-dpo --out data_samples/checkpoints/rigformer_dpo --characters 5000 \
        --candidates 8 --temperature 0.5 --pairing over_greedy --margin 0.2 \
        --loss dpo_positive --sft-data pretraining --lr 1e-5 --threads 1 --val-every 0

The defaults are the paper's recipe (four candidates, every pair of the rule, reward-weighted
DPO); ``--loss plain`` is its plain-DPO ablation, ``--loss sft`` trains the SFT term alone;
``--sampled-only`` samples all four candidates instead of starting with the greedy one;
``--pairing beats_greedy`` keeps only the pairs whose preferred side beats the greedy one,
``--pairing over_greedy`` one pair per character that pulls the greedy answer towards its
best sample; ``--loss ipo`` and ``--loss dpo_positive`` keep the preferred side's likelihood up;
``--rounds N`` samples new pairs from each round's result and trains again.
The preference data (candidates, rewards, pairs) is built on first use and cached under
``.cache/``; ``--prefs-only`` builds it, prints its statistics and stops.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import torch

from . import add_device_argument

HELP = "post-train a RigFormer with reward-guided DPO on sampled preference pairs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..dpo.post_train import LOSSES, SFT_DATA
    from ..dpo.preferences import PAIRINGS

    parser.add_argument(
        "--init",
        help="pre-trained checkpoint (default: rig's, data_samples/checkpoints/rigformer_shape)",
    )
    parser.add_argument("--out", help="checkpoint and log folder (needed unless --prefs-only)")
    parser.add_argument("--loss", choices=LOSSES, default="reward_weighted")
    parser.add_argument("--beta", type=float, default=0.3)
    parser.add_argument("--sft-weight", type=float, default=1.0, help="lambda (default 1)")
    parser.add_argument(
        "--sft-data",
        choices=SFT_DATA,
        default="pairs",
        help="the SFT term's sequences: the ground truths of the pair characters on their "
        "sampled clouds (default, the paper), fresh augmented examples of the checkpoint's "
        "pre-training characters, or the pairs' preferred candidates (chosen)",
    )
    parser.add_argument("--lr", type=float, default=2e-5)
    parser.add_argument("--epochs", type=float, default=5.0, help="passes over the pairs")
    parser.add_argument("--steps", type=int, default=0, help="optimizer steps (overrides --epochs)")
    parser.add_argument("--pairs-per-step", type=int, default=16)
    parser.add_argument(
        "--characters",
        type=int,
        default=1000,
        help="characters to sample candidates for (default 1,000, seeds from --seed-start)",
    )
    parser.add_argument(
        "--seed-start",
        type=int,
        default=0,
        help="first zoo seed of those characters (default 0: the training split; with "
        "--prefs-only, 900000 measures the candidates of validation characters)",
    )
    parser.add_argument("--candidates", type=int, default=4, help="candidates per character")
    parser.add_argument("--temperature", type=float, default=1.0, help="candidate sampling")
    parser.add_argument(
        "--sampled-only",
        action="store_true",
        help="sample every candidate (default: candidate 0 is the greedy skeleton)",
    )
    parser.add_argument(
        "--pairing",
        choices=PAIRINGS,
        default="all",
        help="keep every pair of the rule (default, the paper), only pairs whose preferred "
        "side beats the greedy candidate's reward (beats_greedy), or one pair per character, "
        "its best sample over the greedy candidate when it wins by the margin (over_greedy)",
    )
    parser.add_argument(
        "--margin",
        type=float,
        default=0.5,
        help="the pair rule's reward margin (default 0.5, DESIGN §6); over_greedy's gap",
    )
    parser.add_argument(
        "--threshold",
        type=float,
        default=3.0,
        help="the pair rule's threshold: no pair of two candidates both below it (default 3)",
    )
    parser.add_argument(
        "--rounds",
        type=int,
        default=1,
        help="rounds of sampling from the current policy, re-pairing and DPO (default 1)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--val-every", type=int, default=100)
    parser.add_argument("--threads", type=int, help="torch CPU threads")
    parser.add_argument(
        "--prefs-only",
        action="store_true",
        help="build (or load) the preference data, print its statistics, stop",
    )
    parser.add_argument(
        "--stats-json",
        type=Path,
        help="also write the preference data's statistics, with the checkpoint and the "
        "sampling recipe, to this file",
    )
    parser.add_argument("--no-progress", action="store_true")
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..cli import UserError
    from ..dpo.post_train import DPOConfig
    from ..dpo.preferences import PreferenceConfig, cached_preference_set
    from ..dpo.rounds import post_train_rounds
    from ..paths import checkpoint_dir
    from ..rigging.pipeline import DEFAULT_RIGFORMER
    from ..runs import write_json
    from ..runs.devices import resolve_device
    from ..zoo.splits import VAL_SEED_START

    device = resolve_device(args.device)
    if args.threads:
        torch.set_num_threads(args.threads)
    init = Path(args.init) if args.init else checkpoint_dir(DEFAULT_RIGFORMER)
    if not (init / "config.json").is_file():
        raise UserError(f"--init {init} is not a RigFormer checkpoint (no config.json)")
    if not args.prefs_only and not args.out:
        raise UserError("--out is required (or --prefs-only to build the preference data)")
    if args.rounds < 1:
        raise UserError(f"--rounds must be at least 1, got {args.rounds}")
    if not args.prefs_only and args.seed_start + args.characters > VAL_SEED_START:
        raise UserError(
            f"--seed-start {args.seed_start} with --characters {args.characters} reaches the "
            f"validation and test splits (seeds from {VAL_SEED_START:,}): DPO would train on the "
            "characters that judge it; measure them with --prefs-only"
        )
    config = DPOConfig(
        loss=args.loss,
        beta=args.beta,
        sft_weight=args.sft_weight,
        sft_data=args.sft_data,
        lr=args.lr,
        epochs=args.epochs,
        steps=args.steps,
        pairs_per_step=args.pairs_per_step,
        seed=args.seed,
    )
    prefs_config = PreferenceConfig(
        count=args.characters,
        seed_start=args.seed_start,
        candidates=args.candidates,
        temperature=args.temperature,
        greedy_first=not args.sampled_only,
        pairing=args.pairing,
        margin=args.margin,
        threshold=args.threshold,
        seed=args.seed,
    )
    prefs, paths = cached_preference_set(
        init, prefs_config, progress=not args.no_progress, device=device
    )
    stats = prefs.stats()
    print("preference data: " + ", ".join(str(p) for p in paths))
    print(json.dumps(stats, indent=2))
    if args.stats_json:
        record = {"checkpoint": str(init), "preferences": dataclasses.asdict(prefs_config)}
        write_json(args.stats_json, {**record, **stats})
    if args.prefs_only:
        return 0
    summary = post_train_rounds(
        init,
        prefs_config,
        config,
        Path(args.out),
        rounds=args.rounds,
        val_every=args.val_every,
        progress=not args.no_progress,
        device=device,
        first=(prefs, paths),
    )
    keep = ("loss", "steps", "pairs", "train_seconds", "val_before", "val_after")
    for row in summary["rounds"]:
        print(json.dumps({"round": row["round"], **{k: row[k] for k in keep}}))
    return 0
