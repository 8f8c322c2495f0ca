"""``autoconnect-lite compare-skin``: skinning checkpoints on the same test characters.

The hard-split comparison of the geodesic-aware module with the k-nearest baseline
(the paper's Table 2, in miniature) is::

    autoconnect-lite compare-skin --checkpoints data_samples/checkpoints/skinning_knn \\
        data_samples/checkpoints/skinning --count 64 --pose contact --detail dense \\
        --json data_samples/checkpoints/skinning/compare_hard.json

Every checkpoint skins the same characters; each change of a mean against the first
checkpoint comes with a paired bootstrap interval, and as a fraction of the first's mean.
``--baseline`` (repeatable: ``bone_heat``, ``inverse_distance``, ``blender``) adds
baselines on the same characters, each compared with the first checkpoint the same way
(under ``baselines`` in the JSON); with baselines one checkpoint is enough.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cli import UserError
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
        "--baseline",
        choices=("inverse_distance", "bone_heat", "blender"),
        action="append",
        default=None,
        help="also score this baseline (repeatable): inverse distance, bone heat, or "
        "Blender's Automatic Weights through .venv-blender; compared with the first checkpoint",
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

    from ..paper.ablation import compare_skinning
    from ..runs.devices import resolve_device
    from ..scoring.registry import SKIN_CHANGE_KEYS
    from ..skinning import load_skinning_model
    from ..skinning.evaluation import BASELINE_CHANGE_KEYS, compare_to_baselines

    device = resolve_device(args.device)
    torch.set_num_threads(max(1, args.threads))
    for path in args.checkpoints:
        if not (Path(path) / "config.json").is_file():
            raise ValueError(f"{path} is not a skinning checkpoint (no config.json)")
    if len(args.checkpoints) < 2 and not args.baseline:
        raise UserError("compare at least two skinning checkpoints, or one with a --baseline")
    baselines = _baselines(args.baseline or [])
    result = {}
    if len(args.checkpoints) > 1:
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
        _print_comparison(result, SKIN_CHANGE_KEYS)
    if baselines:
        first = Path(args.checkpoints[0])
        result["baselines"] = compare_to_baselines(
            first.name,
            load_skinning_model(first, device=device),
            {m.name: (lambda mesh, sk, m=m: m.predict(mesh, sk, None)) for m in baselines},
            args.zoo_seed_start,
            args.count,
            args.pose,
            args.detail,
            args.resamples,
            progress=not args.no_progress,
        )
        _print_comparison(result["baselines"], BASELINE_CHANGE_KEYS)
    if args.json_out:
        write_json(args.json_out, result)
    return 0


def _baselines(names: list[str]) -> list:
    """The WeightMethods of ``--baseline``; Blender's must be there."""
    from ..io.blender import blender_available
    from ..skinning.real_rigs import blender_method, bone_heat_method, inverse_distance_method

    if "blender" in names and (missing := blender_available()):
        raise UserError(f"--baseline blender: {missing}")
    make = {
        "inverse_distance": inverse_distance_method,
        "bone_heat": bone_heat_method,
        "blender": blender_method,
    }
    return [make[name]() for name in dict.fromkeys(names)]


def _print_comparison(result: dict, keys) -> None:
    names = list(result["summaries"])
    print(f"{'metric':<16}" + "".join(f"{n:>24}" for n in names))
    for key in keys:
        print(f"{key:<16}" + "".join(f"{result['summaries'][n][key]:>24.4f}" for n in names))
    for name, change in result["changes"].items():
        for key in keys:
            c = change[key]
            print(
                f"{name} - {result['baseline']}: {key} {c['mean_change']:+.4f} "
                f"(95 % CI {c['low']:+.4f} .. {c['high']:+.4f}), "
                f"{100 * c['relative_change']:+.1f} % "
                f"({100 * c['relative_low']:+.1f} .. {100 * c['relative_high']:+.1f} %)"
            )
