"""``autoconnect-lite bench rig``: seconds to rig a ~10k-vertex mesh end to end, per stage.

The mesh is a zoo test-split character, subdivided until it has at least ``--vertices``
vertices and decimated back to that many, written as an OBJ; :func:`rig_mesh` then rigs the
file (loading it included) with the shipped checkpoints. Each stage's seconds are the
median over ``--repeats`` runs. Process start-up (importing torch) is not included.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from ..zoo.splits import TEST_SEED_START

HELP = "seconds to rig a ~10k-vertex mesh end to end, per stage"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--vertices", type=int, default=10_000, help="vertices of the mesh")
    parser.add_argument("--family", default="quadruped", help="zoo family of the mesh")
    parser.add_argument("--seed", type=int, default=TEST_SEED_START, help="zoo seed (test split)")
    parser.add_argument("--candidates", type=int, default=4, help="skeleton candidates")
    parser.add_argument("--repeats", type=int, default=3, help="runs; the median is reported")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads while rigging")


def benchmark_mesh(family: str, seed: int, vertices: int):
    """A zoo character's mesh with about ``vertices`` vertices (subdivided, then decimated)."""
    from ..rigging import prepare_mesh
    from ..zoo import make_character

    mesh = make_character(family, seed).mesh
    while len(mesh.vertices) < vertices:
        mesh = mesh.subdivide()
    mesh, _ = prepare_mesh(mesh, max_vertices=vertices)
    return mesh


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..rigging import RIG_STAGES, RigOptions, rig_mesh

    if args.repeats < 1:
        raise ValueError(f"--repeats must be at least 1, got {args.repeats}")
    if args.vertices < 100:
        raise ValueError(f"--vertices must be at least 100, got {args.vertices}")
    mesh = benchmark_mesh(args.family, args.seed, args.vertices)
    options = RigOptions(
        candidates=args.candidates, max_vertices=max(args.vertices, 100), threads=args.threads
    )
    runs = []
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{args.family}_{args.seed}.obj"
        mesh.export(path)
        for _ in range(args.repeats):
            result = rig_mesh(path, options, progress=False)
            runs.append(result.seconds)
    median = {s: float(np.median([r[s] for r in runs])) for s in RIG_STAGES}
    totals = [sum(r.values()) for r in runs]
    ch = result.character
    print(
        f"rig {args.family}/{args.seed}: {ch.n_vertices} vertices, {len(ch.mesh.faces)} faces, "
        f"{ch.skeleton.n_joints} joints, {args.candidates} candidates, "
        f"torch threads {args.threads}, {args.repeats} run(s)"
    )
    width = max(len(s) for s in RIG_STAGES)
    for s in RIG_STAGES:
        print(f"  {s:<{width}}  {median[s]:7.3f} s")
    print(
        f"  {'total':<{width}}  {float(np.median(totals)):7.3f} s (median; "
        f"min {min(totals):.3f}, max {max(totals):.3f})"
    )
    return 0
