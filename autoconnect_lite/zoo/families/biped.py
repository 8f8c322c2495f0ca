"""Bipeds: humanoids with a spine, a neck, two arms and two legs, sometimes a tail or ears.

Random: proportions (legs, torso, arms, head, girth), the number of spine and neck joints,
an optional tail and optional ears, and the pose: arms hanging against the torso, in an
A or T pose, raised, or with the hands on the hips; legs together, apart, striding or
seated; bent elbows and knees.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, X, Y, Z, rotation, unit
from ..dense import chains, digits, jaw
from ..proportions import BASE, Proportions
from .parts import curled_chain, head, limb, tapered, trunk

ARM_POSES = ("against_torso", "a_pose", "t_pose", "raised", "hands_on_hips")
LEG_POSES = ("together", "apart", "stride", "seated")


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A biped; with ``dense`` (the details' own random stream) also fingers, toes, a
    jaw, ears, hair chains and sometimes a skirt of cloth chains; ``proportions`` scale
    the drawn head, neck, torso, girth, arms, legs and tail, and may set the arm pose."""
    b = RigBuilder()
    p = proportions
    girth = rng.uniform(0.8, 1.25) * p.girth
    leg_len = rng.uniform(0.75, 1.05) * p.legs
    torso_len = rng.uniform(0.5, 0.72) * p.torso
    arm_len = rng.uniform(0.62, 0.9) * p.arms
    head_r = rng.uniform(0.09, 0.15) * p.head
    hip_w = 0.09 * girth
    torso_w = rng.uniform(0.12, 0.16) * girth
    torso_d = torso_w * rng.uniform(0.6, 0.8)
    leg_r = rng.uniform(0.05, 0.07) * girth
    arm_r = rng.uniform(0.034, 0.048) * girth
    n_spine = int(rng.integers(2, 5))
    n_neck = int(rng.integers(1, 3))
    leg_pose = LEG_POSES[rng.choice(4, p=[0.35, 0.3, 0.2, 0.15])]
    arm_pose = ARM_POSES[rng.choice(5, p=[0.35, 0.2, 0.15, 0.1, 0.2])]
    arm_pose = p.arm_pose or arm_pose  # varied: a T or an A pose, as characters are modelled

    hips = b.joint("hips", [0.0, 0.0, 0.0])
    lean = rng.uniform(-0.15, 0.25)
    spine_pts = np.stack(
        [
            [0.0, -np.sin(lean) * t, np.cos(lean) * t]
            for t in np.linspace(0, torso_len, n_spine + 1)[1:]
        ]
    )
    spine = b.chain(
        [f"spine_{i + 1}" for i in range(n_spine)], hips, spine_pts, np.full(n_spine, torso_w)
    )
    trunk(
        b,
        [hips] + spine,
        np.full(n_spine, torso_w) * np.linspace(0.9, 1.05, n_spine),
        np.full(n_spine, torso_d),
    )
    b.ellipsoid(hips, [0, 0, -0.02], [hip_w + leg_r, torso_d, 0.12 * girth])
    chest = spine[-1]
    top = b.position(chest)
    b.ellipsoid(chest, top - [0, 0, 0.03], [torso_w * 1.02, torso_d * 0.95, 0.09 * girth])

    # neck and head
    neck_dir = unit([0, -rng.uniform(-0.1, 0.4), 1])
    neck_len = rng.uniform(0.08, 0.16) * p.neck
    neck_pts = top + np.outer(np.arange(1, n_neck + 1) / n_neck, neck_dir * neck_len)
    neck = b.chain(
        [f"neck_{i + 1}" for i in range(n_neck)],
        chest,
        neck_pts,
        np.full(n_neck + 1, 0.045 * girth),
        connect=True,
    )
    head_dir = unit(rotation(X, rng.uniform(-0.3, 0.3)) @ Z)
    h = head(
        b,
        neck[-1],
        b.position(neck[-1]) + 0.3 * head_r * head_dir,
        head_dir,
        2 * head_r,
        [head_r * 1.05, head_r * 0.85, head_r * 0.95],
        neck_radius=0.045 * girth,
    )
    has_ears = rng.random() < 0.25
    if has_ears:
        for side, s in (("l", 1), ("r", -1)):
            base = b.position(h) + head_r * np.array([0.7 * s, 0, 1.2])
            ear_dir = unit([s * rng.uniform(0.3, 1.0), rng.uniform(-0.3, 0.3), 1])
            limb(
                b,
                [f"ear_{side}_1", f"ear_{side}_2"],
                h,
                base,
                [ear_dir],
                [rng.uniform(0.06, 0.14)],
                [0.03, 0.015],
                connect=False,
            )

    # arms
    shoulder_z = top[2] - 0.02
    upper, fore = arm_len * 0.52, arm_len * 0.48
    for side, s in (("l", 1.0), ("r", -1.0)):
        clav = b.joint(f"shoulder_{side}", top + np.array([0.35 * s * torso_w, 0, -0.02]), chest)
        start = np.array([s * (torso_w + 0.6 * arm_r), top[1], shoulder_z])
        b.bone(chest, clav, arm_r * 1.2, arm_r * 1.2)
        b.capsule(clav, b.position(clav), start, arm_r * 1.5, arm_r * 1.5)
        abd, swing, bend = _arm_angles(arm_pose, rng)
        u = rotation(Y, -s * abd) @ -Z
        u = rotation(X, -swing) @ u
        if arm_pose == "hands_on_hips":
            elbow = start + upper * u
            target = np.array([s * (hip_w + leg_r + arm_r), 0.0, 0.05])
            f = unit(target - elbow)
        else:
            fwd_axis = np.cross(u, -Y)
            f = rotation(fwd_axis, bend) @ u if np.linalg.norm(fwd_axis) > 1e-6 else u
        hand_dir = unit(f + rng.normal(scale=0.2, size=3))
        arm = limb(
            b,
            [f"arm_{side}_1", f"arm_{side}_2", f"hand_{side}", f"hand_{side}_end"],
            clav,
            start,
            [u, f, hand_dir],
            [upper, fore, rng.uniform(0.12, 0.18)],
            [arm_r * 1.1, arm_r * 0.9, arm_r * 0.75, arm_r * 0.55],
        )
        if dense is not None:
            _fingers(b, dense, arm[2], arm[3], s, side, arm_r)

    # legs
    for side, s in (("l", 1.0), ("r", -1.0)):
        spread, flex, knee = _leg_angles(leg_pose, rng, s)
        u = rotation(Y, -s * spread) @ -Z
        u = rotation(X, -flex) @ u
        axis = np.cross(u, Y)
        shin = rotation(axis, knee) @ u if np.linalg.norm(axis) > 1e-6 else u
        start = np.array([s * hip_w, 0.0, -0.04])
        foot = unit(-Y + np.array([0.1 * s * rng.normal(), 0, -0.3]))
        leg = limb(
            b,
            [f"leg_{side}_1", f"leg_{side}_2", f"foot_{side}", f"toe_{side}"],
            hips,
            start,
            [u, shin, foot],
            [leg_len * 0.5, leg_len * 0.5, rng.uniform(0.14, 0.2)],
            [leg_r, leg_r * 0.8, leg_r * 0.6, leg_r * 0.45],
        )
        if dense is not None:
            tip, heel = b.position(leg[3]), b.position(leg[2])
            digits(
                b,
                dense,
                leg[2],
                tip,
                tip - heel,
                -Z,
                5,
                0.3 * np.linalg.norm(tip - heel),
                leg_r * 0.17,
                2,
                f"toe_{side}",
                width=leg_r * 1.1,
                spread=0.12,
                curl=0.3,
            )

    if rng.random() < 0.3:
        n_tail = int(rng.integers(3, 8))
        pts = curled_chain(
            [0, 0.8 * torso_d, -0.05],
            unit([0, 1, -rng.uniform(0.2, 1.0)]),
            rng.uniform(0.4, 0.9) * p.tail,
            n_tail,
            rng.uniform(-1.5, 2.0),
            X,
            rng,
            0.3,
        )
        b.chain(
            [f"tail_{i + 1}" for i in range(n_tail)],
            hips,
            pts[1:],
            tapered(leg_r * 0.8, leg_r * 0.3, n_tail + 1),
            connect=True,
        )
    if dense is not None:
        _dense_head(b, dense, h, head_r, head_dir, has_ears)
        if dense.random() < 0.6:  # a skirt: cloth chains around the hips
            n = int(dense.integers(8, 13))
            a = 2 * np.pi * (np.arange(n) + 0.5) / n
            ring = np.stack(
                [(hip_w + leg_r) * np.cos(a), 1.1 * torso_d * np.sin(a), np.full(n, 0.02)], axis=1
            )
            dirs = np.stack([0.3 * np.cos(a), 0.3 * np.sin(a), -np.ones(n)], axis=1)
            chains(
                b, hips, ring, dirs, leg_len * dense.uniform(0.3, 0.5), 3, 0.022, 0.016, "skirt_"
            )
    return b


