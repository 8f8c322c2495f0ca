"""``autoconnect-lite bench reward``: topology-aware rewards per second, single and batched.

The ground truth is a random branching 50-joint skeleton (limbs grown as chains from a
spine); the candidates are copies with jittered joints, re-attached bones, dropped
branches and extra joints, so that nearly every candidate has its own tree shape. "Single"
calls :func:`~autoconnect_lite.reward.topology_reward` per candidate (the ground truth is
prepared each time); "batched" scores them all with one
:class:`~autoconnect_lite.reward.RewardModel`. The time spent in the tree edit distance
(``zss``) is shown separately because it dominates. Last, the batched cost per reward on
one character of each zoo family.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ..scoring import metrics, perturb
from ..scoring.reward import RewardModel, topology_reward
from ..skeleton import Skeleton
from ..zoo import FAMILIES, make_character

HELP = "topology-aware rewards per second for 50-joint skeletons, single and batched"


def random_skeleton(n_joints: int, rng: np.random.Generator) -> Skeleton:
    """A branching skeleton of ``n_joints`` joints inside the unit cube: chains of 3–6
    joints grown from random earlier joints, bones 0.04–0.1 long."""
    joints = [np.zeros(3)]
    parents = [-1]
    while len(joints) < n_joints:
        start = int(rng.integers(0, len(joints)))
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        for _ in range(int(rng.integers(3, 7))):
            if len(joints) == n_joints:
                break
            step = direction + 0.3 * rng.normal(size=3)
            step *= rng.uniform(0.04, 0.1) / np.linalg.norm(step)
            joints.append(np.clip(joints[start] + step, -0.5, 0.5))
            parents.append(start)
            start = len(joints) - 1
    return Skeleton(np.asarray(joints), parents)


def perturbed(gt: Skeleton, rng: np.random.Generator) -> Skeleton:
    """A plausible wrong prediction: jittered joints, 1–3 bones re-attached to other
    joints, half the time a dropped branch, 0–3 spurious joints."""
    out = perturb.jitter(gt, 0.01, rng)
    for _ in range(int(rng.integers(1, 4))):
        child = int(rng.choice([j for j in range(out.n_joints) if j != out.root]))
        banned = set(out.subtree(child).tolist())
        parent = int(rng.choice([j for j in range(out.n_joints) if j not in banned]))
        out = perturb.reattach(out, child, parent)
    if rng.random() < 0.5 and out.n_joints > 2:
        non_root = [j for j in range(out.n_joints) if j != out.root]
        out = perturb.drop_branch(out, int(rng.choice(non_root)))
    return perturb.add_spurious(out, int(rng.integers(0, 4)), rng, offset=0.05)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--joints", type=int, default=50, help="joints per skeleton (50)")
    parser.add_argument("--candidates", type=int, default=40, help="candidates scored (40)")
    parser.add_argument("--seed", type=int, default=0, help="random seed and zoo seed (0)")
    parser.add_argument(
        "--zoo-candidates",
        type=int,
        default=8,
        help="candidates per zoo family (8; 0 skips the zoo part)",
    )


def _timed(fn):
    """(result, wall seconds, CPU seconds of this process) of ``fn()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def _line(label: str, n: int, wall: float, cpu: float) -> str:
    return (
        f"  {label:<44s} {n / cpu:7.1f} rewards/s CPU ({1000 * cpu / n:5.1f} ms each), "
        f"{n / wall:7.1f}/s wall"
    )


def run(args: argparse.Namespace) -> int:
    if args.joints < 2 or args.candidates < 1 or args.zoo_candidates < 0:
        raise ValueError("need --joints >= 2, --candidates >= 1 and --zoo-candidates >= 0")
    rng = np.random.default_rng(args.seed)
    gt = random_skeleton(args.joints, rng)
    distinct = [perturbed(gt, rng) for _ in range(args.candidates)]
    # DPO-like: a few hierarchies, each sampled with slightly different positions
    bases = [perturbed(gt, rng) for _ in range(max(1, args.candidates // 10))]
    repeated = []
    for i in range(args.candidates):
        base = bases[i % len(bases)]
        repeated.append(base.with_joints(base.joints + rng.normal(0, 1e-4, base.joints.shape)))
    n = args.candidates

    def shapes(cands):
        return len({metrics.SkeletonGeometry(c).shape for c in cands})

    print(
        f"reward benchmark: ground truth of {args.joints} joints, {n} candidates per set "
        "(CPU time is this process's; wall time depends on the machine's load)"
    )
    for name, cands in (("distinct shapes", distinct), ("repeated shapes", repeated)):
        single, w1, c1 = _timed(lambda cands=cands: [topology_reward(c, gt).total for c in cands])
        batched, w2, c2 = _timed(lambda cands=cands: RewardModel(gt).totals(cands))
        if not np.allclose(single, batched, atol=1e-12, rtol=0):
            raise RuntimeError("batched rewards differ from single rewards")
        g = metrics.SkeletonGeometry(gt)
        _, _, c3 = _timed(
            lambda g=g, cands=cands: [metrics.tree_edit_distance(c, g) for c in cands]
        )
        print(
            f" {name}: {shapes(cands)} tree shapes among {n}, mean total reward "
            f"{np.mean(batched):.3f}"
        )
        print(_line("single  (topology_reward per candidate)", n, w1, c1))
        print(_line("batched (one RewardModel for the gt)", n, w2, c2))
        print(
            f"  {'tree edit distance (zss) alone':<44s} {1000 * c3 / n:5.1f} ms each "
            f"({100 * c3 / c1:.0f}% of single)"
        )
    if args.zoo_candidates == 0:
        return 0
    print(f" zoo skeletons ({args.zoo_candidates} perturbed candidates each, batched):")
    for family in FAMILIES:
        gt = make_character(family, args.seed).skeleton
        cands = [perturbed(gt, rng) for _ in range(args.zoo_candidates)]
        _, _, cpu = _timed(lambda gt=gt, cands=cands: RewardModel(gt).score_many(cands))
        print(
            f"  {family:<10s} {gt.n_joints:3d} joints, {gt.n_levels:2d} levels: "
            f"{1000 * cpu / len(cands):6.1f} ms CPU per reward"
        )
    return 0
