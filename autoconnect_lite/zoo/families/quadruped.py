"""Quadrupeds: a horizontal spine, four legs, a neck and head, a tail, sometimes ears.

Random: body length and girth, leg length (dachshund to giraffe), neck length and angle,
the number of spine, neck and tail joints, ears, and the pose: standing, walking, sitting
(hind legs folded) or lying (all legs folded under the belly); the tail up, straight or
curled down against a hind leg. :func:`four_legged_body` is shared with the dragons.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, X, Y, Z, rotation, unit
from ..dense import chains, digits, jaw
from ..proportions import BASE, Proportions
from .parts import curled_chain, head, limb, tapered, trunk

BODY_POSES = ("stand", "walk", "sit", "lie")


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A quadruped; with ``dense`` (the details' own random stream) also toes, a jaw,
    ears, whiskers and sometimes a mane of hair chains; ``proportions`` scale the drawn
    head, neck, body length, girth, legs and tail."""
    b = RigBuilder()
    four_legged_body(
        b, rng, tail_joints=int(rng.integers(2, 9)), dense=dense, proportions=proportions
    )
    return b


def four_legged_body(
    b: RigBuilder,
    rng: np.random.Generator,
    tail_joints: int,
    neck_joints: int | None = None,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> dict[str, int]:
    """Add a four-legged body (root ``hips`` at the rear) to an empty builder; with
    ``dense`` (the details' own random stream) also toes, a jaw, ears, whiskers and
    sometimes a mane (:mod:`..dense`); ``proportions`` scale the drawn head, neck, body
    length, girth, legs and tail.

    Returns
    -------
    dict
        Named joints others attach to: ``hips``, ``chest``, ``head``.
    """
    p = proportions
    body_len = 1.0 * p.torso
    girth = rng.uniform(0.8, 1.3) * p.girth
    leg_len = rng.uniform(0.45, 1.0) * p.legs
    body_w = rng.uniform(0.12, 0.17) * girth
    body_h = body_w * rng.uniform(1.0, 1.3)
    leg_r = rng.uniform(0.045, 0.065) * girth
    pose = BODY_POSES[rng.choice(4, p=[0.3, 0.3, 0.15, 0.25])]
    n_spine = int(rng.integers(3, 6))
    n_neck = int(rng.integers(2, 5)) if neck_joints is None else neck_joints
    height = {"stand": 0.9, "walk": 0.88, "sit": 0.75, "lie": 0.28}[pose] * leg_len + body_h * 0.3
    pitch = np.deg2rad(25) if pose == "sit" else rng.uniform(-0.08, 0.08)

    hips = b.joint("hips", [0.0, body_len / 2, height])
    forward = unit(rotation(X, -pitch) @ -Y)  # the sitting body rises towards the chest
    pts = np.stack(
        [b.position(hips) + t * forward for t in np.linspace(0, body_len, n_spine + 1)[1:]]
    )
    pts[:, 2] += 0.03 * np.sin(np.linspace(0, np.pi, n_spine)) * rng.normal()
    spine = b.chain([f"spine_{i + 1}" for i in range(n_spine)], hips, pts, np.full(n_spine, body_w))
    trunk(
        b,
        [hips] + spine,
        body_w * rng.uniform(0.85, 1.1, n_spine),
        body_h * rng.uniform(0.9, 1.1, n_spine),
    )
    chest = spine[-1]
    b.ellipsoid(hips, b.position(hips), [body_w * 0.95, body_w, body_h * 0.9])
    b.ellipsoid(chest, b.position(chest) + [0, 0.02, 0], [body_w * 1.05, body_w * 1.1, body_h])

    # neck and head
    neck_up = rng.uniform(0.2, 1.2)
    neck_len = rng.uniform(0.2, 0.55) * p.neck
    neck_dir = unit(rotation(X, -neck_up) @ forward)
    neck_pts = curled_chain(
        b.position(chest), neck_dir, neck_len, n_neck, rng.uniform(-0.5, 0.3), X, rng, 0.2
    )[1:]
    neck_r = tapered(body_w * 0.55, body_w * 0.4, n_neck + 1)
    neck = b.chain([f"neck_{i + 1}" for i in range(n_neck)], chest, neck_pts, neck_r, connect=True)
    head_r = rng.uniform(0.06, 0.1) * girth * p.head
    head_dir = unit(rotation(X, rng.uniform(-0.2, 0.7)) @ -Y)
    h = head(
        b,
        neck[-1],
        b.position(neck[-1]) + 0.3 * head_r * head_dir,
        head_dir,
        rng.uniform(2.0, 3.2) * head_r,
        [head_r * 1.4, head_r, head_r],
        neck_radius=neck_r[-1],
    )
    has_ears = rng.random() < 0.6
    if has_ears:
        ear_len = rng.uniform(0.05, 0.15)
        for side, s in (("l", 1), ("r", -1)):
            base = b.position(h) + head_r * np.array([0.6 * s, 0.2, 0.8])
            ear_dir = unit([s * rng.uniform(0.2, 1.0), rng.uniform(0.0, 0.8), 1])
            limb(
                b,
                [f"ear_{side}_1", f"ear_{side}_2"],
                h,
                base,
                [ear_dir],
                [ear_len],
                [head_r * 0.35, head_r * 0.15],
                connect=False,
            )

    # legs: fl/fr from the chest, bl/br from the hips
    for where, parent in (("f", chest), ("b", hips)):
        for side, s in (("l", 1.0), ("r", -1.0)):
            start = b.position(parent) + np.array([s * body_w * 0.6, 0, -body_h * 0.35])
            dirs = _leg_directions(pose, where, s, rng)
            lengths = leg_len * np.array([0.45, 0.4, 0.15]) * rng.uniform(0.9, 1.1)
            names = [f"leg_{where}{side}_{i}" for i in (1, 2, 3)] + [f"paw_{where}{side}"]
            radii = leg_r * np.array([1.15 if where == "b" else 1.0, 0.75, 0.6, 0.55])
            leg = limb(b, names, parent, start, dirs, lengths, radii)
            if dense is not None:
                tip, heel = b.position(leg[3]), b.position(leg[2])
                digits(
                    b,
                    dense,
                    leg[2],
                    tip,
                    tip - heel,
                    -Z,
                    4,
                    0.5 * lengths[2],
                    leg_r * 0.22,
                    2,
                    f"toe_{where}{side}",
                    width=leg_r * 0.9,
                    spread=0.15,
                    curl=0.3,
                    back=0.3,
                )

    # tail
    tail_start = b.position(hips) + np.array([0, body_w * 0.8, body_h * 0.2])
    style = rng.choice(3)
    tail_len = rng.uniform(0.25, 0.8) * p.tail
    if style == 0:  # up
        pts = curled_chain(
            tail_start,
            unit([0, 1, 0.8]),
            tail_len,
            tail_joints,
            rng.uniform(-0.8, 0.5),
            X,
            rng,
            0.3,
        )
    elif style == 1:  # straight back, slightly down
        pts = curled_chain(
            tail_start,
            unit([0, 1, -0.3]),
            tail_len,
            tail_joints,
            rng.uniform(-0.3, 0.3),
            X,
            rng,
            0.2,
        )
    else:  # down and curled forward against the hind legs (near contact)
        side = rng.choice([-1.0, 1.0])
        pts = curled_chain(
            tail_start,
            unit([0.3 * side, 0.6, -1]),
            tail_len,
            tail_joints,
            -rng.uniform(0.8, 2.0),
            X,
            rng,
            0.1,
        )
    b.chain(
        [f"tail_{i + 1}" for i in range(tail_joints)],
        hips,
        pts[1:],
        tapered(leg_r * 0.9, leg_r * 0.35, tail_joints + 1),
        connect=True,
    )
    if dense is not None:
        _dense_head(b, dense, h, head_r, head_dir, has_ears)
        if dense.random() < 0.8:  # a mane: one hair chain on top of each neck joint
            for k, j in enumerate(neck):
                d = unit(b.position(neck[k - 1] if k else chest) - b.position(j)) - 0.5 * Z
                chains(
                    b,
                    j,
                    [b.position(j) + Z * neck_r[k + 1] * 0.9],
                    [d],
                    dense.uniform(0.1, 0.18),
                    3,
                    neck_r[k + 1] * 0.35,
                    neck_r[k + 1] * 0.2,
                    f"mane_{k + 1}_",
                )
    return {"hips": hips, "chest": chest, "head": h}


def _dense_head(
    b: RigBuilder, rng: np.random.Generator, h: int, head_r: float, head_dir, has_ears: bool
) -> None:
    """A jaw, ears (when the base has none) and whiskers on the snout."""
    length = float(np.linalg.norm(b.position(h + 1) - b.position(h)))  # head -> head_end
    jaw(
        b,
        h,
        b.position(h) + 0.3 * length * head_dir - 0.55 * head_r * Z,
        head_dir,
        0.65 * length,
        0.4 * head_r,
    )
    if not has_ears:
        for side, s in (("l", 1), ("r", -1)):
            base = b.position(h) + head_r * np.array([0.6 * s, 0.2, 0.8])
            chains(
                b,
                h,
                [base],
                [[s * 0.5, 0.5, 1.0]],
                rng.uniform(0.05, 0.12),
                1,
                head_r * 0.35,
                head_r * 0.15,
                f"ear_{side}",
            )
    snout = b.position(h) + 0.85 * length * head_dir
    for side, s in (("l", 1), ("r", -1)):
        bases = [snout + head_r * np.array([0.5 * s, 0.0, 0.1 * k]) for k in range(3)]
        dirs = [unit(np.array([s, 0.4, 0.1 * (k - 1)])) for k in range(3)]
        chains(
            b,
            h,
            bases,
            dirs,
            head_r * rng.uniform(1.0, 1.6),
            2,
            head_r * 0.12,
            head_r * 0.08,
            f"whisker_{side}",
        )


def _leg_directions(pose: str, where: str, side: float, rng: np.random.Generator):
    """(3, 3) segment directions (upper leg, lower leg, foot) for a pose."""
    deg = np.deg2rad
    down = -Z
    spread = rotation(Y, -side * deg(rng.uniform(-2, 10)))
    if pose == "lie":
        # thigh forward/down, shin folded back under the belly, paw flat
        upper = rotation(X, -deg(rng.uniform(40, 80))) @ down
        lower = unit(rotation(X, deg(rng.uniform(80, 110))) @ upper)
        foot = unit(-Y * (1 if where == "f" else -1) + [0, 0, -0.2])
        return [spread @ upper, spread @ lower, foot]
    if pose == "sit" and where == "b":
        upper = rotation(X, -deg(rng.uniform(60, 85))) @ down
        lower = rotation(X, deg(rng.uniform(130, 160))) @ upper
        return [spread @ upper, spread @ lower, unit([0, -1, -0.3])]
    swing = deg(rng.uniform(-25, 25)) if pose == "walk" else deg(rng.uniform(-6, 6))
    upper = rotation(X, swing) @ down
    knee = deg(rng.uniform(0, 35))
    if where == "f":
        lower = rotation(X, -knee) @ upper  # the front knee (wrist) folds back
    else:
        lower = rotation(X, knee) @ rotation(X, -deg(30)) @ upper  # the hock points back
    return [spread @ upper, spread @ lower, unit(-Y + [0, 0, -0.6])]
