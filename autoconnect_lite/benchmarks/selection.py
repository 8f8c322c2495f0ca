"""``autoconnect-lite bench selection``: how much a better joint selection could gain.

A skinning model first selects ``k`` joints per vertex, then its weight predictor spreads the
vertex's weight over them (lesson 05). Its error therefore has two sources: influencing
joints the selection left out, and weights misplaced among the selected ones. This benchmark
separates them. Every checkpoint's weight predictor is scored (avg L1, DESIGN §7) behind
three selection rules on the same zoo characters:

- ``geodesic``: the geodesic-aware checkpoint's bone probability module (its top ``k``);
- ``knn``: the ``k`` Euclidean-nearest handles;
- ``oracle``: the ground truth's ``k`` largest weights (ties among zero weights broken by
  the nearest handle), which leaves out no influence at all.

The oracle row bounds what any selection can buy a given predictor: where it is close to the
predictor's own selection, the error is in the weights and a better selection is not the
lever. The default characters are validation ones (seeds from 900,000), in the hard setting
(``--pose contact --detail dense``) where the nearest handles mislead most.

``--real-rigs [FILE ...]`` takes real rigged glTF files instead (by default the five of
``../shared/real_rigs`` that ``evaluate-skin --real-rigs`` scores), each on its artist's
skeleton in the normalized frame, the artist's weights as the truth: features on the welded
mesh and figures over the file's own vertices, as ``evaluate-skin --real-rigs`` computes them.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

HELP = "avg L1 of each skinning predictor behind the geodesic, k-nearest and an oracle selection"

#: The selection rules compared: the skinning model's two (``skinning.model.SELECTIONS``) and
#: the oracle, which selects the joints the ground truth weights.
RULES = ("geodesic", "knn", "oracle")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..zoo.knobs import add_knob_arguments
    from ..zoo.splits import VAL_SEED_START

    parser.add_argument(
        "--checkpoints",
        nargs="+",
        help="skinning checkpoint folders; the first geodesic-aware one gives the geodesic "
        "selection (default: the shipped skinning and skinning_knn)",
    )
    parser.add_argument(
        "--zoo-seed-start",
        type=int,
        default=VAL_SEED_START,
        help=f"first zoo seed (default {VAL_SEED_START:,}: the validation split)",
    )
    parser.add_argument("--count", type=int, default=16, help="characters (default 16)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--json", dest="json_out", help="write the figures here")
    parser.add_argument(
        "--real-rigs",
        type=Path,
        nargs="*",
        default=None,
        metavar="FILE",
        help="real rigged glTF files instead of zoo characters, the artists' weights as the "
        "truth (no files: the real rigs evaluate-skin --real-rigs scores). The zoo options "
        "are not used",
    )
    add_knob_arguments(parser)
    parser.set_defaults(pose="contact", detail="dense")


def zoo_cases(args: argparse.Namespace, resolution: int, heat: bool = False):
    """``(features, truth, index)`` of each zoo character the arguments name: the features
    of its V vertices (with bone heat when ``heat``), its (V, J) weights, and
    ``index = arange(V)``."""
    from ..skinning.features import compute_features
    from ..zoo import character_specs, make_character

    for family, seed in character_specs(args.count, args.zoo_seed_start):
        ch = make_character(family, seed, args.pose, args.detail, args.shape)
        index = np.arange(ch.n_vertices)
        yield compute_features(ch, resolution, heat), ch.weights, index


def real_rig_cases(paths, resolution: int, heat: bool = False):
    """``(features, truth, index)`` of each rigged file: the features of its welded
    mesh (U vertices, :func:`~autoconnect_lite.skinning.welded_features`, with bone heat
    when ``heat``), the artist's
    (V, J) weights over the file's V vertices, and the (V,) welded vertex of each."""
    from ..io import load_character
    from ..skinning.predict import welded_features

    for path in paths:
        artist, _ = load_character(path).normalized()
        features, index = welded_features(artist.mesh, artist.skeleton, resolution, heat)
        yield features, artist.weights, index


