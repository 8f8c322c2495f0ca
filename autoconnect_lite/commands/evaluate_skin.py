"""``autoconnect-lite evaluate-skin``: a skinning checkpoint's mean metrics on zoo characters,
or (``--real-rigs``) skinning checkpoints and the baselines against the artists' weights of
real rigs (:mod:`autoconnect_lite.skinning.real_rigs`).

The baselines (``--baseline``, repeatable) are inverse distance, bone heat
(:mod:`autoconnect_lite.skinning.bone_heat`) and, on real rigs, Blender's own Automatic
Weights run through ``.venv-blender`` (:mod:`autoconnect_lite.skinning.blender_baseline`).
On the zoo a ``--baseline`` is scored instead of the checkpoint. The real-rig table
(``--real-rigs --json FILE``) holds every method's rows and means, each mean with a
bootstrap interval over the rigs, and each method's paired change against Blender's.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from ..cli import UserError
from ..paths import real_rig_files
from ..zoo.splits import TEST_SEED_START
from . import add_device_argument, add_real_rigs_argument

HELP = (
    "score a skinning checkpoint on zoo test characters, or checkpoints against the artists' "
    "weights of real rigs (precision, recall, avg_l1, avg_dist)"
)
#: The checkpoints ``--real-rigs`` compares when no ``--checkpoint`` is given.
REAL_RIG_CHECKPOINTS = ("skinning_heat", "skinning", "skinning_knn")
#: ``--baseline`` choices; without one, ``--real-rigs`` scores them all (Blender's when
#: ``.venv-blender`` is there).
BASELINES = ("inverse_distance", "bone_heat", "blender")
#: Bootstrap resamples of the real-rig intervals.
RESAMPLES = 10_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--checkpoint",
        type=Path,
        action="append",
        default=None,
        help="checkpoint folder (default: data_samples/checkpoints/skinning); with --real-rigs "
        "repeat it to compare several (default: the shipped skinning_heat, skinning and "
        "skinning_knn)",
    )
    add_real_rigs_argument(
        parser,
        "instead of zoo characters, score against the artists' weights of these skinned "
        "glTF files, beside the baselines; no FILE: the real rigs of ../shared/real_rigs. "
        "The zoo options are not used",
    )
    parser.add_argument(
        "--baseline",
        choices=BASELINES,
        action="append",
        default=None,
        help="a baseline (repeatable): inverse distance to the 6 nearest bones (power 4), "
        "bone heat (Baran & Popovic 2007), or Blender's Automatic Weights through "
        ".venv-blender (a zoo character is saved as .glb for it). With --real-rigs, default: "
        "all three (Blender's when .venv-blender exists); on the zoo one is scored instead "
        "of the checkpoint",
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
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the flat mean metrics here (--real-rigs: every method's means and rows)",
    )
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
    parser.add_argument(
        "--end-joints",
        choices=("keep", "drop"),
        default="keep",
        help="zoo characters with their end joints, or without them as artists export rigs",
    )
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    import torch

    from ..runs.devices import resolve_device

    device = resolve_device(args.device)
    torch.set_num_threads(max(1, args.threads))
    if args.real_rigs is not None:
        return _run_real_rigs(args, device)
    return _run_zoo(args, device)


def _run_zoo(args: argparse.Namespace, device) -> int:
    from ..paths import CHECKPOINTS
    from ..skinning import load_skinning_model
    from ..skinning.evaluation import evaluate_zoo, evaluate_zoo_weights, reports

    if args.baseline:
        return _run_zoo_baseline(args, evaluate_zoo_weights, reports)
    if args.checkpoint and len(args.checkpoint) > 1:
        raise UserError(
            f"the zoo evaluation scores one --checkpoint at a time, got {len(args.checkpoint)} "
            "(--real-rigs compares several)"
        )
    directory = args.checkpoint[0] if args.checkpoint else CHECKPOINTS / "skinning"
    model = load_skinning_model(directory, device=device)
    summary, rows = evaluate_zoo(
        model,
        **_zoo_characters(args),
    )
    _show_zoo_rows(args, rows, reports)
    print(
        f"checkpoint {directory} ({model.config.selection} selection, "
        f"zoo pose {args.pose}, detail {args.detail}, shape {args.shape}, "
        f"end joints {args.end_joints})"
    )
    _write_or_print(args.json, summary)
    return 0


def _zoo_characters(args: argparse.Namespace) -> dict:
    """The zoo characters the arguments name, as the zoo evaluations take them."""
    return {
        "seed_start": args.zoo_seed_start,
        "count": args.count,
        "families": args.families,
        "pose": args.pose,
        "detail": args.detail,
        "shape": args.shape,
        "end_joints": args.end_joints,
    }


def _show_zoo_rows(args: argparse.Namespace, rows, reports) -> None:
    """Print the zoo evaluation's tables (all characters, then the near-contact ones) and
    write its rows when ``--rows`` asks."""
    everything, near = reports(rows)
    print(everything.table())
    if len(near):
        print(near.table())
    if args.rows:
        args.rows.parent.mkdir(parents=True, exist_ok=True)
        everything.rows_to_json(args.rows)


def _run_zoo_baseline(args: argparse.Namespace, evaluate_zoo_weights, reports) -> int:
    from ..io.blender import blender_available

    if len(args.baseline) > 1 or args.checkpoint:
        raise UserError("the zoo evaluation scores one --baseline, without --checkpoint")
    (baseline,) = args.baseline
    if baseline == "blender" and (missing := blender_available()):
        raise UserError(f"--baseline blender: {missing}")
    method = _baseline_methods([baseline])[0]
    summary, rows = evaluate_zoo_weights(
        lambda mesh, skeleton: method.predict(mesh, skeleton, None),
        **_zoo_characters(args),
    )
    _show_zoo_rows(args, rows, reports)
    print(
        f"baseline {method.name} (zoo pose {args.pose}, detail {args.detail}, "
        f"shape {args.shape}, end joints {args.end_joints})"
    )
    _write_or_print(args.json, summary)
    return 0


def _baseline_methods(baselines) -> list:
    """The WeightMethods of ``--baseline`` names, in order."""
    from ..skinning.real_rigs import blender_method, bone_heat_method, inverse_distance_method

    make = {
        "inverse_distance": inverse_distance_method,
        "bone_heat": bone_heat_method,
        "blender": blender_method,
    }
    return [make[name]() for name in dict.fromkeys(baselines)]


def _real_rig_baselines(chosen) -> list[str]:
    """``--baseline`` on real rigs: the chosen ones (Blender's must be there), or all three,
    Blender's left out with one line saying why when ``.venv-blender`` is missing."""
    from ..io.blender import blender_available

    missing = blender_available()
    if chosen:
        if "blender" in chosen and missing:
            raise UserError(f"--baseline blender: {missing}")
        return list(chosen)
    if missing:
        print(f"Blender's automatic weights left out: {missing}")
        return [b for b in BASELINES if b != "blender"]
    return list(BASELINES)


def _run_real_rigs(args: argparse.Namespace, device) -> int:
    from ..io.blender import BlenderImportError
    from ..paths import REAL_RIGS, checkpoint_dir, shown_path
    from ..skinning import load_skinning_model
    from ..skinning.real_rigs import checkpoint_method, real_rig_table, score_real_rigs

    files, shown = real_rig_files(args.real_rigs, REAL_RIGS, "scores the artists' weights of")
    directories = args.checkpoint or [checkpoint_dir(name) for name in REAL_RIG_CHECKPOINTS]
    methods, sources = [], {}
    for directory in directories:
        model = load_skinning_model(directory, device=device)
        name = f"{Path(directory).name} ({model.config.selection})"
        if name in sources:
            raise UserError(f"two checkpoints would both be called {name!r}: {directory}")
        methods.append(checkpoint_method(model, name))
        sources[name] = shown_path(directory)
    for method in _baseline_methods(_real_rig_baselines(args.baseline)):
        methods.append(method)
        sources[method.name] = None
    try:
        reports = score_real_rigs(files, methods)
    except BlenderImportError as exc:
        raise UserError(str(exc)) from None
    for report in reports.values():
        print(report.table(per_character=True))
    result = real_rig_table(reports, shown, sources, RESAMPLES)
    print(
        "mean avg_l1: "
        + ", ".join(
            f"{n} {m['mean']['avg_l1']:.3f} [{m['interval']['avg_l1'][0]:.3f}, "
            f"{m['interval']['avg_l1'][1]:.3f}]"
            for n, m in result["methods"].items()
        )
    )
    _write_or_print(args.json, result)
    return 0


def _write_or_print(path: Path | None, result: dict) -> None:
    text = json.dumps(_no_nan(result), indent=2, allow_nan=False)
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text + "\n")
        print(f"wrote {path}")
    else:
        print(text)


def _no_nan(value):
    """``value`` with NaN floats, at any depth, written as ``None`` (JSON ``null``)."""
    if isinstance(value, dict):
        return {k: _no_nan(v) for k, v in value.items()}
    if isinstance(value, float) and math.isnan(value):
        return None
    return value
