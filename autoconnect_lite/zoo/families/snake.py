"""Snakes: one long tapering chain, a head with a snout, sometimes a forked tongue.

Random: length, thickness, the number of body joints (16-40), and the pose: a flat coil
(neighbouring turns lie against each other: near contact), a stacked coil, or an S-shaped
crawl; the head is raised and turned.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, Z, unit
from ..dense import chains, jaw
from ..proportions import BASE, Proportions
from .parts import head, limb

BODY_POSES = ("coil", "stack", "crawl")


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A snake; with ``dense`` twice the spine joints, a jaw and a forked tongue;
    ``proportions`` scale the drawn head, thickness (``girth``) and length (``torso``)."""
    b = RigBuilder()
    n = int(rng.integers(16, 41))
    radius = rng.uniform(0.028, 0.05) * proportions.girth
    length = rng.uniform(1.8, 3.0) * proportions.torso
    pose = BODY_POSES[rng.choice(3, p=[0.4, 0.2, 0.4])]
    path = _path(pose, length, radius, rng)  # (M, 3), from the neck to the tail tip
    # joints at equal arc length along the path
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)])
    if dense is not None:
        n = 2 * n  # the same path with twice the joints
    at = np.linspace(0, s[-1], n + 1)
    pts = np.stack([np.interp(at, s, path[:, i]) for i in range(3)], axis=1)

    root = b.joint("neck", pts[0])
    radii = radius * np.concatenate(
        [np.linspace(0.8, 1.0, n // 4 + 1), np.linspace(1.0, 0.25, n - n // 4 + 1)[1:]]
    )
    spine = b.chain([f"spine_{i + 1}" for i in range(n)], root, pts[1:], radii, connect=True)
    if dense is not None:  # a frill: short chains lying back along the top of the body
        chain = [root] + spine
        for k in range(n - n // 4):
            a, c = pts[k], pts[k + 1]
            d = unit(c - a)
            up = unit(Z - (Z @ d) * d) if abs(d @ Z) < 0.95 else unit(np.cross(d, [1.0, 0, 0]))
            chains(
                b,
                chain[k],
                [a + 0.9 * radii[k] * up],
                [d],
                1.1 * float(np.linalg.norm(c - a)),
                2,
                0.3 * radii[k],
                0.2 * radii[k],
                f"frill_{k + 1}_",
            )

    # a raised head: neck rises from the path's start, looking forward
    back = unit(pts[1] - pts[0])
    look = unit(-back + rng.normal(scale=0.3, size=3) * [1, 1, 0])
    head_base = pts[0] + np.array([0, 0, rng.uniform(0.0, 4.0) * radius]) - 0.5 * radius * back
    neck_top = b.joint("neck_top", head_base, root)
    b.bone(root, neck_top, radius * 0.85, radius * 0.85)
    head_r = radius * rng.uniform(1.1, 1.5) * proportions.head
    d = unit(look * [1, 1, 0] - [0, 0, 0.1])
    h = head(
        b,
        neck_top,
        head_base + 0.4 * head_r * d,
        d,
        head_r * 2.5,
        [head_r * 1.5, head_r, head_r * 0.7],
        neck_radius=radius * 0.85,
    )
    has_tongue = rng.random() < 0.3
    if dense is not None:
        jaw(
            b,
            h,
            b.position(h) + 0.3 * head_r * d - 0.4 * head_r * Z,
            d,
            head_r * 2.0,
            head_r * 0.45,
        )
        snout = h + 1  # head_end
        if not has_tongue:
            t = b.position(snout) + 0.4 * head_r * d
            chains(b, snout, [t], [d], head_r * 1.0, 1, radius * 0.2, radius * 0.15, "tongue_")
        prong = b.n_joints - 1 if not has_tongue else None
        fork = np.cross(d, Z)
        tip = b.position(b.n_joints - 1)
        if prong is not None:
            chains(
                b,
                prong,
                [tip] * 2,
                [unit(d + 0.5 * fork), unit(d - 0.5 * fork)],
                head_r * 0.5,
                1,
                radius * 0.15,
                radius * 0.1,
                "tongue_fork_",
            )
    if has_tongue:
        snout = b.n_joints - 1  # head_end
        d = unit(look * [1, 1, 0])
        limb(
            b,
            ["tongue_1", "tongue_2"],
            snout,
            b.position(snout) + 0.4 * head_r * d,
            [d],
            [head_r * 1.2],
            [radius * 0.2, radius * 0.15],
        )
    return b


def _path(pose: str, length: float, radius: float, rng: np.random.Generator) -> np.ndarray:
    """A dense polyline of about ``length`` from the neck to the tail tip."""
    t = np.linspace(0, 1, 600)
    if pose == "crawl":
        waves = rng.uniform(1.0, 2.5)
        amp = rng.uniform(0.15, 0.35)
        y = t * length * 0.6
        x = amp * np.sin(2 * np.pi * waves * t + rng.uniform(0, np.pi))
        z = np.zeros_like(t)
    else:
        gap = rng.uniform(-0.3, 0.5) * radius  # between neighbouring turns (< 0: touching)
        pitch = 2 * radius + gap
        r0 = rng.uniform(2.5, 4) * radius
        # arc length of a spiral r = r0 + pitch * phi / (2 pi) ~ integral of r dphi
        if pose == "coil":
            a = pitch / (2 * np.pi)
            phi_max = (-r0 + np.sqrt(r0 * r0 + 2 * a * length)) / a
            phi = phi_max * t
            r = r0 + a * phi
            x, y = r * np.cos(phi), r * np.sin(phi)
            z = np.zeros_like(t)
            x, y, z = x[::-1], y[::-1], z[::-1]  # the neck at the outer end
        else:
            r = r0 * rng.uniform(1.2, 1.8)
            phi = length / r * t
            x, y = r * np.cos(phi), r * np.sin(phi)
            z = (pitch / (2 * np.pi)) * phi
            z = z[::-1]  # the neck on top
            x, y = x[::-1], y[::-1]
    pts = np.stack([x, y, z], axis=1)
    return pts + np.array([0, 0, radius]) * Z
