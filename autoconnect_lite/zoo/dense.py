"""Dense details (``make_character(..., detail="dense")``): the joints of production rigs.

Real character rigs are dense where it matters: a hand has fingers, a foot toes, a face a
jaw and ears, hair and cloth hang in chains, feathers, fin rays and whiskers have bones of
their own. Those joints put many bones near skin that they do not move (the palm beside
five finger bones, the back under a curtain of hair chains, the thigh under a skirt), which
is where the Euclidean-nearest handles stop being the right ones (the
hard cases of the paper's skinning experiments).

The family builders call these helpers only when they are given a ``dense`` random
generator, a stream separate from the base character's (see :mod:`.generate`), so the base
character's draws are never disturbed. Every helper adds joints and primitives to a
:class:`~autoconnect_lite.zoo.builder.RigBuilder` and returns the joints it added; each
chain ends with a leaf (no weight, DESIGN §7).

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from .builder import RigBuilder, X, Z, bent_chain, rotation, unit


def chains(
    b: RigBuilder,
    parent: int,
    bases,
    directions,
    lengths,
    n_seg: int,
    r0: float,
    r1: float,
    prefix: str,
    curl: float = 0.0,
    curl_axes=None,
) -> list[list[int]]:
    """Chains of ``n_seg`` bones hanging from ``parent``, one per base point.

    Parameters
    ----------
    b : RigBuilder
    parent : int
        The joint every chain hangs from.
    bases : (n, 3) array
        First joint of each chain.
    directions : (n, 3) array
        Initial direction of each chain.
    lengths : (n,) array or float
        Total length of each chain.
    n_seg : int
        Bones per chain (the chain has ``n_seg + 1`` joints, the last a leaf).
    r0, r1 : float
        Radius at the base and at the tip.
    prefix : str
        Joint names are ``{prefix}{i + 1}_{k + 1}``.
    curl : float
        Total turning angle of each chain (radians, spread over its bones).
    curl_axes : (n, 3) array, optional
        Turning axis of each chain (default: perpendicular to its direction and z).

    Returns
    -------
    list of list of int
        The joints of each chain.
    """
    bases = np.atleast_2d(np.asarray(bases, dtype=np.float64))
    directions = np.atleast_2d(np.asarray(directions, dtype=np.float64))
    lengths = np.broadcast_to(np.asarray(lengths, dtype=np.float64), (len(bases),))
    out = []
    for i, (p, d) in enumerate(zip(bases, directions, strict=True)):
        if curl_axes is None:
            axis = np.cross(unit(d), Z)
            axis = X if np.linalg.norm(axis) < 1e-6 else unit(axis)
        else:
            axis = unit(curl_axes[i])
        bends = np.full(n_seg, curl / n_seg)
        bends[0] = 0.0
        pts = bent_chain(p, d, np.full(n_seg, lengths[i] / n_seg), bends, axis)
        names = [f"{prefix}{i + 1}_{k + 1}" for k in range(n_seg + 1)]
        out.append(b.chain(names, parent, pts, np.linspace(r0, r1, n_seg + 1)))
    return out


def digits(
    b: RigBuilder,
    rng: np.random.Generator,
    parent: int,
    tip,
    direction,
    normal,
    n: int,
    length: float,
    radius: float,
    n_seg: int,
    prefix: str,
    width: float | None = None,
    spread: float = 0.25,
    curl: float = 0.4,
    back: float = 0.2,
) -> list[list[int]]:
    """Fingers or toes: ``n`` chains side by side at the end of a hand or foot.

    Parameters
    ----------
    parent : int
        The hand or foot joint.
    tip : (3,) array
        The end of the hand or foot (its leaf).
    direction : (3,) array
        The way the hand or foot points.
    normal : (3,) array
        The palm's (or sole's) normal: digits curl towards it.
    n : int
        Number of digits.
    length, radius : float
        Digit length and base radius (each digit varies by +-15 %).
    n_seg : int
        Bones per digit.
    width : float, optional
        Across-distance between the outer digits (default ``2.6 * radius * (n - 1)``).
    spread : float
        Fan angle between neighbouring digits (radians).
    curl : float
        Total curl of each digit towards ``normal`` (radians).
    back : float
        Digits start this fraction of ``length`` before ``tip``.
    """
    d = unit(direction)
    nrm = np.asarray(normal, dtype=np.float64)
    nrm = unit(nrm - (nrm @ d) * d)
    side = np.cross(d, nrm)
    width = 2.6 * radius * (n - 1) if width is None else width
    offs = np.linspace(-0.5, 0.5, n) if n > 1 else np.zeros(1)
    tip = np.asarray(tip, dtype=np.float64)
    bases = [tip - back * length * d + o * width * side for o in offs]
    dirs = [rotation(nrm, -spread * o * (n - 1)) @ d for o in offs]
    lengths = length * rng.uniform(0.85, 1.15, n)
    axes = [-side] * n  # a positive turn about -side bends d towards the normal
    return chains(b, parent, bases, dirs, lengths, n_seg, radius, 0.6 * radius, prefix, curl, axes)


def jaw(
    b: RigBuilder, head_joint: int, base, forward, length: float, radius: float, name: str = "jaw"
) -> list[int]:
    """A jaw: ``name`` at ``base`` and a leaf ``length`` along ``forward`` (tilted down),
    dressed by a tapered capsule."""
    d = unit(unit(forward) - 0.25 * Z)
    pts = np.stack([np.asarray(base, float), np.asarray(base, float) + length * d])
    return b.chain([name, f"{name}_end"], head_joint, pts, [radius, 0.6 * radius])


def subdivide(points, factor: int = 2) -> np.ndarray:
    """(n + 1, 3) chain points -> (factor n + 1, 3): ``factor - 1`` evenly spaced points
    inserted into every segment (the same polyline with more joints)."""
    p = np.asarray(points, dtype=np.float64)
    t = np.linspace(0, 1, factor + 1)[:-1]
    out = [p[i] + tt * (p[i + 1] - p[i]) for i in range(len(p) - 1) for tt in t]
    return np.stack(out + [p[-1]])
