"""``autoconnect-lite bench tokenizer``: tokenizer speed and the sequence-length table.

Builds ``--count`` zoo characters (families in turn, seeds from ``--seed-start``; only
their skeletons are used, nothing is trained), then prints

- skeletons encoded and decoded per second, for Auto-Connect and each baseline (encoding
  starts from a fresh :class:`~autoconnect_lite.Skeleton`, so the child order is computed
  inside the timing; baselines decode with their repair report);
- grammar steps per second (one ``allowed_mask()`` and one ``feed()`` per token, while
  replaying every encoded sequence) and batched encoding into padded tensors;
- mean tokens per skeleton for each scheme and the ratio to MagicArticulate, next to the
  paper's Table 3 (MagicArticulate 201.00, UniRig 140.26, Auto-Connect 142.01 tokens on
  Articulation-XL2.0).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from ..skeleton import Skeleton
from ..tokenizer import (
    AutoConnectGrammar,
    AutoConnectTokenizer,
    ChainTokenizer,
    MagicHierTokenizer,
    MagicSpatialTokenizer,
)
from ..tokenizer.baselines import PAPER_TABLE3, length_table, sequence_lengths

HELP = "tokenizer speed (encode, decode, grammar steps) and the sequence-length table on the zoo"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--count", type=int, default=1000, help="zoo characters (1000)")
    parser.add_argument("--seed-start", type=int, default=0, help="first zoo seed (0)")
    parser.add_argument("--bits", type=int, default=7, help="bits per coordinate (7)")


def zoo_skeletons(count: int, seed_start: int = 0) -> list:
    """Skeletons of ``count`` zoo characters: family ``i % 8`` with seed
    ``seed_start + i // 8`` for character ``i``."""
    from ..zoo import FAMILIES, make_character

    out = []
    for i in tqdm(range(count), desc="zoo characters", leave=False):
        family = FAMILIES[i % len(FAMILIES)]
        out.append(make_character(family, seed_start + i // len(FAMILIES)).skeleton)
    return out


def _rate(fn, items) -> float:
    """Items per second of ``fn`` applied to every item (CPU time of this process)."""
    start = time.process_time()
    for item in items:
        fn(item)
    return len(items) / max(time.process_time() - start, 1e-9)


def _grammar_steps(tok: AutoConnectTokenizer, sequences) -> float:
    start, steps = time.process_time(), 0
    for seq in sequences:
        g = AutoConnectGrammar(tok)
        for t in seq:
            g.allowed_mask()
            g.feed(t)
        steps += len(seq)
    return steps / max(time.process_time() - start, 1e-9)


def run(args: argparse.Namespace) -> int:
    if args.count < 1:
        raise ValueError("--count must be at least 1")
    skeletons = zoo_skeletons(args.count, args.seed_start)
    joints = np.array([s.n_joints for s in skeletons])
    print(
        f"{len(skeletons)} zoo characters, seeds {args.seed_start}+, "
        f"{joints.mean():.1f} joints on average ({joints.min()}–{joints.max()})"
    )

    print("\nspeed (CPU time, one core)")
    ac = AutoConnectTokenizer(args.bits)
    for tok in (
        ac,
        MagicHierTokenizer(args.bits),
        MagicSpatialTokenizer(args.bits),
        ChainTokenizer(args.bits),
    ):
        seqs = [tok.encode(s) for s in skeletons]
        decode = getattr(tok, "decode_with_report", tok.decode)
        # fresh copies: the child order a Skeleton caches is computed inside the timing
        fresh = [Skeleton(s.joints, s.parents, s.names) for s in skeletons]
        print(
            f"  {type(tok).__name__:<22s} encode {_rate(tok.encode, fresh):8.0f} skeletons/s"
            f"   decode {_rate(decode, seqs):8.0f} skeletons/s"
        )
    seqs = [ac.encode(s) for s in skeletons]
    print(f"  grammar: {_grammar_steps(ac, seqs):,.0f} steps/s (allowed_mask + feed per token)")
    batches = [skeletons[i : i + 64] for i in range(0, len(skeletons), 64)]
    start = time.process_time()
    for b in batches:
        ac.batch_encode(b)
    rate = len(skeletons) / max(time.process_time() - start, 1e-9)
    print(f"  batch_encode (64 per batch): {rate:,.0f} skeletons/s")

    print("\nmean tokens per skeleton (ratio to MagicArticulate)")
    for name, mean, ratio in length_table(sequence_lengths(skeletons, args.bits)):
        print(f"  {name:<16s} {mean:7.2f}   {ratio:5.3f}")
    magic = PAPER_TABLE3["MagicArticulate"]
    print(
        "paper Table 3 (Articulation-XL2.0): "
        + ", ".join(f"{k} {v:.2f} ({v / magic:.3f})" for k, v in PAPER_TABLE3.items())
    )
    return 0
