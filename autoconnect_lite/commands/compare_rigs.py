"""``autoconnect-lite compare-rigs``: several RigFormer checkpoints on the same test characters.

The DPO ablation (the paper's Table 4, ``tab:ab dpo``) is::

    autoconnect-lite compare-rigs --checkpoints data_samples/checkpoints/rigformer \\
        data_samples/checkpoints/rigformer_dpo --count 256 \\
        --json data_samples/checkpoints/rigformer_dpo/ablation.json

Each checkpoint decodes the same characters (greedy, grammar-constrained where it can); the
change of every mean against the first checkpoint comes with a paired bootstrap confidence
interval over the characters. ``--families``, ``--shape`` and ``--pose`` pick the characters
as ``evaluate-rig`` does (lesson 07's held-out-family and pose-shift tests). ``--refine none
snap`` scores every checkpoint with and without the snap of joints into the mesh (``NAME`` and
``NAME+snap``), so the shape pathway and the refinement are measured separately.
``--candidates N`` decodes N skeletons per character as ``rig`` does and keeps one by
``--chooser``: the most likely per token, a DPO checkpoint's implicit reward, or the bones
closest to the mesh's medial axis.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from ..runs import write_json
from ..zoo.splits import TEST_SEED_START
from . import add_character_arguments, add_device_argument

HELP = "evaluate checkpoints on the same test characters, with paired bootstrap intervals"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..pretrain.refine import REFINEMENTS

    parser.add_argument(
        "--checkpoints",
        nargs="+",
        required=True,
        help="checkpoint folders; the first is the baseline",
    )
    parser.add_argument(
        "--zoo-seed-start",
        type=int,
        default=TEST_SEED_START,
        help=f"first zoo seed (default {TEST_SEED_START:,}: the test split)",
    )
    parser.add_argument("--count", type=int, default=256, help="characters (default 256)")
    parser.add_argument("--resamples", type=int, default=10_000, help="bootstrap resamples")
    parser.add_argument("--json", dest="json_out", help="write every summary and interval here")
    parser.add_argument(
        "--refine",
        nargs="+",
        choices=REFINEMENTS,
        default=["none"],
        help="joint refinements to score each checkpoint under (default none: the models' own "
        "joints); 'none snap center learned' shows what each buys, as NAME, NAME+snap, ...",
    )
    parser.add_argument(
        "--candidates",
        type=int,
        default=1,
        help="skeletons per character, the greedy one and N-1 sampled (default 1: greedy); "
        "the --chooser keeps one, as rig does",
    )
    parser.add_argument(
        "--temperature", type=float, default=0.5, help="of the sampled candidates (default 0.5)"
    )
    parser.add_argument(
        "--chooser",
        nargs="+",
        choices=("likelihood", "implicit_reward", "medial"),
        default=["likelihood"],
        help="how one of several candidates is kept: the highest mean log-probability per "
        "token (default), the DPO implicit reward against the checkpoint's DPO reference "
        "(labelled NAME+implicit), or the bones closest to the mesh's medial axis (labelled "
        "NAME+medial); one for all checkpoints or one per checkpoint",
    )
    parser.add_argument("--no-progress", action="store_true")
    add_character_arguments(parser)
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..runs.devices import resolve_device

    device = resolve_device(args.device)
    for path in args.checkpoints:
        if not (Path(path) / "config.json").is_file():
            raise ValueError(f"{path} is not a RigFormer checkpoint (no config.json)")
    from ..paper.ablation import compare_checkpoints
    from ..paper.tables import CANDIDATE_SAMPLING

    if args.candidates < 1:
        raise ValueError(f"--candidates must be at least 1, got {args.candidates}")
    if args.temperature <= 0:
        raise ValueError(f"--temperature must be > 0, got {args.temperature}")
    sampling = dataclasses.replace(CANDIDATE_SAMPLING, temperature=args.temperature)

    result = compare_checkpoints(
        args.checkpoints,
        args.zoo_seed_start,
        args.count,
        args.resamples,
        progress=not args.no_progress,
        device=device,
        shape=args.shape,
        pose=args.pose,
        families=args.families,
        refine=tuple(args.refine),
        candidates=args.candidates,
        sampling=sampling,
        chooser=args.chooser[0] if len(args.chooser) == 1 else args.chooser,
    )
    names = list(result["summaries"])
    width = max(24, *(len(n) + 2 for n in names))  # a long folder name keeps a gap before it
    print(f"{'metric':<22}" + "".join(f"{n:>{width}}" for n in names))
    shown = ("total", "cd_j2j", "cd_j2b", "cd_b2b", "iou", "r_ted", "r_hjs", "valid_rate")
    for key in (*shown, "outside_rate", "joint_ratio"):
        print(f"{key:<22}" + "".join(f"{result['summaries'][n][key]:>{width}.4f}" for n in names))
    for name, change in result["changes"].items():
        for key in ("total", "cd_j2j", "outside_rate"):
            c = change[key]
            print(
                f"{name} - {result['baseline']}: {key} {c['mean_change']:+.4f} "
                f"(95 % CI {c['low']:+.4f} .. {c['high']:+.4f})"
            )
    if args.json_out:
        write_json(args.json_out, result)
    return 0
