"""``autoconnect-lite evaluate-rig``: a RigFormer checkpoint on test-split zoo characters.

Writes the mean DESIGN §4–§5 metrics as one flat JSON object (normalized units) plus
``valid_rate``, ``mean_tokens``, ``seconds_per_character`` and ``count``. With
``--error-split`` it also prints :func:`autoconnect_lite.pretrain.error_analysis.error_split`.
``--shape varied`` scores the varied zoo's characters of the same seeds (stylized proportions),
``--pose contact`` the same characters posed into contact (lesson 07's pose-shift test).
``--refine learned`` (the default, as in ``rig``) centres each joint in its limb's
cross-section, moves it by the learned refiner's offset and then snaps joints outside or near
the surface into the mesh before scoring; ``--refine center`` leaves out the offsets,
``--refine snap`` snaps only, ``--refine none`` scores the model's own joints. Beside the metrics
it reports ``outside_rate`` (the share of predicted joints outside the mesh) and
``joint_ratio`` (predicted over true joints), and prints their means per family.
``--density coarse|digits`` asks a density-aware RigFormer (by default the shipped
``rigformer_shape_density``) for that density and scores it against the dense zoo characters'
skeletons at the same density (``--dense-surfaces`` does so at the standard density too).
"""

from __future__ import annotations

import argparse
import json
import math

from ..cli import UserError
from ..paths import real_rig_files, shown_path
from ..zoo.splits import TEST_SEED_START
from . import (
    add_character_arguments,
    add_density_argument,
    add_device_argument,
    add_facing_argument,
    add_real_rigs_argument,
    add_refine_argument,
)

