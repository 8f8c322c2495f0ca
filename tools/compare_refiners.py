"""Two learned joint refiners on the same decoded skeletons of one RigFormer, paired.

    python tools/compare_refiners.py --checkpoint data_samples/checkpoints/rigformer_shape \
        --refiners data_samples/checkpoints/joint_refiner data_samples/checkpoints/joint_refiner_shape \
        --zoo-seed-start 900000 --count 128 --json OUT.json

``compare-rigs --refine ...`` refines each model with its own refiner
(``pretrain.joint_refiner.refiner_for``); this asks the other question, which refiner to ship
for a model: the zoo characters are decoded once (greedy, grammar-constrained, as
``evaluate-rig`` does), then scored with the model's own joints (``none``), centred
(``center``) and under each refiner (``learned``), and every change against the first refiner
and against the centring is a paired bootstrap over the characters (95 %, 10,000 resamples).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

KEYS = ("cd_j2j", "cd_j2b", "total", "r_ted", "outside_rate")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, required=True, help="the RigFormer folder")
    parser.add_argument("--refiners", type=Path, nargs=2, required=True, help="two refiner folders")
    parser.add_argument("--zoo-seed-start", type=int, default=900_000)
    parser.add_argument("--count", type=int, default=128)
    parser.add_argument("--json", type=Path, help="write the means and the changes here")
    args = parser.parse_args()

    from autoconnect_lite.model import load_checkpoint
    from autoconnect_lite.paths import shown_path
    from autoconnect_lite.pretrain.joint_refiner import load_refiner
    from autoconnect_lite.pretrain.sample import evaluate_refinements_on_zoo
    from autoconnect_lite.scoring.reports import paired_change

    model = load_checkpoint(args.checkpoint)
    first, second = (folder.name for folder in args.refiners)
    if first == second:
        parser.error("give two refiner folders with different names")
    reports = {}
    for folder in args.refiners:
        stages = evaluate_refinements_on_zoo(
            model,
            args.zoo_seed_start,
            args.count,
            ("none", "center", "learned"),
            progress=False,
            refiner=load_refiner(folder),
        )
        reports.setdefault("none", stages["none"][0])
        reports.setdefault("center", stages["center"][0])
        reports[folder.name] = stages["learned"][0]
    pairs = [(first, second), ("center", first), ("center", second), ("none", second)]
    result = {
        "checkpoint": shown_path(args.checkpoint),
        "refiners": [shown_path(folder) for folder in args.refiners],
        "characters": {"seed_start": args.zoo_seed_start, "count": args.count},
        "means": {name: {k: report.means()[k] for k in KEYS} for name, report in reports.items()},
        "changes": {
            f"{b} - {a}": {k: paired_change(reports[a], reports[b], key=k) for k in KEYS}
            for a, b in pairs
        },
    }
    for name, means in result["means"].items():
        print(f"{name:<24}" + "  ".join(f"{k} {v:.4f}" for k, v in means.items()))
    for name, change in result["changes"].items():
        c = change["cd_j2j"]
        print(
            f"{name}: cd_j2j {c['mean_change']:+.5f} (95 % CI {c['low']:+.5f} .. {c['high']:+.5f})"
        )
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
