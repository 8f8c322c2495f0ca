"""``autoconnect-lite bench candidates``: how much the choice among candidates can gain.

``rig`` writes a greedy skeleton and N-1 sampled ones and keeps the one the model finds most
likely per token (:func:`~autoconnect_lite.pretrain.sample.choose_candidate`). This
benchmark measures, on zoo characters with ground truth, the mean CD-J2J (DESIGN §4) of four
ways to choose among the first N of a pool of candidates, for several N:

- ``greedy``: candidate 0, whatever the others are (the evaluation's rule);
- ``model``: the ``rig`` command's rule, the highest mean log-probability per token;
- ``consensus``: the candidate nearest the others, by mean CD-J2J to them (a minimum Bayes
  risk choice under the metric itself; it needs no ground truth either);
- ``oracle``: the candidate nearest the ground truth, which no rule without it can beat.

The oracle bounds what any choice rule can gain at this sampling temperature; where it is
close to greedy, more candidates are not a lever and the error has to come down in training.
The default characters are validation ones (seeds from 900,000), since the figures choose a
recipe.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

HELP = "CD-J2J of greedy, the rig command's, a consensus and an oracle choice among N candidates"

RULES = ("greedy", "model", "consensus", "oracle")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..zoo.splits import VAL_SEED_START

    parser.add_argument(
        "--checkpoint",
        help="checkpoint folder (default: rig's, data_samples/checkpoints/rigformer_shape)",
    )
    parser.add_argument(
        "--zoo-seed-start",
        type=int,
        default=VAL_SEED_START,
        help=f"first zoo seed (default {VAL_SEED_START:,}: the validation split)",
    )
    parser.add_argument("--count", type=int, default=64, help="characters (default 64)")
    parser.add_argument("--shape", choices=("base", "varied"), default="base", help="zoo shape")
    parser.add_argument(
        "--candidates",
        default="1,4,8,16",
        help="comma-separated candidate counts; the pool is the largest (default 1,4,8,16)",
    )
    parser.add_argument("--temperature", type=float, default=1.0, help="of the sampled ones")
    parser.add_argument("--top-p", type=float, default=0.95, help="of the sampled ones")
    parser.add_argument("--batch", type=int, default=8, help="characters per generate call")
    parser.add_argument("--json", dest="json_out", help="write the figures here")


def choose(rule: str, cd_to_truth, log_probs, cd_between) -> int:
    """The candidate a rule keeps.

    Parameters
    ----------
    rule : str
        One of :data:`RULES`.
    cd_to_truth : (K,) float array
        CD-J2J of every candidate to the ground truth (``inf`` where not a valid skeleton).
    log_probs : (K,) float array
        Mean log-probability per token (``-inf`` where not a valid skeleton).
    cd_between : (K, K) float array
        CD-J2J between candidates (``inf`` where either is not valid).

    Returns
    -------
    int
        Index of the kept candidate; 0 when none is valid.
    """
    valid = np.isfinite(log_probs)
    if rule == "greedy" or not valid.any():
        return 0
    if rule == "model":
        return int(np.argmax(log_probs))
    if rule == "oracle":
        return int(np.argmin(cd_to_truth))
    if rule == "consensus":
        if valid.sum() == 1:
            return int(np.argmax(valid))
        between = cd_between[np.ix_(valid, valid)]
        risk = np.full(len(valid), np.inf)
        risk[valid] = between.sum(axis=1) / (valid.sum() - 1)  # the diagonal is 0
        return int(np.argmin(risk))
    raise ValueError(f"rule must be one of {RULES}, got {rule!r}")


def _counts(text: str) -> list[int]:
    try:
        counts = sorted({int(c) for c in text.split(",")})
    except ValueError:
        raise SystemExit(f"error: --candidates must be whole numbers, got {text!r}") from None
    if counts[0] < 1:
        raise SystemExit(f"error: --candidates must be >= 1, got {text!r}")
    return counts


def run(args: argparse.Namespace) -> int:
    from tqdm.auto import tqdm

    from ..model import load_checkpoint
    from ..paths import checkpoint_dir
    from ..pretrain.sample import SamplingOptions, choose_candidate, predict_skeletons, shape_points
    from ..rigging.pipeline import DEFAULT_RIGFORMER
    from ..scoring.metrics import cd_j2j
    from ..zoo import character_specs, make_character

    counts = _counts(args.candidates)
    pool = counts[-1]
    if args.count < 1:
        raise SystemExit(f"error: --count must be >= 1, got {args.count}")
    sampled = SamplingOptions(temperature=args.temperature, top_p=args.top_p)
    model = load_checkpoint(args.checkpoint or checkpoint_dir(DEFAULT_RIGFORMER))
    specs = character_specs(args.count, args.zoo_seed_start)
    chosen_cd = {(n, r): [] for n in counts for r in RULES}
    chosen_ratio = {(n, r): [] for n in counts for r in RULES}
    t0 = time.perf_counter()
    for start in tqdm(range(0, args.count, args.batch), desc="bench candidates"):
        chunk = specs[start : start + args.batch]
        chars = [make_character(f, s, shape=args.shape) for f, s in chunk]
        pts = np.stack(
            [
                shape_points(c.mesh, model.config.n_points, s)
                for c, (_, s) in zip(chars, chunk, strict=True)
            ]
        )
        greedy = predict_skeletons(model, pts, 1, SamplingOptions())
        others = (
            predict_skeletons(model, pts, pool - 1, sampled, args.zoo_seed_start + start)
            if pool > 1
            else []
        )
        for i, ch in enumerate(chars):
            preds = [greedy[i], *others[i * (pool - 1) : (i + 1) * (pool - 1)]]
            skeletons = [p.skeleton if p.valid else None for p in preds]
            if any(s is not None for s in skeletons):
                _, log_probs = choose_candidate(model, pts[i], [p.tokens for p in preds], skeletons)
            else:
                log_probs = np.full(pool, -np.inf)
            truth = np.array([np.inf if s is None else cd_j2j(s, ch.skeleton) for s in skeletons])
            between = np.full((pool, pool), np.inf)
            for a, sa in enumerate(skeletons):
                for b in range(a, pool):
                    if sa is not None and skeletons[b] is not None:
                        between[a, b] = between[b, a] = 0.0 if a == b else cd_j2j(sa, skeletons[b])
            for n in counts:
                for rule in RULES:
                    k = choose(rule, truth[:n], log_probs[:n], between[:n, :n])
                    # an invalid greedy skeleton scores as the evaluation scores it: not at all
                    if skeletons[k] is not None:
                        chosen_cd[n, rule].append(truth[k])
                        chosen_ratio[n, rule].append(skeletons[k].n_joints / ch.skeleton.n_joints)
    seconds = time.perf_counter() - t0
    name = Path(args.checkpoint).name if args.checkpoint else DEFAULT_RIGFORMER
    print(
        f"{name} on {args.count} zoo characters ({args.shape} shape, seeds from "
        f"{args.zoo_seed_start:,}); candidates 1.. sampled at temperature {args.temperature}, "
        f"top-p {args.top_p}; {seconds:.0f} s"
    )
    print("mean CD-J2J (mean predicted / true joints) of the kept candidate:")
    print("| N | " + " | ".join(RULES) + " |")
    print("|---:|" + "---:|" * len(RULES))
    figures = {}
    for n in counts:
        cells = []
        for rule in RULES:
            cd, ratio = np.mean(chosen_cd[n, rule]), np.mean(chosen_ratio[n, rule])
            figures.setdefault(str(n), {})[rule] = {
                "cd_j2j": float(cd),
                "joint_ratio": float(ratio),
                "scored": len(chosen_cd[n, rule]),
            }
            cells.append(f"{cd:.2%} ({ratio:.2f})")
        print(f"| {n} | " + " | ".join(cells) + " |")
    if args.json_out:
        out = {
            "checkpoint": name,
            "zoo_seed_start": args.zoo_seed_start,
            "count": args.count,
            "shape": args.shape,
            "temperature": args.temperature,
            "top_p": args.top_p,
            "seconds": round(seconds, 1),
            "candidates": figures,
        }
        Path(args.json_out).write_text(json.dumps(out, indent=2) + "\n")
    return 0