def _fingers(
    b: RigBuilder,
    rng: np.random.Generator,
    hand: int,
    hand_end: int,
    s: float,
    side: str,
    arm_r: float,
) -> None:
    """Four fingers and a thumb on a hand (dense detail); the palm faces the body."""
    tip = b.position(hand_end)
    d = unit(tip - b.position(hand))
    length = float(np.linalg.norm(tip - b.position(hand)))
    normal = -s * X
    digits(
        b,
        rng,
        hand,
        tip,
        d,
        normal,
        4,
        0.7 * length,
        arm_r * 0.3,
        3,
        f"finger_{side}",
        width=arm_r * 1.4,
        spread=0.08,
        curl=0.5,
        back=0.25,
    )
    nrm = unit(normal - (normal @ d) * d)
    across = np.cross(d, nrm)
    front = -1.0 if across @ -Y < 0 else 1.0  # the thumb is on the front side
    base = b.position(hand) + 0.45 * length * d + front * arm_r * 0.9 * across
    thumb = rotation(nrm, front * 0.7) @ d
    chains(b, hand, [base], [thumb], 0.45 * length, 2, arm_r * 0.32, arm_r * 0.22, f"thumb_{side}")


def _dense_head(
    b: RigBuilder, rng: np.random.Generator, h: int, head_r: float, head_dir, has_ears: bool
) -> None:
    """A jaw, ears (when the base has none) and, usually, hair chains down the back."""
    c = b.position(h) + head_r * unit(head_dir)
    jaw(
        b,
        h,
        b.position(h) + 0.35 * head_r * unit(head_dir) - 0.45 * head_r * Y,
        -Y,
        0.9 * head_r,
        0.3 * head_r,
    )
    if not has_ears:
        for side, s in (("l", 1), ("r", -1)):
            base = c + head_r * np.array([0.95 * s, 0.05, 0.0])
            chains(
                b,
                h,
                [base],
                [[s, 0.3, 0.4]],
                head_r * rng.uniform(0.35, 0.6),
                1,
                0.28 * head_r,
                0.15 * head_r,
                f"ear_{side}",
            )
    if rng.random() < 0.95:
        n = int(rng.integers(5, 10))
        az = np.linspace(-1.2, 1.2, n)
        el = rng.uniform(0.0, 0.5, n)
        bases = c + 0.95 * head_r * np.stack(
            [np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)], axis=1
        )
        dirs = np.stack([0.25 * np.sin(az), 0.25 * np.cos(az), -np.ones(n)], axis=1)
        chains(
            b,
            h,
            bases,
            dirs,
            rng.uniform(0.2, 0.45) * np.ones(n),
            4,
            0.02,
            0.012,
            "hair_",
            curl=-0.3,
        )


