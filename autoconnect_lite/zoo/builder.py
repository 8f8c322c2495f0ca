"""The blueprint of a zoo character: named joints and the primitives that dress them.

A family builder (``autoconnect_lite.zoo.families``) places joints and primitives with a
:class:`RigBuilder`; the mesher turns the primitives into a surface and the weight painter
turns primitive ownership into skinning weights. This module also holds the small
geometry helpers the builders share (rotations, bent chains).

Frame of the builders: right-handed, z up, the character faces **-y** (its left side is
``+x``), matching glTF's "+z forward, y up" once converted (DESIGN §1).

Explained in lesson 00.
"""

from __future__ import annotations

import numpy as np

from ..skeleton import Skeleton
from .primitives import Capsule, Ellipsoid

X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
Z = np.array([0.0, 0.0, 1.0])


def unit(v) -> np.ndarray:
    """``v / |v|`` for a (3,) vector."""
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def rotation(axis, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` radians about ``axis`` (Rodrigues' formula)."""
    a = unit(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def frame_from(primary, secondary) -> np.ndarray:
    """(3, 3) orthonormal frame whose first column is ``primary`` and whose second lies in
    the plane of ``primary`` and ``secondary``."""
    e0 = unit(primary)
    s = np.asarray(secondary, dtype=np.float64)
    e1 = s - (s @ e0) * e0
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.cross(e0, X if abs(e0[0]) < 0.9 else Y)
    e1 = unit(e1)
    return np.stack([e0, e1, np.cross(e0, e1)], axis=1)


def bent_chain(start, direction, lengths, bends, axis) -> np.ndarray:
    """Points of a chain of segments that turns by ``bends[i]`` about ``axis`` before
    segment ``i``.

    Parameters
    ----------
    start : (3,) array
        First point.
    direction : (3,) array
        Direction of the first segment before its bend.
    lengths : (n,) array
        Segment lengths.
    bends : (n,) array
        Turning angles in radians (the first one turns the initial direction).
    axis : (3,) array or (n, 3) array
        Turning axis, one for all segments or one per segment.

    Returns
    -------
    (n + 1, 3) array of float64
        ``start`` then the end of each segment.
    """
    pts = [np.asarray(start, dtype=np.float64)]
    d = unit(direction)
    axes = np.broadcast_to(np.asarray(axis, dtype=np.float64), (len(lengths), 3))
    for length, bend, ax in zip(lengths, bends, axes, strict=True):
        d = rotation(ax, bend) @ d
        pts.append(pts[-1] + length * d)
    return np.stack(pts)


class RigBuilder:
    """Collects joints (name, position, parent) and the primitives each joint owns.

    Examples
    --------
    >>> b = RigBuilder()
    >>> root = b.joint("root", [0, 0, 0])
    >>> tip = b.chain(["tail_1", "tail_2"], root, [[0, 1, 0], [0, 2, 0]], [0.3, 0.2, 0.1],
    ...                connect=True)
    >>> b.skeleton().n_joints, len(b.primitives)
    (3, 2)
    """

    def __init__(self):
        self.positions: list[np.ndarray] = []
        self.parents: list[int] = []
        self.names: list[str] = []
        self.primitives: list[Capsule | Ellipsoid] = []
        self._groups = -1

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def joint(self, name: str, position, parent: int | None = None) -> int:
        """Add a joint; returns its index. The first joint added must be the root."""
        if (parent is None) != (not self.names):
            raise ValueError("the first joint is the root (no parent); every other needs one")
        if name in self.names:
            raise ValueError(f"joint name {name!r} is used twice")
        self.positions.append(np.asarray(position, dtype=np.float64))
        self.parents.append(-1 if parent is None else int(parent))
        self.names.append(name)
        return len(self.names) - 1

    def position(self, j: int) -> np.ndarray:
        return self.positions[j]

    def bone(self, j: int, child: int, r_j: float, r_child: float, group: int = -1) -> None:
        """Dress the bone ``j -> child`` with a tapered capsule owned by ``j`` (``group``:
        see :class:`~autoconnect_lite.zoo.primitives.Capsule`)."""
        self.primitives.append(
            Capsule(self.positions[j], self.positions[child], float(r_j), float(r_child), j, group)
        )

    def new_group(self) -> int:
        """A fresh group id for primitives that join without fillets (one chain's bones)."""
        self._groups += 1
        return self._groups

    def ellipsoid(self, owner: int, center, radii, rot=None) -> None:
        """Add an ellipsoid owned by joint ``owner`` (``rot`` columns = semi-axis directions)."""
        self.primitives.append(
            Ellipsoid(
                np.asarray(center, dtype=np.float64),
                np.asarray(radii, dtype=np.float64),
                np.eye(3) if rot is None else np.asarray(rot, dtype=np.float64),
                int(owner),
            )
        )

    def capsule(self, owner: int, a, b, ra: float, rb: float) -> None:
        """Add a free tapered capsule ``a -> b`` owned by joint ``owner``."""
        self.primitives.append(
            Capsule(np.asarray(a, float), np.asarray(b, float), float(ra), float(rb), int(owner))
        )

    def chain(self, names, parent: int, points, radii, connect: bool = False) -> list[int]:
        """Add a chain of joints hanging from ``parent``, each bone dressed by a capsule
        (one group: the capsules join without fillets).

        Parameters
        ----------
        names : sequence of str
            n joint names.
        parent : int
            The joint the chain hangs from.
        points : (n, 3) array
            Positions of the new joints.
        radii : (n,) or (n + 1,) array
            Body radius at each new joint; with ``n + 1`` values the first is the radius
            at ``parent`` and the bone ``parent -> first`` is dressed too (``connect``).
        connect : bool
            Dress the bone from ``parent`` to the first joint (needs ``n + 1`` radii).

        Returns
        -------
        list of int
            Indices of the new joints.
        """
        points = np.asarray(points, dtype=np.float64)
        radii = np.asarray(radii, dtype=np.float64)
        if len(radii) != len(points) + int(connect):
            raise ValueError("chain needs one radius per joint (plus one at parent if connect)")
        out = []
        prev = parent
        group = self.new_group()
        for i, (name, p) in enumerate(zip(names, points, strict=True)):
            j = self.joint(name, p, prev)
            if i > 0:
                self.bone(prev, j, radii[i - 1 + connect], radii[i + connect], group)
            elif connect:
                self.bone(prev, j, radii[0], radii[1], group)
            out.append(j)
            prev = j
        return out

    def skeleton(self) -> Skeleton:
        """The skeleton of the joints added so far."""
        return Skeleton(np.stack(self.positions), self.parents, self.names)
