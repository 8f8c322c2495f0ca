"""Birds: an egg-shaped body, a curved neck, a beaked head, two wings, two legs with toes.

Random: body size, neck length and joint count, wing span and feather depth, leg length,
toe count, tail length, and the pose: wings spread (flying), half open, or folded against
the body (near contact); standing or tucked legs.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, X, Y, Z, rotation, unit
from ..dense import chains, jaw
from ..proportions import BASE, Proportions
from .parts import curled_chain, head, limb, panel, tapered, trunk

WING_POSES = ("spread", "half", "folded")


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A bird; with ``dense`` also a lower beak, feather chains on the wings and the
    tail, and sometimes a crest; ``proportions`` scale the drawn head, neck, girth, wing
    span (``arms``), legs and tail."""
    b = RigBuilder()
    p = proportions
    body_len = rng.uniform(0.35, 0.5)
    body_r = body_len * rng.uniform(0.3, 0.42) * p.girth
    wing_pose = WING_POSES[rng.choice(3, p=[0.35, 0.25, 0.4])]
    span = rng.uniform(0.5, 1.0) * p.arms
    leg_len = rng.uniform(0.15, 0.4) * p.legs
    leg_r = body_r * 0.14

    hips = b.joint("hips", [0.0, body_len * 0.3, 0.0])
    chest = b.chain(
        ["spine_1", "chest"], hips, [[0, 0.0, 0.02], [0, -body_len * 0.35, 0.06]], [body_r, body_r]
    )[-1]
    trunk(b, [hips, b.n_joints - 2, chest], [body_r * 0.9, body_r], [body_r * 0.85, body_r])
    b.ellipsoid(hips, b.position(hips), [body_r * 0.8, body_r * 0.9, body_r * 0.8])

    # the neck starts inside the body: its length beyond the body sets its joint count
    neck_len = body_r + rng.uniform(0.05, 0.35) * p.neck
    n_neck = int(np.clip(round((neck_len - 0.5 * body_r) / 0.08), 2, 5))
    pts = curled_chain(
        b.position(chest), unit([0, -0.6, 1]), neck_len, n_neck, rng.uniform(-0.8, 0.8), X, rng, 0.2
    )
    neck = b.chain(
        [f"neck_{i + 1}" for i in range(n_neck)],
        chest,
        pts[1:],
        tapered(body_r * 0.35, body_r * 0.25, n_neck + 1),
        connect=True,
    )
    head_r = body_r * rng.uniform(0.35, 0.5) * p.head
    look = unit([0, -1, rng.uniform(-0.3, 0.3)])
    h = head(
        b,
        neck[-1],
        b.position(neck[-1]) + 0.4 * head_r * look,
        look,
        head_r * 1.6,
        [head_r * 1.1, head_r * 0.9, head_r * 0.9],
        neck_radius=body_r * 0.25,
    )
    beak_len = head_r * rng.uniform(0.8, 2.5)
    base = b.position(h) + unit([0, -1, 0]) * head_r * 1.3
    beak_dir = unit([0, -1, -rng.uniform(0.0, 0.6)])
    limb(
        b,
        ["beak", "beak_end"],
        h,
        base,
        [beak_dir],
        [beak_len],
        [head_r * 0.4, head_r * 0.12],
        connect=False,
    )
    if dense is not None:
        jaw(
            b,
            h,
            base - Z * head_r * 0.25,
            beak_dir,
            beak_len * 0.85,
            head_r * 0.3,
            name="beak_lower",
        )
        if dense.random() < 0.5:
            top = b.position(h) + Z * head_r * 0.8
            chains(
                b,
                h,
                [top + Y * head_r * 0.3 * k for k in range(3)],
                [[0, 1, 1.5]] * 3,
                head_r * dense.uniform(0.8, 1.5),
                2,
                head_r * 0.15,
                head_r * 0.08,
                "crest_",
            )

    # wings: shoulder, elbow, wrist, tip
    for side, s in (("l", 1.0), ("r", -1.0)):
        start = b.position(chest) + np.array([s * body_r * 0.8, 0.02, body_r * 0.4])
        lengths = span * np.array([0.3, 0.35, 0.35]) * rng.uniform(0.9, 1.1)
        dirs = _wing_directions(wing_pose, s, rng)
        names = [f"wing_{side}_{k}" for k in (1, 2, 3)] + [f"wing_{side}_tip"]
        joints = limb(
            b, names, chest, start, dirs, lengths, [leg_r * 1.6, leg_r * 1.3, leg_r, leg_r * 0.6]
        )
        chord = body_len * rng.uniform(0.5, 0.9)
        trailing = Y if wing_pose != "folded" else -Z
        for k in range(3):
            panel(
                b,
                joints[k],
                b.position(joints[k]),
                b.position(joints[k + 1]),
                chord * (1.0 - 0.25 * k),
                leg_r * 0.6,
                trailing,
            )
        if dense is not None:  # flight feathers along the forearm and the hand
            for k, count in ((1, 3), (2, 5)):
                a, c = b.position(joints[k]), b.position(joints[k + 1])
                bone = unit(c - a)
                t = np.asarray(trailing, float) - (np.asarray(trailing, float) @ bone) * bone
                bases = [a + u * (c - a) for u in np.linspace(0.15, 1.0, count)]
                dirs = [unit(unit(t) + 0.5 * bone)] * count
                chains(
                    b,
                    joints[k],
                    bases,
                    dirs,
                    chord * (0.8 - 0.15 * k),
                    2,
                    leg_r * 0.5,
                    leg_r * 0.3,
                    f"feather_{side}{k}_",
                )

    # legs with toes
    tucked = rng.random() < 0.25
    n_toes = int(rng.integers(3, 5))
    for side, s in (("l", 1.0), ("r", -1.0)):
        start = b.position(hips) + np.array([s * body_r * 0.4, -0.02, -body_r * 0.5])
        if tucked:
            dirs = [unit([0, -1, -0.4]), unit([0, 1, -0.3])]
        else:
            dirs = [unit([0.1 * s, -0.5, -1]), unit([0.05 * s, 0.3, -1])]
        joints = limb(
            b,
            [f"leg_{side}_1", f"leg_{side}_2", f"foot_{side}"],
            hips,
            start,
            dirs,
            leg_len * np.array([0.45, 0.55]),
            [leg_r * 1.6, leg_r, leg_r * 0.8],
        )
        foot = joints[-1]
        for t in range(n_toes):
            if t == n_toes - 1 and n_toes == 4:
                d = unit([0, 1, -0.1])  # the hallux points back
            else:
                d = rotation(Z, -s * (t - 1) * 0.7) @ unit([0, -1, -0.15])
            toe_len = leg_len * rng.uniform(0.2, 0.35)
            limb(
                b,
                [f"toe_{side}{t + 1}_1", f"toe_{side}{t + 1}_2"],
                foot,
                b.position(foot) + 0.5 * toe_len * d,
                [d],
                [0.5 * toe_len],
                [leg_r * 0.7, leg_r * 0.5],
            )

    # tail feathers
    n_tail = int(rng.integers(1, 4))
    tail_len = body_len * rng.uniform(0.3, 0.8) * p.tail
    pts = curled_chain(
        b.position(hips) + [0, body_r * 0.6, 0],
        unit([0, 1, rng.uniform(-0.3, 0.6)]),
        tail_len,
        n_tail,
        rng.uniform(-0.3, 0.3),
        X,
        rng,
    )
    tail = b.chain(
        [f"tail_{i + 1}" for i in range(n_tail)],
        hips,
        pts[1:],
        tapered(leg_r * 1.5, leg_r, n_tail + 1),
        connect=True,
    )
    chain = [hips] + tail
    for k in range(n_tail):
        panel(
            b,
            chain[k],
            b.position(chain[k]),
            b.position(chain[k + 1]),
            body_r * rng.uniform(0.8, 1.4),
            leg_r * 0.5,
            X,
        )
    if dense is not None:  # a fan of tail feathers
        end = b.position(tail[-1])
        d = unit(end - b.position(chain[-2]))
        offs = np.linspace(-1, 1, 5)
        chains(
            b,
            tail[-1],
            [end + o * body_r * 0.4 * X for o in offs],
            [unit(d + 0.5 * o * X) for o in offs],
            tail_len * 0.6,
            2,
            leg_r * 0.6,
            leg_r * 0.4,
            "tail_feather_",
        )
    return b


def _wing_directions(pose: str, s: float, rng: np.random.Generator):
    """(3, 3) directions of the wing's arm, forearm and hand segments."""
    if pose == "spread":
        lift = rng.uniform(-0.3, 0.6)
        return [unit([s, 0.1, lift]), unit([s, 0.0, lift * 0.5]), unit([s, 0.2, lift * 0.3])]
    if pose == "half":
        return [unit([s, 0.4, 0.3]), unit([s * 0.5, -0.6, 0.2]), unit([s, 0.8, 0.0])]
    # folded: back along the flank, forearm forward, hand back again (a Z folded flat)
    return [unit([s * 0.25, 1.0, -0.2]), unit([s * 0.15, -1.0, -0.1]), unit([s * 0.2, 1.0, 0.0])]
