"""``autoconnect-lite train-skin``: train a skinning model on the zoo and write a checkpoint."""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path

from ..runs import write_json
from ..zoo.splits import VAL_SEED_START
from . import add_device_argument

HELP = "train the skinning networks (geodesic-aware or Euclidean-knn selection) on the zoo"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--selection",
        choices=("geodesic", "knn"),
        default="geodesic",
        help="joint selection: the bone probability module + top-k, or the "
        "k Euclidean-nearest handles (the baseline)",
    )
    parser.add_argument("--out", type=Path, required=True, help="checkpoint folder to write")
    parser.add_argument(
        "--heat-prior",
        action="store_true",
        help="the weight predictor corrects bone heat (Blender's Automatic Weights): each "
        "selected joint's bone-heat weight is an input and its log is added to the logits",
    )
    parser.add_argument(
        "--characters",
        type=int,
        default=200,
        help="training characters (zoo seeds from --seed-start)",
    )
    parser.add_argument(
        "--seed-start", type=int, default=0, help="first zoo seed of the training set"
    )
    parser.add_argument(
        "--validation", type=int, default=16, help="validation characters scored at the end"
    )
    parser.add_argument("--steps", type=int, default=3000, help="optimizer steps")
    parser.add_argument("--batch-vertices", type=int, default=1024, help="vertices per step")
    parser.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate")
    parser.add_argument("--k", type=int, default=6, help="joints selected per vertex")
    parser.add_argument(
        "--resolution", type=int, default=64, help="voxel resolution of the volumetric distance"
    )
    parser.add_argument(
        "--max-vertices", type=int, default=3000, help="vertices kept per training character"
    )
    parser.add_argument("--seed", type=int, default=0, help="torch and sampling seed")
    parser.add_argument("--families", nargs="*", default=(), help="zoo families (all by default)")
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="feature cache folder (default .cache/skinning_features in the repository)",
    )
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    from ..zoo.knobs import add_knob_arguments

    add_knob_arguments(parser)
    parser.add_argument(
        "--mix",
        action="store_true",
        help="train and validate on every zoo setting in turn (rest/base, contact/base, "
        "rest/dense, contact/dense) instead of one --pose/--detail",
    )
    parser.add_argument(
        "--end-joints",
        choices=("keep", "drop", "mix"),
        default="keep",
        help="the zoo's end joints (tips that carry no weight): keep them, drop them as "
        "artists' exported rigs do (the chain's last joint then moves the part beyond it), "
        "or mix: dropped in every other round of the families",
    )
    add_device_argument(parser)


def run(args: argparse.Namespace) -> int:
    import torch

    from ..runs.devices import resolve_device
    from ..skinning import SkinningConfig, save_skinning_model
    from ..skinning.train import DEFAULT_CACHE, MIX, TrainConfig, train_skinning

    device = resolve_device(args.device)
    for name in ("characters", "steps", "batch_vertices", "k", "max_vertices", "threads"):
        if getattr(args, name) < 1:
            raise ValueError(
                f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}"
            )
    torch.set_num_threads(args.threads)
    from .. import zoo

    args.families = list(args.families or zoo.FAMILIES)  # recorded explicitly in the log
    cfg = TrainConfig(
        model=SkinningConfig(
            selection=args.selection,
            k=args.k,
            resolution=args.resolution,
            heat_prior=args.heat_prior,
        ),
        n_characters=args.characters,
        seed_start=args.seed_start,
        n_validation=args.validation,
        steps=args.steps,
        batch_vertices=args.batch_vertices,
        lr=args.lr,
        max_vertices=args.max_vertices,
        seed=args.seed,
        families=tuple(args.families),
        pose=args.pose,
        detail=args.detail,
        settings=MIX if args.mix else (),
        shape=args.shape,
        end_joints=args.end_joints,
    )
    if args.mix and (args.pose, args.detail) != MIX[0]:
        raise ValueError("--mix trains on every --pose and --detail; give it without them")
    cache = args.cache or DEFAULT_CACHE
    model, log = train_skinning(cfg, cache_dir=cache, device=device)
    log["zoo_shape"] = args.shape
    log["end_joints"] = args.end_joints
    if args.mix:
        log["zoo_settings"] = [f"{pose}/{detail}" for pose, detail in MIX]
    else:
        log["zoo_pose"], log["zoo_detail"] = args.pose, args.detail
    log["command"] = _command_from_args(args)
    log["git_commit"] = _git_commit()
    out = save_skinning_model(model, args.out)
    write_json(out / "training_log.json", log)
    (out / "README.md").write_text(_readme(log))
    print(json.dumps({k: log[k] for k in ("steps", "seconds", "final_losses")}, indent=2))
    if "validation" in log:
        print("validation:", json.dumps(log["validation"], indent=2))
    print(f"wrote {out}")
    return 0


