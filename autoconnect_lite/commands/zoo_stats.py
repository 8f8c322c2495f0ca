"""``autoconnect-lite zoo-stats``: statistics of many zoo characters, as JSON and a table.

The shipped ``data_samples/zoo_statistics.json`` is made by
``autoconnect-lite zoo-stats --count 1000 --out data_samples/zoo_statistics.json``; its
layout is documented in :mod:`autoconnect_lite.zoo.stats`.
"""

from __future__ import annotations

import argparse

HELP = "describe many zoo characters (joints, levels, branching, limbs, V, near contact)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--count",
        type=int,
        default=1000,
        help="characters in all, split evenly over the families (1000)",
    )
    parser.add_argument("--seed-start", type=int, default=0, help="first seed of each family")
    parser.add_argument("--out", help="write the statistics JSON here")
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    from ..zoo import FAMILIES, check_training_seeds
    from ..zoo.stats import compute_statistics, format_table, save_statistics

    if args.count < 1:
        raise ValueError(f"--count must be at least 1, got {args.count}")
    per_family = -(-args.count // len(FAMILIES))
    # statistics are for looking at the training distribution: keep off the test split
    check_training_seeds([args.seed_start, args.seed_start + per_family - 1])
    command = f"autoconnect-lite zoo-stats --count {args.count}"
    if args.seed_start:
        command += f" --seed-start {args.seed_start}"
    if args.out:
        command += f" --out {args.out}"
    stats = compute_statistics(
        args.count, args.seed_start, progress=not args.no_progress, command=command
    )
    print(format_table(stats["summary"]))
    if args.out:
        print(f"wrote {save_statistics(stats, args.out)}")
    return 0