def oracle_selection(gt: np.ndarray, distances: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` joints of each vertex with the largest ground-truth weights.

    Parameters
    ----------
    gt : (V, J) array
        Ground-truth weights.
    distances : (V, J) array
        Vertex-to-handle distances; among equal weights (the zeros) the nearest come first.
    k : int
        Joints per vertex (at most J).

    Returns
    -------
    (V, min(k, J)) int64 array, the largest weight first
    """
    gt, distances = np.asarray(gt), np.asarray(distances)
    if gt.shape != distances.shape or gt.ndim != 2:
        raise ValueError(
            f"gt and distances must be one (V, J) shape, got {gt.shape}, {distances.shape}"
        )
    order = np.lexsort((distances, -gt), axis=1)  # the last key sorts first
    return order[:, : min(k, gt.shape[1])].astype(np.int64)


def run(args: argparse.Namespace) -> int:
    import torch
    from tqdm.auto import tqdm

    from ..paths import REAL_RIGS, checkpoint_dir, real_rig_files
    from ..skinning.checkpoint import load_skinning_model
    from ..skinning.evaluation import binding_error
    from ..skinning.metrics import avg_l1
    from ..skinning.model import top_k_joints

    if args.count < 1:
        raise SystemExit(f"error: --count must be >= 1, got {args.count}")
    torch.set_num_threads(max(1, args.threads))
    paths = [
        Path(p)
        for p in args.checkpoints or (checkpoint_dir("skinning"), checkpoint_dir("skinning_knn"))
    ]
    models = {p.name: load_skinning_model(p) for p in paths}
    geodesic = next((m for m in models.values() if m.config.selection == "geodesic"), None)
    if geodesic is None:
        raise SystemExit(
            "error: --checkpoints needs a geodesic-aware one (its selection makes a row)"
        )
    if len({(m.config.resolution, m.config.k) for m in models.values()}) > 1:
        raise SystemExit("error: the checkpoints differ in voxel resolution or k")
    k, resolution = geodesic.config.k, geodesic.config.resolution
    heat = any(m.config.heat_prior for m in models.values())
    if args.real_rigs is None:
        cases, n = zoo_cases(args, resolution, heat), args.count
        where = (
            f"{args.count} zoo characters (seeds from {args.zoo_seed_start:,}; pose "
            f"{args.pose}, detail {args.detail}, shape {args.shape})"
        )
    else:
        files, shown = real_rig_files(args.real_rigs, REAL_RIGS, "benchmarks the selections on")
        cases, n = real_rig_cases(files, resolution, heat), len(files)
        where = f"{len(files)} real rigs ({', '.join(shown)}), the artists' weights"
    l1 = {(name, rule): [] for name in models for rule in RULES}
    lost = {rule: [] for rule in RULES}
    t0 = time.perf_counter()
    for f, truth, index in tqdm(cases, total=n, desc="bench selection"):
        # selections and weights are the welded vertices' (the first copy of each gives its
        # truth: seam copies share their weights); scored over the file's own vertices
        welded_truth = truth[np.unique(index, return_index=True)[1]]
        own_weights, by_geodesic = geodesic.predict(f)
        chosen = {
            "geodesic": by_geodesic,
            "knn": top_k_joints(f.euclidean(), k, largest=False),
            "oracle": oracle_selection(welded_truth, f.euclidean(), k),
        }
        for rule, sel in chosen.items():
            lost[rule].append(binding_error(sel[index], truth))
            for name, model in models.items():
                if model is geodesic and rule == "geodesic":
                    w = own_weights  # its own selection: the prediction above
                else:
                    w, _ = model.predict(f, selected=sel)
                l1[name, rule].append(avg_l1(w[index], truth))
    seconds = time.perf_counter() - t0
    print(f"{where}; k = {k}; {seconds:.0f} s")
    print(
        "share of ground-truth influences each selection leaves out: "
        + ", ".join(f"{rule} {np.mean(lost[rule]):.2%}" for rule in RULES)
    )
    print("mean avg L1 of each weight predictor (rows) behind each selection (columns):")
    print("| predictor | " + " | ".join(RULES) + " |")
    print("|---|" + "---:|" * len(RULES))
    figures = {}
    for name, model in models.items():
        row = {rule: float(np.mean(l1[name, rule])) for rule in RULES}
        figures[name] = {"selection": model.config.selection, "avg_l1": row}
        print(
            f"| {name} ({model.config.selection}) | "
            + " | ".join(f"{row[r]:.4f}" for r in RULES)
            + " |"
        )
    if args.json_out:
        if args.real_rigs is None:
            source = {
                "zoo_seed_start": args.zoo_seed_start,
                "count": args.count,
                "pose": args.pose,
                "detail": args.detail,
                "shape": args.shape,
            }
        else:
            source = {"real_rigs": shown}
        out = {
            **source,
            "k": k,
            "seconds": round(seconds, 1),
            "binding_error": {rule: float(np.mean(lost[rule])) for rule in RULES},
            "predictors": figures,
        }
        Path(args.json_out).write_text(json.dumps(out, indent=2) + "\n")
    return 0