def _git_commit() -> str | None:
    """The repository's HEAD commit (the zoo version the features came from), if known."""
    import subprocess

    from ..paths import REPO_ROOT

    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _command_from_args(args: argparse.Namespace) -> str:
    parts = [
        "autoconnect-lite",
        "train-skin",
        "--selection",
        args.selection,
        "--out",
        str(args.out),
        *(["--heat-prior"] if getattr(args, "heat_prior", False) else []),
        "--characters",
        str(args.characters),
        "--seed-start",
        str(args.seed_start),
        "--validation",
        str(args.validation),
        "--steps",
        str(args.steps),
        "--batch-vertices",
        str(args.batch_vertices),
        "--lr",
        repr(args.lr),
        "--k",
        str(args.k),
        "--resolution",
        str(args.resolution),
        "--max-vertices",
        str(args.max_vertices),
        "--seed",
        str(args.seed),
    ]
    if args.families:
        parts += ["--families", *args.families]
    if getattr(args, "pose", "rest") != "rest":
        parts += ["--pose", args.pose]
    if getattr(args, "detail", "base") != "base":
        parts += ["--detail", args.detail]
    if getattr(args, "mix", False):
        parts.append("--mix")
    if getattr(args, "shape", "base") != "base":
        parts += ["--shape", args.shape]
    if getattr(args, "end_joints", "keep") != "keep":
        parts += ["--end-joints", args.end_joints]
    return " ".join(shlex.quote(p) for p in parts)


def _readme(log: dict) -> str:
    cfg = log["train_config"]
    lines = [
        f"# Skinning checkpoint ({cfg['model']['selection']} selection"
        + (", bone-heat prior)" if cfg["model"].get("heat_prior") else ")"),
        "",
        "Made by (from the repository root):",
        "",
        "```",
        log["command"],
        "```",
        "",
        f"- steps: {log['steps']}, batch of {cfg['batch_vertices']} vertices, lr {cfg['lr']}",
        (
            f"- training characters: {log['n_training_characters']} zoo characters, seeds "
            f"{cfg['seed_start']} to {cfg['seed_start'] + cfg['n_characters'] - 1}"
            + (
                f", settings in turn: {', '.join(log['zoo_settings'])}"
                if "zoo_settings" in log
                else ""
            )
            + (
                f"; end joints: {log['end_joints']}"
                if log.get("end_joints", "keep") != "keep"
                else ""
            )
        ),
        f"- time: {log['seconds']} s on CPU (features {log['feature_seconds']} s)",
        f"- repository commit: {log.get('git_commit')}",
        (
            "- final training losses (mean of the last 10 % of steps): "
            + ", ".join(f"{k} {v:.4f}" for k, v in log["final_losses"].items())
        ),
    ]
    if "validation" in log:
        lines.append(
            f"- validation ({len(log['validation_characters'])} characters, seeds "
            f"from {VAL_SEED_START:,}; DESIGN §7 metrics): "
            + ", ".join(f"{k} {v:.4f}" for k, v in log["validation"].items())
        )
    lines += [
        "",
        (
            "Full log: `training_log.json`. Evaluate with `autoconnect-lite evaluate-skin "
            "--checkpoint <this folder>`."
        ),
        "",
    ]
    return "\n".join(lines)
