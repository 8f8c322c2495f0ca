"""How much ``rig --facing search`` buys on zoo characters turned about the vertical.

    python tools/facing_val.py [--count 128] [--shape base] [--json FILE]

For each validation character (seeds from 900,000, the eight families in turn) the RigFormer
``rig`` uses reads its surface points at each quarter turn about z
(:func:`autoconnect_lite.rigging.facing.most_likely_turn`: the greedy skeleton of each turn and
its mean log-probability per token). Each greedy skeleton, turned back, is scored against the
character's own (CD-J2J, the model's own joints, normalized frame), which gives:

- *given*, the character as the zoo faces it (turn 0);
- *given, turned*: the mean over the four turns, i.e. a character that arrives turned by a
  random quarter turn and is read as it comes;
- *search*: the skeleton of the most likely turn, which is the same whichever way the
  character arrived.

It prints the means with paired 95 % bootstrap intervals (``scoring.reports.paired_change``), per
family, and writes them with every row.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from autoconnect_lite.character import normalize
from autoconnect_lite.metrics import cd_j2j
from autoconnect_lite.model import load_checkpoint
from autoconnect_lite.paths import checkpoint_dir
from autoconnect_lite.pretrain.sample import (
    decode_prediction,
    shape_points,
)
from autoconnect_lite.rigging import DEFAULT_RIGFORMER
from autoconnect_lite.rigging.facing import QUARTER_TURNS, most_likely_turn, turn_skeleton
from autoconnect_lite.scoring.reports import paired_change
from autoconnect_lite.tokenizer import make_tokenizer
from autoconnect_lite.zoo import FAMILIES, make_character
from autoconnect_lite.zoo.splits import VAL_SEED_START


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=128)
    parser.add_argument("--shape", default="base")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    model = load_checkpoint(checkpoint_dir(DEFAULT_RIGFORMER))
    tokenizer = make_tokenizer(model.config.tokenizer, model.config.bits)
    rows = []
    for i in range(args.count):
        family, seed = FAMILIES[i % len(FAMILIES)], VAL_SEED_START + i
        character = make_character(family, seed, shape=args.shape)
        mesh, truth, _ = normalize(character.mesh, character.skeleton)
        points = shape_points(mesh, model.config.n_points, 0)
        k, sequences, scores = most_likely_turn(model, points)
        cds = []
        for turn, seq in zip(QUARTER_TURNS, sequences, strict=True):
            skeleton = decode_prediction(seq, tokenizer).skeleton
            back = turn_skeleton(skeleton, -turn)
            cds.append(float(cd_j2j(back, truth)))
        rows.append(
            {"family": family, "seed": seed, "turn": k, "scores": scores.tolist(), "cd_j2j": cds}
        )
        print(f"{i + 1}/{args.count} {family} {seed}: turn {k}", file=sys.stderr)
    cd = np.array([r["cd_j2j"] for r in rows])
    picked = np.array([r["turn"] for r in rows])
    search = cd[np.arange(len(cd)), picked]
    summary = {
        "count": len(rows),
        "shape": args.shape,
        "checkpoint": f"data_samples/checkpoints/{DEFAULT_RIGFORMER}",
        "own_turn_kept": float(np.mean(picked == 0)),
        "given": float(cd[:, 0].mean()),
        "given_turned": float(cd.mean(axis=1).mean()),
        "search": float(search.mean()),
        "search_minus_given": paired_change(cd[:, 0], search),
        "search_minus_given_turned": paired_change(cd.mean(axis=1), search),
        "families": {
            f: {
                "turns_kept": np.bincount(picked[m], minlength=4).tolist(),
                "given": float(cd[m, 0].mean()),
                "given_turned": float(cd[m].mean()),
                "search": float(search[m].mean()),
            }
            for f in FAMILIES
            if (m := np.array([r["family"] == f for r in rows])).any()
        },
    }
    print(json.dumps(summary, indent=2))
    if args.json:
        args.json.write_text(json.dumps({**summary, "rows": rows}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