def _arm_angles(pose: str, rng: np.random.Generator):
    """(abduction, forward swing, elbow bend) in radians for an arm pose."""
    deg = np.deg2rad
    if pose == "against_torso":
        return deg(rng.uniform(2, 10)), deg(rng.uniform(-15, 25)), deg(rng.uniform(0, 80))
    if pose == "a_pose":
        return deg(rng.uniform(25, 55)), deg(rng.uniform(-10, 30)), deg(rng.uniform(0, 60))
    if pose == "t_pose":
        return deg(rng.uniform(75, 95)), deg(rng.uniform(-10, 20)), deg(rng.uniform(0, 40))
    if pose == "raised":
        return deg(rng.uniform(110, 160)), deg(rng.uniform(-10, 30)), deg(rng.uniform(0, 90))
    return deg(rng.uniform(25, 40)), deg(rng.uniform(-20, 0)), 0.0  # hands on hips


def _leg_angles(pose: str, rng: np.random.Generator, side: float):
    """(spread, hip flexion, knee bend) in radians for a leg pose."""
    deg = np.deg2rad
    if pose == "together":
        return deg(rng.uniform(-1, 3)), deg(rng.uniform(-5, 10)), deg(rng.uniform(0, 20))
    if pose == "apart":
        return deg(rng.uniform(8, 30)), deg(rng.uniform(-10, 20)), deg(rng.uniform(0, 40))
    if pose == "stride":
        return deg(rng.uniform(0, 8)), side * deg(rng.uniform(15, 40)), deg(rng.uniform(10, 60))
    return deg(rng.uniform(5, 20)), deg(rng.uniform(70, 95)), deg(rng.uniform(70, 100))
