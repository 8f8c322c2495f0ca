"""Octopuses: a mantle over a ring of long tapering tentacles that curl.

Random: mantle size and shape, the number of tentacles (6-8) and of joints per tentacle,
their length and thickness, and the pose: tentacles spread out, hanging down close together
(near contact) or curled at the tips; the mantle tilts.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, X, Z, rotation, unit
from ..dense import chains, subdivide
from ..proportions import BASE, Proportions
from .parts import curled_chain, tapered

ARM_POSES = ("spread", "hanging", "curled")


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """An octopus; with ``dense`` twice the tentacle joints, the web between the arms,
    skin ridges on the mantle, eyes and a siphon; ``proportions`` scale the drawn mantle
    (``head``), tentacle length (``arms``) and thickness (``girth``)."""
    b = RigBuilder()
    n_arms = int(rng.choice([6, 8], p=[0.3, 0.7]))
    n_seg = int(rng.integers(5, 9))  # at most 8 * 9 + 3 = 75 joints
    mantle_r = rng.uniform(0.14, 0.22) * proportions.head
    arm_len = rng.uniform(0.6, 1.1) * proportions.arms
    arm_r = rng.uniform(0.035, 0.055) * proportions.girth
    pose = ARM_POSES[rng.choice(3)]
    tilt = rotation(X, rng.uniform(-0.5, 0.5))

    root = b.joint("body", [0.0, 0.0, 0.0])
    top = tilt @ (Z * mantle_r * rng.uniform(1.4, 2.2))
    m = b.joint("mantle", top * 0.45, root)
    end = b.joint("mantle_end", top, m)
    b.ellipsoid(root, [0, 0, 0], [mantle_r * 0.95, mantle_r * 0.95, mantle_r * 0.7])
    b.ellipsoid(
        m,
        top * 0.55,
        [mantle_r, mantle_r * rng.uniform(0.85, 1.1), np.linalg.norm(top) * 0.55],
        _frame_up(top),
    )
    b.bone(m, end, mantle_r * 0.5, mantle_r * 0.3)

    ring = mantle_r * 0.6
    for i in range(n_arms):
        az = 2 * np.pi * (i + 0.5) / n_arms + rng.normal(scale=0.1)
        out = np.array([np.cos(az), np.sin(az), 0.0])
        start = ring * out - Z * mantle_r * 0.35
        if pose == "spread":
            direction = unit(out + Z * rng.uniform(-0.6, 0.1))
            curl = rng.uniform(-1.0, 2.5)
        elif pose == "hanging":
            direction = unit(0.25 * out - Z)
            curl = rng.uniform(-0.6, 0.6)
        else:
            direction = unit(out - Z * rng.uniform(0.2, 1.0))
            curl = rng.uniform(2.5, 5.0)
        axis = np.cross(out, Z)  # curling up/under towards the body
        pts = curled_chain(
            start, direction, arm_len * rng.uniform(0.85, 1.15), n_seg, curl, -axis, rng, 0.3
        )
        if dense is not None:
            pts = subdivide(pts, 2)
        names = [f"tentacle_{i + 1}_{k + 1}" for k in range(len(pts))]
        b.chain(names, root, pts, tapered(arm_r, arm_r * 0.2, len(pts)))
    if dense is not None:
        # skin ridges (papillae): chains lying along the mantle's meridians
        shell = next(q for q in b.primitives if q.owner == m and hasattr(q, "radii"))
        n_ridge = int(dense.integers(6, 11))
        theta = np.linspace(0.35, 1.75, 4)
        for k, az in enumerate(2 * np.pi * (np.arange(n_ridge) + dense.uniform()) / n_ridge):
            unit_pts = np.stack(
                [np.sin(theta) * np.cos(az), np.sin(theta) * np.sin(az), np.cos(theta)], axis=1
            )
            pts = shell.center + (shell.rotation @ (shell.radii * unit_pts).T).T
            b.chain(
                [f"ridge_{k + 1}_{i + 1}" for i in range(len(pts))],
                m,
                pts,
                np.full(len(pts), arm_r * 0.3),
            )
        starts = [b.position(b.names.index(f"tentacle_{i + 1}_1")) for i in range(n_arms)]
        seconds = [b.position(b.names.index(f"tentacle_{i + 1}_3")) for i in range(n_arms)]
        for i in range(n_arms):  # the web: a chain between each pair of neighbouring arms
            j = (i + 1) % n_arms
            a = 0.5 * (starts[i] + starts[j])
            c = 0.5 * (seconds[i] + seconds[j])
            chains(
                b,
                root,
                [a],
                [c - a],
                1.2 * float(np.linalg.norm(c - a)),
                3,
                arm_r * 0.5,
                arm_r * 0.3,
                f"web_{i + 1}_",
            )
        for side, s in (("l", 1.0), ("r", -1.0)):
            base = tilt @ np.array([s * mantle_r * 0.8, -mantle_r * 0.3, mantle_r * 0.3])
            chains(
                b,
                m,
                [base],
                [tilt @ np.array([s, -0.5, 0.2])],
                mantle_r * 0.3,
                1,
                arm_r * 0.7,
                arm_r * 0.5,
                f"eye_{side}",
            )
        chains(
            b,
            root,
            [np.array([0.0, mantle_r * 0.8, -mantle_r * 0.2])],
            [[0.0, 1.0, -0.6]],
            mantle_r * 0.6,
            2,
            arm_r * 0.8,
            arm_r * 0.5,
            "siphon_",
        )
    return b


def _frame_up(up) -> np.ndarray:
    """A frame whose third column is ``up``."""
    u = unit(up)
    side = unit(np.cross(u, X)) if abs(u[0]) < 0.9 else unit(np.cross(u, Z))
    return np.stack([side, np.cross(u, side), u], axis=1)
