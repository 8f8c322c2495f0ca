"""Dragons: a four-legged body with bat-like wings, a long neck, a long tail and horns.

The body comes from :func:`.quadruped.four_legged_body` (so the legs, tail and head poses
vary as a quadruped's); on top, two membrane wings whose three finger bones spread out or
fold against the flanks (near contact), and one or two pairs of horns.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, Y, Z, unit
from ..dense import chains
from ..proportions import BASE, Proportions
from .parts import limb, membrane, panel
from .quadruped import four_legged_body


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A dragon; with ``dense`` also a quadruped's dense details and spikes along
    the back and tail; ``proportions`` scale a quadruped's parameters and the wing span
    (``arms``)."""
    b = RigBuilder()
    joints = four_legged_body(
        b,
        rng,
        tail_joints=int(rng.integers(5, 12)),
        neck_joints=int(rng.integers(3, 7)),
        dense=dense,
        proportions=proportions,
    )
    chest, h = joints["chest"], joints["head"]
    folded = rng.random() < 0.45
    span = rng.uniform(0.6, 1.2) * proportions.arms
    r = rng.uniform(0.02, 0.03)
    for side, s in (("l", 1.0), ("r", -1.0)):
        start = b.position(chest) + np.array([s * 0.1, 0.05, 0.12])
        if folded:
            arm = [unit([s * 0.4, 0.3, 0.5]), unit([s * 0.2, 1.0, -0.3])]
            fingers = [unit([s * 0.15, 1.0, -0.4 - 0.3 * k]) for k in range(3)]
        else:
            lift = rng.uniform(0.0, 1.2)
            arm = [unit([s, 0.1, lift]), unit([s, -0.2, lift * 0.6])]
            fingers = [unit([s, 0.3 + 0.7 * k, lift * 0.2 - 0.3 * k]) for k in range(3)]
        w = limb(
            b,
            [f"wing_{side}_1", f"wing_{side}_2", f"wing_{side}_3"],
            chest,
            start,
            arm,
            span * np.array([0.25, 0.3]),
            [r * 1.5, r * 1.2, r],
        )
        wrist = w[-1]
        edge, edge_owner = b.position(w[1]), w[1]  # the membrane's leading edge so far
        for k, d in enumerate(fingers):
            finger = span * rng.uniform(0.45, 0.7)
            tip = limb(
                b,
                [f"wing_{side}_finger{k + 1}_1", f"wing_{side}_finger{k + 1}_2"],
                wrist,
                b.position(wrist) + 0.35 * finger * d,
                [d],
                [0.65 * finger],
                [r * 0.8, r * 0.4],
            )
            membrane(b, (edge_owner, tip[0]), b.position(wrist), edge, b.position(tip[1]), r * 0.5)
            edge, edge_owner = b.position(tip[1]), tip[0]
        # the last panel reaches back to the flank
        flank = b.position(joints["hips"]) + np.array([s * 0.12, -0.1, 0.05])
        membrane(b, (edge_owner, edge_owner), b.position(wrist), edge, flank, r * 0.5)
        panel(b, w[0], b.position(w[0]), b.position(wrist), span * 0.15, r * 0.5, Y - 0.5 * Z)
    for pair in range(int(rng.integers(1, 3))):
        for side, s in (("l", 1.0), ("r", -1.0)):
            offset = np.array([s * 0.035, -0.03 - 0.04 * pair, 0.05]) * proportions.head
            base = b.position(h) + offset
            d = unit([s * rng.uniform(0.1, 0.6), rng.uniform(0.5, 1.5), rng.uniform(0.3, 1.0)])
            limb(
                b,
                [f"horn_{side}{pair + 1}_1", f"horn_{side}{pair + 1}_2"],
                h,
                base,
                [d],
                [rng.uniform(0.06, 0.16) * proportions.head],
                [0.02, 0.006],
                connect=False,
            )
    if dense is not None:  # spikes along the spine and the tail
        spine = [i for i, n in enumerate(b.names) if n.startswith(("spine_", "tail_"))]
        for k, j in enumerate(spine[:-1]):
            base = b.position(j) + Z * 0.06
            chains(
                b,
                j,
                [base],
                [[0.0, 1.0, 1.2]],
                dense.uniform(0.04, 0.08),
                1,
                0.015,
                0.006,
                f"spike_{k + 1}_",
            )
    return b