HELP = "evaluate a RigFormer checkpoint on zoo characters (mean rig metrics as JSON)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--checkpoint",
        help="checkpoint folder (default: rig's, data_samples/checkpoints/rigformer_shape)",
    )
    parser.add_argument(
        "--zoo-seed-start",
        type=int,
        default=TEST_SEED_START,
        help=f"first zoo seed (default {TEST_SEED_START:,}: the test split)",
    )
    parser.add_argument("--count", type=int, default=64, help="characters (default 64)")
    parser.add_argument("--json", dest="json_out", help="write the mean metrics here")
    parser.add_argument(
        "--temperature",
        type=float,
        default=None,
        help="0 = greedy (the default with one candidate; with --candidates, that of the "
        "sampled ones, default the rig command's)",
    )
    parser.add_argument("--top-p", type=float, default=None)
    parser.add_argument(
        "--candidates",
        type=int,
        default=None,
        help="score the rig command's choice among a greedy and N-1 sampled candidates "
        "(the model's most likely per token) instead of greedy decoding (default 1; with "
        "--real-rigs the rig command's 4)",
    )
    parser.add_argument(
        "--chooser",
        choices=("likelihood", "medial"),
        default=None,
        help="with --candidates (or --real-rigs): keep the most likely candidate per token, "
        "or the one whose bones follow the mesh's medial axis most closely (default: the "
        "rig command's)",
    )
    parser.add_argument(
        "--unconstrained", action="store_true", help="do not mask the logits with the grammar"
    )
    parser.add_argument("--per-character", action="store_true", help="print every row")
    parser.add_argument(
        "--rows",
        action="store_true",
        help="with --json: write every character's row (and the means under 'mean'), not "
        "only the means",
    )
    parser.add_argument(
        "--error-split",
        action="store_true",
        help="also split CD-J2J into teacher-forced placement and the rest "
        "(greedy decoding; lesson 02)",
    )
    add_real_rigs_argument(
        parser,
        "instead of zoo characters, rig the bare meshes of these rigged glTF files as "
        "the rig command does and score against the artists' skeletons; no FILE: the "
        "characters of ../shared/real_rigs (or the fetch-real-rigs cache). --json writes "
        "every row. The rig's tip joints are scored only against a rig that has them "
        "(the artists' have none: each row counts those left out). The zoo options are not used",
    )
    add_refine_argument(parser)
    add_facing_argument(parser)
    add_density_argument(parser)
    parser.add_argument(
        "--dense-surfaces",
        action="store_true",
        help="score the dense zoo characters (fingers, toes, hair and cloth on the surface) "
        "with their skeletons at --density, even the standard one (implied by another density)",
    )
    parser.add_argument("--no-progress", action="store_true")
    add_character_arguments(parser)
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..model import load_checkpoint
    from ..paths import checkpoint_dir
    from ..pretrain.sample import SamplingOptions, evaluate_on_zoo
    from ..rigging.pipeline import default_rigformer
    from ..runs.devices import resolve_device
    from ..scoring.registry import FAMILY_KEYS
    from ..scoring.reports import family_report

    if args.zoo_seed_start < 0:
        raise ValueError(f"--zoo-seed-start must be >= 0, got {args.zoo_seed_start}")
    device = resolve_device(args.device)
    default = checkpoint_dir(default_rigformer(args.density))
    model = load_checkpoint(args.checkpoint or default, device=device)
    if args.real_rigs is not None:
        return _run_real_rigs(args, model)
    if args.facing != "given":
        raise UserError(
            "--facing search turns a mesh of unknown orientation as rig does: give it with "
            "--real-rigs (the zoo's characters face the way the model learned)"
        )
    args.candidates = args.candidates or 1
    if args.chooser is not None and args.candidates == 1:
        raise UserError(
            f"--chooser {args.chooser} keeps one of several candidates: give --candidates N > 1"
        )
    constrained = not args.unconstrained and model.config.has_grammar
    chooser = "greedy"
    if args.candidates > 1:  # the rig command's sampling and choice unless told otherwise
        from ..rigging import RigOptions

        rig = RigOptions()
        temperature = rig.temperature if args.temperature is None else args.temperature
        top_p = rig.top_p if args.top_p is None else args.top_p
        chooser = args.chooser or rig.chooser
    else:
        temperature = args.temperature or 0.0
        top_p = 1.0 if args.top_p is None else args.top_p
    options = SamplingOptions(temperature=temperature, top_p=top_p, constrained=constrained)
    density = None if args.density == "standard" and not args.dense_surfaces else args.density
    report, extra, _ = evaluate_on_zoo(
        model,
        args.zoo_seed_start,
        args.count,
        options,
        progress=not args.no_progress,
        candidates=args.candidates,
        families=args.families or None,
        shape=args.shape,
        pose=args.pose,
        refine=args.refine,
        density=density,
        medial=chooser == "medial",
    )
    extra["checkpoint"] = shown_path(model.source)
    extra["candidates"] = args.candidates
    if chooser not in ("greedy", "likelihood"):  # (files of the likelihood choice do not name it)
        extra["chooser"] = chooser
    extra["refine"] = args.refine
    extra["density"] = args.density
    extra["dense_surfaces"] = density is not None
    print(report.table(per_character=args.per_character))
    print(family_report(report).table(per_character=True, keys=FAMILY_KEYS))
    summary = report.summary(extra)
    if args.json_out and args.rows:
        mean = {
            k: None if isinstance(v, float) and math.isnan(v) else v for k, v in summary.items()
        }
        report.rows_to_json(args.json_out, {**extra, "mean": mean})
    elif args.json_out:
        report.to_json(args.json_out, extra)
    print(json.dumps(summary, indent=2))
    if args.error_split:
        from ..pretrain.error_analysis import error_split

        # greedy constrained decoding is what the split compares with: reuse its rows then
        plain = options == SamplingOptions() and args.candidates == 1 and args.refine == "none"
        reuse = report if plain else None
        split = error_split(
            model,
            args.zoo_seed_start,
            args.count,
            free=reuse,
            shape=args.shape,
            pose=args.pose,
            families=args.families or None,
        )
        print("CD-J2J of greedy decoding beside teacher-forced placement (the true tree):")
        print(json.dumps(split.summary(), indent=2))
    return 0


def _run_real_rigs(args: argparse.Namespace, model) -> int:
    from ..paths import RIGGED_CHARACTERS
    from ..rigging import RigOptions, rig_real_characters

    paths, shown = real_rig_files(args.real_rigs, RIGGED_CHARACTERS, "rigs the characters of")
    rig = RigOptions()
    options = RigOptions(
        candidates=args.candidates or rig.candidates,
        temperature=args.temperature or rig.temperature,
        top_p=rig.top_p if args.top_p is None else args.top_p,
        device=str(next(model.parameters()).device),
        refine=args.refine,
        density=args.density,
        facing=args.facing,
        chooser=args.chooser or rig.chooser,
    )
    report, _ = rig_real_characters(paths, options, model, progress=not args.no_progress)
    keys = ["cd_j2j", "cd_j2b", "cd_b2b", "iou", "tree_edit_distance", "total", "outside_rate"]
    print(report.table(per_character=True, keys=keys + ["artist_joints", "joints", "tip_joints"]))
    if args.json_out:
        report.rows_to_json(
            args.json_out,
            {
                "checkpoint": shown_path(model.source),
                "rigs": shown,
                "candidates": options.candidates,
                **({"chooser": options.chooser} if options.chooser != "likelihood" else {}),
                **({"facing": options.facing} if options.facing != "given" else {}),
                "refine": options.refine,
                "density": options.density,
                "mean": report.means(),
            },
        )
    return 0
