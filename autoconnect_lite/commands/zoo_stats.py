"""``autoconnect-lite zoo-stats``: statistics of many zoo characters, as JSON and a table.

The shipped ``data_samples/zoo_statistics.json`` is made by
``autoconnect-lite zoo-stats --count 1000 --out data_samples/zoo_statistics.json``; its
layout is documented in :mod:`autoconnect_lite.zoo.stats`. ``--pose``, ``--detail`` and
``--shape`` describe the characters of another zoo setting. With ``--nearest-miss`` it
prints instead the share of ground-truth influence mass outside each vertex's 6 nearest
handles per family and zoo setting (``autoconnect-lite zoo-stats --nearest-miss --count 64``:
8 seeds per family: how often the Euclidean-nearest handles miss the bones that move a
vertex). With ``--build`` it prints how the characters are built
(head, arm and leg proportions, arm angle, surface pieces, open surface;
:mod:`autoconnect_lite.zoo.likeness`) per family for the base and the varied shape, beside
the real characters of ``shared/real_rigs`` measured the same way
(``autoconnect-lite zoo-stats --build --count 128``: 16 seeds per family: how far the zoo's shapes are from real characters).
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
    parser.add_argument(
        "--nearest-miss",
        action="store_true",
        help="instead, print the share of ground-truth influence mass outside "
        "each vertex's 6 nearest handles per family and pose/detail "
        "setting (--count characters per setting in all)",
    )
    parser.add_argument(
        "--build",
        action="store_true",
        help="instead, print head/arm/leg proportions, arm angle, surface pieces and open "
        "surface per family for the base and varied shapes (at --pose and --detail; "
        "--count characters per shape in all) beside the real characters of shared/real_rigs",
    )
    from ..zoo.knobs import add_knob_arguments

    add_knob_arguments(parser)


def real_characters() -> dict:
    """The real characters of ``shared/real_rigs`` by file stem (empty when it is absent)."""
    from ..io import load_character
    from ..paths import RIGGED_CHARACTERS, real_rigs_dir

    root = real_rigs_dir()
    if root is None:
        return {}
    return {
        name.rsplit("/", 1)[-1].rsplit(".", 1)[0]: load_character(root / name)
        for name in RIGGED_CHARACTERS
        if (root / name).is_file()
    }


def run(args: argparse.Namespace) -> int:
    from ..zoo import FAMILIES, check_training_seeds
    from ..zoo.knobs import is_default
    from ..zoo.stats import compute_statistics, format_table, save_statistics

    if args.count < 1:
        raise ValueError(f"--count must be at least 1, got {args.count}")
    per_family = -(-args.count // len(FAMILIES))
    # statistics are for looking at the training distribution: keep off the test split
    check_training_seeds([args.seed_start, args.seed_start + per_family - 1])
    if args.nearest_miss:
        from ..zoo.stats import format_nearest_miss, nearest_miss_table

        table = nearest_miss_table(per_family, args.seed_start, progress=not args.no_progress)
        print(format_nearest_miss(table))
        return 0
    if args.build:
        from ..zoo.likeness import build_table, format_build_table

        real = real_characters()
        table = build_table(
            per_family,
            args.seed_start,
            real,
            progress=not args.no_progress,
            pose=args.pose,
            detail=args.detail,
        )
        print(f"zoo seeds {table['seeds'][0]}-{table['seeds'][1]} per family and shape")
        print(format_build_table(table))
        if not real:
            print("(no shared/real_rigs folder: the real characters are left out)")
        return 0
    command = f"autoconnect-lite zoo-stats --count {args.count}"
    if args.seed_start:
        command += f" --seed-start {args.seed_start}"
    if not is_default(args.pose, args.detail, args.shape):
        command += f" --pose {args.pose} --detail {args.detail} --shape {args.shape}"
    if args.out:
        command += f" --out {args.out}"
    stats = compute_statistics(
        args.count,
        args.seed_start,
        progress=not args.no_progress,
        command=command,
        pose=args.pose,
        detail=args.detail,
        shape=args.shape,
    )
    print(format_table(stats["summary"]))
    if args.out:
        print(f"wrote {save_statistics(stats, args.out)}")
    return 0
