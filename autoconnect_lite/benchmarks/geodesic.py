"""``autoconnect-lite bench geodesic``: seconds per vertex-to-handle distance method.

The test case: an elongated icosphere (subdivided 5 times: 10,242 vertices) holding a
random 40-joint tree, the size the issue asks for. Each method runs ``--repeats`` times and
the best time is printed (the CPU is shared, so the minimum is the least noisy figure).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh

HELP = "seconds per distance method (Euclidean, smoothed, volumetric, surface) on a 10k-vertex mesh"


def benchmark_case(n_joints: int = 40, subdivisions: int = 5, seed: int = 0):
    """(mesh, skeleton): a 10k-vertex ellipsoid and a random tree of joints inside it."""
    from ..skeleton import Skeleton

    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    mesh.vertices *= np.array([0.5, 0.2, 0.15])
    rng = np.random.default_rng(seed)
    parents = [-1] + [int(rng.integers(0, i)) for i in range(1, n_joints)]
    joints = rng.uniform(-1, 1, (n_joints, 3)) * np.array([0.4, 0.12, 0.08])
    return mesh, Skeleton(joints, parents)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--joints", type=int, default=40, help="joints of the random tree")
    parser.add_argument(
        "--resolution",
        type=int,
        nargs="+",
        default=[64, 128],
        help="voxel resolutions of the volumetric distance",
    )
    parser.add_argument("--repeats", type=int, default=3, help="runs per method (best is printed)")
    parser.add_argument(
        "--no-surface", action="store_true", help="skip the heat-method surface geodesic"
    )


def run(args: argparse.Namespace) -> int:
    from ..skinning import geodesic

    if args.joints < 2 or args.repeats < 1:
        raise ValueError("--joints must be >= 2 and --repeats >= 1")
    mesh, sk = benchmark_case(args.joints)
    methods = [
        ("euclidean", lambda: geodesic.euclidean_distances(mesh.vertices, sk)),
        ("smoothed_5", lambda: geodesic.smoothed_distances(mesh, sk, 5)),
        ("smoothed_10", lambda: geodesic.smoothed_distances(mesh, sk, 10)),
    ]
    for r in args.resolution:
        methods.append((f"volumetric_{r}", lambda r=r: geodesic.volumetric_distances(mesh, sk, r)))
    if not args.no_surface:
        methods.append(("surface_heat", lambda: geodesic.surface_distances(mesh, sk)))
    print(
        f"mesh: {len(mesh.vertices)} vertices, {len(mesh.faces)} faces; skeleton: {sk.n_joints} joints"
    )
    print(f"{'method':<16}{'seconds':>10}")
    for name, fn in methods:
        best = np.inf
        for _ in range(args.repeats):
            t = time.perf_counter()
            fn()
            best = min(best, time.perf_counter() - t)
        print(f"{name:<16}{best:>10.3f}")
    return 0
