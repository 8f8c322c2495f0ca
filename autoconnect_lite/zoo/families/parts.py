"""Body parts the family builders share: trunks of ellipsoids, limbs, tails, heads, wings.

Every function adds joints and primitives to a :class:`~autoconnect_lite.zoo.builder.RigBuilder`
and returns the indices of the joints it added. Angles are in radians.

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..builder import RigBuilder, Z, bent_chain, frame_from, unit


def trunk(builder: RigBuilder, joints, widths, heights, side=None) -> None:
    """Dress a chain of joints with ellipsoids, one per bone ``joints[i] -> joints[i+1]``.

    Parameters
    ----------
    builder : RigBuilder
    joints : sequence of int
        n consecutive joints of a chain.
    widths, heights : (n - 1,) arrays
        Half-width (across, in the plane of ``side``) and half-height of each ellipsoid;
        the half-length reaches a little past both joints so the pieces overlap.
    side : (3,) array, optional
        Direction of the width (default: perpendicular to the bone and to z).
    """
    for i in range(len(joints) - 1):
        a, b = builder.position(joints[i]), builder.position(joints[i + 1])
        axis = b - a
        length = float(np.linalg.norm(axis))
        across = np.cross(unit(axis), Z) if side is None else np.asarray(side, float)
        if np.linalg.norm(across) < 1e-6:
            across = np.array([1.0, 0.0, 0.0])
        rot = frame_from(axis, across)
        builder.ellipsoid(
            joints[i],
            (a + b) / 2,
            [0.75 * length + 0.5 * min(widths[i], heights[i]), widths[i], heights[i]],
            rot,
        )


def limb(
    builder: RigBuilder, names, parent: int, start, directions, lengths, radii, connect: bool = True
) -> list[int]:
    """A limb: joint ``names[0]`` at ``start`` then one joint per segment direction.

    Parameters
    ----------
    names : sequence of str
        n + 1 names: the limb's first joint and the end of each of its n segments.
    parent : int
        The joint the limb hangs from.
    start : (3,) array
        Position of the first joint.
    directions : (n, 3) array
        Direction of each segment (normalized here).
    lengths : (n,) array
    radii : (n + 1,) array
        Thickness at each of the limb's joints.
    connect : bool
        Dress the bone from ``parent`` to the first joint too (with ``radii[0]``).

    Returns
    -------
    list of int
        The n + 1 new joints.
    """
    pts = [np.asarray(start, dtype=np.float64)]
    for d, length in zip(directions, lengths, strict=True):
        pts.append(pts[-1] + length * unit(d))
    radii = np.asarray(radii, dtype=np.float64)
    if connect:
        radii = np.concatenate([[radii[0]], radii])
    return builder.chain(names, parent, np.stack(pts), radii, connect=connect)


def curled_chain(
    start, direction, length: float, n: int, curl: float, axis, rng, wobble: float = 0.0
) -> np.ndarray:
    """(n + 1, 3) points of a chain of total ``length`` that curls by ``curl`` radians in
    all, more towards its tip (a tail, a tentacle), with optional random ``wobble``."""
    seg = np.full(n, length / n)
    weights = np.linspace(0.5, 1.5, n)
    bends = curl * weights / weights.sum() + wobble * rng.normal(size=n) / np.sqrt(n)
    bends[0] *= 0.5
    return bent_chain(start, direction, seg, bends, axis)


def tapered(r0: float, r1: float, n: int) -> np.ndarray:
    """(n,) radii tapering linearly from ``r0`` to ``r1``."""
    return np.linspace(r0, r1, n)


def head(
    builder: RigBuilder,
    parent: int,
    base,
    direction,
    length: float,
    radii,
    name: str = "head",
    neck_radius: float | None = None,
) -> int:
    """A head: joint ``name`` at ``base`` and a leaf ``{name}_end`` ``length`` further along
    ``direction``, dressed by an ellipsoid of semi-axes ``radii`` (along, across, up); with
    ``neck_radius`` the bone from ``parent`` to the head is dressed by a capsule too."""
    base = np.asarray(base, dtype=np.float64)
    d = unit(direction)
    h = builder.joint(name, base, parent)
    if neck_radius is not None:
        builder.bone(parent, h, neck_radius, neck_radius)
    end = builder.joint(f"{name}_end", base + length * d, h)
    across = np.cross(d, Z)
    if np.linalg.norm(across) < 1e-6:
        across = np.array([1.0, 0.0, 0.0])
    builder.ellipsoid(h, base + 0.5 * length * d, radii, frame_from(d, across))
    builder.bone(h, end, min(radii[1:]) * 0.6, min(radii[1:]) * 0.4)
    return h


def membrane(builder: RigBuilder, owners, a, b, c, thickness: float) -> None:
    """A flat membrane filling most of the triangle ``a, b, c`` (a bat or dragon wing
    between the wrist ``a`` and two finger tips ``b``, ``c``), ``thickness`` thick.

    It is made of two ellipsoids in the triangle's plane, one per half ``a, b, m`` and
    ``a, m, c`` (``m`` the middle of ``b c``), owned by ``owners[0]`` and ``owners[1]``: the
    bones along ``a b`` and ``a c``, so each half moves with the finger it hangs from.
    """
    a, b, c = (np.asarray(p, dtype=np.float64) for p in (a, b, c))
    m = (b + c) / 2
    for owner, p, q in ((owners[0], b, m), (owners[1], m, c)):
        mid = (p + q) / 2
        rot = frame_from(mid - a, p - q)
        along = float(np.linalg.norm(mid - a))
        builder.ellipsoid(
            owner,
            a + 0.55 * (mid - a),
            [0.55 * along, 0.45 * float(np.linalg.norm(p - q)), thickness],
            rot,
        )


def panel(builder: RigBuilder, owner: int, a, b, chord, thickness: float, trailing) -> None:
    """A flat panel (a wing's feathers or membrane, a fin) along the bone ``a -> b``,
    extending ``chord`` towards ``trailing``: an ellipsoid flattened to ``thickness``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    half = 0.5 * float(np.linalg.norm(axis))
    t = np.asarray(trailing, float)
    t = t - (t @ unit(axis)) * unit(axis)
    rot = frame_from(axis, t)
    center = (a + b) / 2 + 0.45 * chord * rot[:, 1]
    builder.ellipsoid(owner, center, [half * 1.1, 0.55 * chord, thickness], rot)
