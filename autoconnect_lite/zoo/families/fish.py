"""Fish: a laterally flattened body along a spine, a forked tail fin and paired fins.

Random: body length, height and thickness, the number of spine joints, which fins are
present (pectoral, dorsal, pelvic, anal), an optional jaw, and the pose: the body bent in
a C or an S (swimming), pectoral fins spread or folded flat against the body (near
contact).

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, X, Y, Z, rotation, unit
from ..dense import chains
from ..proportions import BASE, Proportions
from .parts import head, limb, panel, trunk


def build(
    rng: np.random.Generator,
    dense: np.random.Generator | None = None,
    proportions: Proportions = BASE,
) -> RigBuilder:
    """A fish; with ``dense`` also a jaw, barbels (whisker chains) and fin rays;
    ``proportions`` scale the drawn head length, body height (``girth``), paired and
    dorsal fins (``arms``) and the tail fin."""
    b = RigBuilder()
    p = proportions
    n_back = int(rng.integers(4, 10))
    length = 1.0
    height = rng.uniform(0.09, 0.2) * p.girth
    width = height * rng.uniform(0.35, 0.6)
    curve = rng.choice(["c", "s"])
    amp = rng.uniform(0.0, 0.9)
    phase = rng.uniform(0, np.pi) if curve == "s" else 0.0

    root = b.joint("root", [0.0, 0.0, 0.0])
    # the back half: root -> spine_n -> tail, bending sideways (about z)
    seg = 0.62 * length / n_back
    bends = (
        amp
        * (
            np.sin(np.linspace(0, 2 * np.pi, n_back) + phase)
            if curve == "s"
            else np.full(n_back, 1.0)
        )
        / n_back
    )
    pts, d = [b.position(root)], Y.copy()
    for bend in bends:
        d = rotation(Z, bend) @ d
        pts.append(pts[-1] + seg * d)
    taper = np.linspace(1.0, 0.25, n_back + 1)
    back = b.chain(
        [f"spine_{i + 1}" for i in range(n_back)], root, np.stack(pts[1:]), width * taper[1:]
    )
    mid_taper = 0.5 * (taper[:-1] + taper[1:])
    trunk(b, [root] + back, width * mid_taper, height * mid_taper)
    tail = back[-1]
    fork = rng.uniform(0.4, 1.0)
    tail_dir = unit(b.position(tail) - b.position(back[-2]))
    fin_len = rng.uniform(0.1, 0.2) * p.tail
    for name, up in (("fin_tail_u", 1.0), ("fin_tail_d", -1.0)):
        tip_dir = unit(tail_dir + up * fork * Z)
        j = b.joint(name, b.position(tail) + fin_len * tip_dir, tail)
        b.bone(tail, j, width * 0.2, width * 0.1)
        panel(b, tail, b.position(tail), b.position(j), fin_len * 0.5, width * 0.15, -up * Z)

    # the front: root -> head -> head_end
    head_len = rng.uniform(0.22, 0.34) * length * p.head
    front = rotation(Z, -bends[0] * 2) @ -Y
    h = head(
        b,
        root,
        b.position(root) + 0.15 * head_len * front,
        front,
        head_len,
        [head_len * 0.65, width * 0.95, height * 0.85],
        name="head",
    )
    has_jaw = rng.random() < 0.4
    if has_jaw:
        jaw_base = b.position(h) + front * head_len * 0.5 - Z * height * 0.4
        limb(
            b,
            ["jaw", "jaw_end"],
            h,
            jaw_base,
            [unit(front - 0.2 * Z)],
            [head_len * 0.55],
            [width * 0.5, width * 0.3],
            connect=False,
        )

    # fins
    fold = rng.random() < 0.5
    for side, s in (("l", 1.0), ("r", -1.0)):
        base = b.position(root) + np.array([s * width * 0.8, -0.02, -height * 0.3])
        if fold:  # flat against the flank, pointing back
            direction = unit([s * 0.15, 1.0, -0.1])
        else:
            direction = unit([s * 1.0, rng.uniform(0.0, 0.8), rng.uniform(-0.5, 0.2)])
        joints = limb(
            b,
            [f"fin_pec_{side}_1", f"fin_pec_{side}_2"],
            root,
            base,
            [direction],
            [rng.uniform(0.1, 0.18) * p.arms],
            [width * 0.2, width * 0.12],
            connect=False,
        )
        panel(
            b,
            joints[0],
            b.position(joints[0]),
            b.position(joints[1]),
            rng.uniform(0.05, 0.09) * p.arms,
            width * 0.12,
            Y if not fold else -Z,
        )
        if dense is not None:  # fin rays fanning over the fin
            a, c = b.position(joints[0]), b.position(joints[1])
            trail = Y if not fold else -Z
            dirs = [unit(unit(c - a) + u * trail) for u in (0.3, 0.7, 1.1)]
            chains(
                b,
                joints[0],
                [a] * 3,
                dirs,
                float(np.linalg.norm(c - a)),
                2,
                width * 0.08,
                width * 0.05,
                f"fin_pec_{side}_ray",
            )
    n_dorsal = int(rng.integers(1, 3))
    mid = back[min(1, n_back - 1)]
    for i in range(n_dorsal):
        k = min(2 * i, n_back - 1)
        anchor = back[k] if i else root
        base = b.position(anchor) + Z * height * 0.8 * (taper[k + 1] if i else 1.0)
        tip_dir = unit([0, rng.uniform(0.5, 1.5), 1])
        name = f"fin_dorsal_{i + 1}"
        joints = limb(
            b,
            [name, f"{name}_end"],
            anchor,
            base,
            [tip_dir],
            [height * rng.uniform(0.6, 1.2) * p.arms],
            [width * 0.2, width * 0.1],
            connect=False,
        )
        panel(
            b,
            joints[0],
            b.position(joints[0]),
            b.position(joints[1]),
            height * 0.6,
            width * 0.12,
            Y,
        )
    if rng.random() < 0.5:
        base = b.position(mid) - Z * height * 0.8 * taper[min(2, n_back)]
        joints = limb(
            b,
            ["fin_anal", "fin_anal_end"],
            mid,
            base,
            [unit([0, 1, -0.8])],
            [height * 0.6],
            [width * 0.2, width * 0.1],
            connect=False,
        )
        panel(
            b,
            joints[0],
            b.position(joints[0]),
            b.position(joints[1]),
            height * 0.4,
            width * 0.12,
            Y,
        )
    if rng.random() < 0.4:
        for side, s in (("l", 1.0), ("r", -1.0)):
            base = b.position(root) + np.array([s * width * 0.5, 0.05, -height * 0.85])
            limb(
                b,
                [f"fin_pelvic_{side}_1", f"fin_pelvic_{side}_2"],
                root,
                base,
                [unit([s * 0.4, 0.6, -1])],
                [height * 0.5],
                [width * 0.2, width * 0.1],
                connect=False,
            )
    if dense is not None:
        if not has_jaw:
            jaw_base = b.position(h) + front * head_len * 0.5 - Z * height * 0.4
            limb(
                b,
                ["jaw", "jaw_end"],
                h,
                jaw_base,
                [unit(front - 0.2 * Z)],
                [head_len * 0.55],
                [width * 0.5, width * 0.3],
                connect=False,
            )
        snout = b.position(h) + front * head_len * 0.8 - Z * height * 0.3
        for side, s in (("l", 1.0), ("r", -1.0)):  # barbels hanging back along the body
            bases = [snout + s * width * 0.4 * X + k * 0.03 * (-front) for k in range(2)]
            dirs = [unit(-front + s * 0.25 * X - 0.3 * Z)] * 2
            chains(
                b,
                h,
                bases,
                dirs,
                head_len * dense.uniform(0.6, 1.0),
                3,
                width * 0.1,
                width * 0.06,
                f"barbel_{side}",
            )
        for name, up in (("fin_tail_u", 1.0), ("fin_tail_d", -1.0)):  # tail fin rays
            d = unit(tail_dir + up * fork * 0.5 * Z)
            chains(
                b,
                tail,
                [b.position(tail)],
                [d],
                fin_len * 0.9,
                2,
                width * 0.1,
                width * 0.06,
                f"{name}_ray",
            )
    return b
