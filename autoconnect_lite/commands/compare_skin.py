"""``autoconnect-lite compare-skin``: skinning checkpoints on the same test characters.

The hard-split comparison of the geodesic-aware module with the k-nearest baseline
(the paper's Table 2, in miniature) is::

    autoconnect-lite compare-skin --checkpoints data_samples/checkpoints/skinning_knn \\
        data_samples/checkpoints/skinning --count 64 --pose contact --detail dense \\
        --json data_samples/checkpoints/skinning/compare_hard.json

Every checkpoint skins the same characters; each change of a mean against the first
checkpoint comes with a paired bootstrap interval, and as a fraction of the first's mean.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..runs import write_json
from ..zoo.splits import TEST_SEED_START
from . import add_device_argument

HELP = "compare skinning checkpoints on the same test characters, with paired intervals"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--checkpoints",
        nargs="+",
        required=True,
        help="skinning checkpoint folders; the first is the baseline",
    )
    parser.add_argument(
        "--zoo-seed-start",
        type=int,
        default=TEST_SEED_START,
        help=f"first zoo seed (default {TEST_SEED_START:,}: the test split)",
    )
    parser.add_argument("--count", type=int, default=64, help="characters (default 64)")
    parser.add_argument("--resamples", type=int, default=10_000, help="bootstrap resamples")
    parser.add_argument("--json", dest="json_out", help="write every summary and interval here")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    from ..zoo.knobs import add_knob_arguments

    add_knob_arguments(parser)
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    import torch

    from ..devices import resolve_device
    from ..paper.ablation import SKIN_CHANGE_KEYS, compare_skinning

    device = resolve_device(args.device)
    torch.set_num_threads(max(1, args.threads))
    for path in args.checkpoints:
        if not (Path(path) / "config.json").is_file():
            raise ValueError(f"{path} is not a skinning checkpoint (no config.json)")
    result = compare_skinning(
        args.checkpoints,
        args.zoo_seed_start,
        args.count,
        args.pose,
        args.detail,
        args.resamples,
        progress=not args.no_progress,
        device=device,
    )
    names = list(result["summaries"])
    print(f"{'metric':<16}" + "".join(f"{n:>24}" for n in names))
    for key in SKIN_CHANGE_KEYS:
        print(f"{key:<16}" + "".join(f"{result['summaries'][n][key]:>24.4f}" for n in names))
    for name, change in result["changes"].items():
        for key in SKIN_CHANGE_KEYS:
            c = change[key]
            print(
                f"{name} - {result['baseline']}: {key} {c['mean_change']:+.4f} "
                f"(95 % CI {c['low']:+.4f} .. {c['high']:+.4f}), "
                f"{100 * c['relative_change']:+.1f} % "
                f"({100 * c['relative_low']:+.1f} .. {100 * c['relative_high']:+.1f} %)"
            )
    if args.json_out:
        write_json(args.json_out, result)
    return 0
