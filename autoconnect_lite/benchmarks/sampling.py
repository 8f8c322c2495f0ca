"""``autoconnect-lite bench sampling``: generation speed with and without the KV cache.

Prints tokens/s of constrained greedy decoding for a batch of candidates, once with the
key/value cache (one new position per step) and once re-running the whole prefix each
step, and checks that both write the same tokens.
"""

from __future__ import annotations

import argparse
import time

from ..zoo.splits import TEST_SEED_START

HELP = "tokens/s of RigFormer sampling with and without the KV cache"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--checkpoint",
        help="checkpoint folder (default: rig's, data_samples/checkpoints/rigformer_shape)",
    )
    parser.add_argument("--candidates", type=int, default=4, help="sequences in the batch")
    parser.add_argument("--max-length", type=int, default=160, help="tokens per sequence")
    parser.add_argument("--seed", type=int, default=TEST_SEED_START, help="zoo seed of the shape")


def run(args: argparse.Namespace) -> int:
    from ..model import load_checkpoint
    from ..paths import checkpoint_dir
    from ..pretrain.sample import SamplingOptions, generate, shape_points
    from ..rigging.pipeline import DEFAULT_RIGFORMER
    from ..zoo import FAMILIES, make_character

    model = load_checkpoint(args.checkpoint or checkpoint_dir(DEFAULT_RIGFORMER))
    ch = make_character(FAMILIES[0], args.seed)
    pts = shape_points(ch.mesh, model.config.n_points, args.seed)
    results = {}
    for cache in (True, False):
        opts = SamplingOptions(use_cache=cache, max_length=args.max_length)
        t0 = time.perf_counter()
        seqs = generate(model, pts, args.candidates, opts)
        dt = time.perf_counter() - t0
        n = sum(len(s) - 1 for s in seqs)  # generated tokens (BOS is given)
        results[cache] = seqs
        print(
            f"kv cache {'on ' if cache else 'off'}: {n} tokens in {dt:.2f} s = "
            f"{n / dt:,.0f} tokens/s ({args.candidates} candidates, "
            f"{model.config.name} preset, {model.n_parameters():,} parameters)"
        )
    same = results[True] == results[False]
    print(f"same tokens with and without the cache: {same}")
    return 0 if same else 1
