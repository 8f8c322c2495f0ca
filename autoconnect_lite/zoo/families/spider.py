"""Spiders and insects: a segmented body with six or eight jointed legs.

Spiders (eight legs) have a cephalothorax, an abdomen and often pedipalps; insects (six
legs) a head, a thorax, an abdomen and antennae. Random: body sizes, leg count, length and
segment count, and the pose: legs spread with raised knees, crouched, or folded in under
the body (near contact).

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, Y, Z, frame_from, rotation, unit
from ..dense import chains
from ..proportions import BASE, Proportions
from .parts import head, limb, tapered

LEG_POSES = ("spread", "crouched", "folded")


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A spider or insect; with ``dense`` also claws on every leg, fangs or mandibles
    and spinnerets; ``proportions`` scale the drawn head, abdomen (``torso``), leg
    thickness (``girth``) and legs."""
    b = RigBuilder()
    p = proportions
    insect = rng.random() < 0.4
    n_pairs = 3 if insect else 4
    body_r = rng.uniform(0.1, 0.16)
    leg_len = rng.uniform(0.6, 1.2) * p.legs
    leg_r = rng.uniform(0.022, 0.035) * p.girth
    n_seg = int(rng.integers(3, 5))
    pose = LEG_POSES[rng.choice(3, p=[0.4, 0.3, 0.3])]
    height = {"spread": 0.35, "crouched": 0.18, "folded": 0.3}[pose] * leg_len

    root = b.joint("thorax", [0.0, 0.0, height])
    b.ellipsoid(root, b.position(root), [body_r, body_r * 1.2, body_r * 0.7])
    abd_len = body_r * rng.uniform(2.0, 3.5) * p.torso
    abd_dir = unit([0, 1, rng.uniform(-0.1, 0.5)])
    abd = b.joint("abdomen", b.position(root) + abd_dir * body_r * 0.9, root)
    b.joint("abdomen_end", b.position(abd) + abd_dir * abd_len, abd)
    b.ellipsoid(
        abd,
        b.position(abd) + abd_dir * abd_len * 0.5,
        [abd_len * 0.55, body_r * rng.uniform(0.9, 1.5), body_r * 1.0],
        frame_from(abd_dir, np.cross(Z, abd_dir)),
    )
    b.bone(root, abd, body_r * 0.5, body_r * 0.5)

    front = b.position(root) - Y * body_r * 1.0
    if insect:
        h = head(
            b,
            root,
            front,
            unit([0, -1, 0.3]),
            body_r * 1.1 * p.head,
            np.array([body_r * 0.6, body_r * 0.65, body_r * 0.55]) * p.head,
        )
        for side, s in (("l", 1), ("r", -1)):
            base = b.position(h) + body_r * np.array([0.3 * s, -0.6, 0.4])
            pts = [unit([0.4 * s, -1, 0.8]), unit([0.6 * s, -1, 0.1]), unit([0.6 * s, -1, -0.3])]
            limb(
                b,
                [f"antenna_{side}_{k}" for k in (1, 2, 3, 4)],
                h,
                base,
                pts,
                np.full(3, body_r * rng.uniform(0.6, 1.2)),
                np.full(4, leg_r * 0.5),
                connect=False,
            )
    else:
        head(
            b,
            root,
            front,
            unit([0, -1, 0.1]),
            body_r * 0.6 * p.head,
            np.array([body_r * 0.4, body_r * 0.5, body_r * 0.4]) * p.head,
            name="chelicerae",
        )
        if rng.random() < 0.7:
            for side, s in (("l", 1), ("r", -1)):
                base = b.position(root) + body_r * np.array([0.45 * s, -0.8, -0.1])
                dirs = [unit([0.3 * s, -1, 0.2]), unit([0.1 * s, -1, -0.6])]
                limb(
                    b,
                    [f"palp_{side}_{k}" for k in (1, 2, 3)],
                    root,
                    base,
                    dirs,
                    np.full(2, body_r * 0.6),
                    np.full(3, leg_r * 0.8),
                    connect=False,
                )

    spread = np.linspace(-0.9, 0.9, n_pairs) if insect else np.linspace(-1.1, 1.1, n_pairs)
    for i in range(n_pairs):
        for side, s in (("l", 1.0), ("r", -1.0)):
            az = spread[i] + rng.normal(scale=0.08)
            out = rotation(Z, -s * az) @ np.array([s, 0.0, 0.0])
            start = b.position(root) + out * body_r * 0.8
            dirs = _leg_directions(pose, out, n_seg, rng)
            lengths = leg_len * _split(n_seg, rng) * rng.uniform(0.85, 1.1)
            names = [f"leg_{side}{i + 1}_{k + 1}" for k in range(n_seg + 1)]
            leg = limb(b, names, root, start, dirs, lengths, tapered(leg_r, leg_r * 0.5, n_seg + 1))
            if dense is not None:  # two claws at the tip
                tip = b.position(leg[-1])
                d = unit(tip - b.position(leg[-2]))
                across = np.cross(d, Z) if np.linalg.norm(np.cross(d, Z)) > 1e-6 else Y
                chains(
                    b,
                    leg[-1],
                    [tip] * 2,
                    [
                        unit(d + 0.6 * unit(across) - 0.3 * Z),
                        unit(d - 0.6 * unit(across) - 0.3 * Z),
                    ],
                    leg_len * 0.06,
                    1,
                    leg_r * 0.4,
                    leg_r * 0.25,
                    f"claw_{side}{i + 1}_",
                )
    if dense is not None:
        frame = frame_from(abd_dir, np.cross(Z, abd_dir))
        n_hair = int(dense.integers(10, 17))
        for k, az in enumerate(np.linspace(-1.3, 1.3, n_hair)):  # hairs over the abdomen
            across = np.cos(az) * frame[:, 2] + np.sin(az) * frame[:, 1]
            base = b.position(abd) + abd_dir * abd_len * 0.15 + across * body_r * 0.95
            chains(
                b,
                abd,
                [base],
                [abd_dir - 0.2 * across],
                abd_len * 0.8,
                3,
                leg_r * 0.45,
                leg_r * 0.3,
                f"hair_{k + 1}_",
                curl=-0.5,
                curl_axes=[np.cross(abd_dir, across)],
            )
        end = b.position(abd + 1)  # abdomen_end
        chains(
            b,
            abd,
            [end + body_r * 0.2 * o * np.array([1.0, 0, 0]) for o in (-1, 0, 1)],
            [[o * 0.4, 1.0, -0.3] for o in (-1, 0, 1)],
            body_r * 0.4,
            1,
            leg_r * 0.5,
            leg_r * 0.3,
            "spinneret_",
        )
        mouth = b.position(root) - Y * body_r * 1.3 - Z * body_r * 0.2
        chains(
            b,
            root,
            [mouth + s * body_r * 0.25 * np.array([1.0, 0, 0]) for s in (1, -1)],
            [[s * 0.2, -0.5, -1.0] for s in (1, -1)],
            body_r * 0.5,
            2,
            leg_r * 0.6,
            leg_r * 0.3,
            "fang_",
        )
    return b


def _split(n: int, rng: np.random.Generator) -> np.ndarray:
    w = rng.uniform(0.7, 1.3, n)
    return w / w.sum()


def _leg_directions(pose: str, out: np.ndarray, n: int, rng: np.random.Generator):
    """(n, 3) segment directions of one leg pointing ``out`` from the body."""
    if pose == "folded":  # up and in, then down and under the body
        angles = np.linspace(0.6, -2.4, n) + rng.normal(scale=0.1, size=n)
    elif pose == "crouched":
        angles = np.linspace(1.0, -1.6, n) + rng.normal(scale=0.1, size=n)
    else:
        angles = np.linspace(0.9, -1.3, n) + rng.normal(scale=0.15, size=n)
    return [unit(np.cos(a) * out + np.sin(a) * Z) for a in angles]
