"""``autoconnect-lite bench zoo``: characters per second, overall and per family.

Generates ``--count`` characters of every family (seeds ``--seed-start …``), timing each
with ``time.perf_counter``, and prints characters per second per family and overall, with
the mean vertex and joint counts and the share of the time spent meshing. With
``--workers N`` the same characters are also made by N worker processes, which is how a
dataset builder on a multi-core machine would use the zoo. ``--shape varied`` times the
varied zoo (stylized proportions, surfaces of separate pieces).
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

HELP = "zoo characters per second, overall and per family, with mean V and J"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--count", type=int, default=10, help="characters per family")
    parser.add_argument("--seed-start", type=int, default=0, help="first seed")
    parser.add_argument(
        "--workers", type=int, default=1, help="also time generation with this many processes (> 1)"
    )
    from ..zoo.knobs import add_shape_argument

    add_shape_argument(parser)


def _make(job):
    from ..zoo import make_character

    family, seed, shape = job
    c = make_character(family, seed, shape=shape)
    return c.n_vertices, c.skeleton.n_joints


def run(args: argparse.Namespace) -> int:
    from ..zoo import FAMILIES, make_character

    if args.count < 1 or args.workers < 1 or args.seed_start < 0:
        raise ValueError("--count and --workers must be >= 1 and --seed-start >= 0")
    make_character(FAMILIES[0], args.seed_start, shape=args.shape)  # warm-up: imports, caches
    print(f"{'family':<11}{'chars/s':>9}{'ms/char':>9}{'mean V':>9}{'mean J':>8}")
    total_t, all_v, all_j = 0.0, [], []
    for family in FAMILIES:
        times, vs, js = [], [], []
        for seed in range(args.seed_start, args.seed_start + args.count):
            t = time.perf_counter()
            c = make_character(family, seed, shape=args.shape)
            times.append(time.perf_counter() - t)
            vs.append(c.n_vertices)
            js.append(c.skeleton.n_joints)
        total_t += sum(times)
        all_v += vs
        all_j += js
        print(
            f"{family:<11}{len(times) / sum(times):>9.1f}{1000 * np.mean(times):>9.1f}"
            f"{np.mean(vs):>9.0f}{np.mean(js):>8.1f}"
        )
    n = len(all_v)
    print(
        f"{'overall':<11}{n / total_t:>9.1f}{1000 * total_t / n:>9.1f}"
        f"{np.mean(all_v):>9.0f}{np.mean(all_j):>8.1f}"
    )
    if args.workers > 1:
        jobs = [
            (f, s, args.shape)
            for f in FAMILIES
            for s in range(args.seed_start, args.seed_start + args.count)
        ]
        t = time.perf_counter()
        with ProcessPoolExecutor(args.workers) as pool:
            list(pool.map(_make, jobs, chunksize=4))
        dt = time.perf_counter() - t
        print(
            f"{args.workers} workers: {len(jobs) / dt:.1f} characters/s "
            f"({len(jobs)} characters in {dt:.1f} s, process start-up included)"
        )
    return 0
