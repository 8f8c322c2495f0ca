"""Body-part primitives of the zoo and their signed distance functions.

A zoo character's body is a smooth union of two kinds of primitive:

- a **tapered capsule**: the points within ``r(t) = ra + t (rb - ra)`` of the segment
  ``a -> b``, ``t`` the clamped projection parameter (a limb segment, a tail segment);
- an **ellipsoid** with centre ``c``, semi-axes ``radii`` and orientation ``R`` (a torso, a
  head, a fin, a wing panel).

Each primitive is *owned* by the joint whose bone it dresses (DESIGN §7: joint ``j`` deforms
the segments from ``j`` to its children), which is what the weight painter uses.

The distances are the usual cheap approximations (exact for an untapered capsule, a bound
for the ellipsoid): negative inside, zero on the surface, positive outside.

Explained in lesson 00.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Capsule:
    """A tapered capsule around the segment ``a -> b``, owned by joint ``owner``.

    Attributes
    ----------
    a, b : (3,) arrays of float
        Segment end points.
    ra, rb : float
        Radius at ``a`` and at ``b``.
    owner : int
        Index of the joint that deforms it.
    group : int
        Primitives of one group (the bones of one chain) are joined by a plain union,
        without the mesher's fillets, so a limb does not bulge at its joints; ``-1`` is a
        group of its own.
    """

    a: np.ndarray
    b: np.ndarray
    ra: float
    rb: float
    owner: int
    group: int = -1

    @property
    def size(self) -> float:
        """Characteristic thickness (the mean radius)."""
        return 0.5 * (self.ra + self.rb)

    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounding box ``[lo, hi]``."""
        r = max(self.ra, self.rb)
        return np.stack([np.minimum(self.a, self.b) - r, np.maximum(self.a, self.b) + r])

    def with_min_radius(self, r_min: float) -> Capsule:
        """The same capsule with both radii raised to at least ``r_min``."""
        return Capsule(
            self.a, self.b, max(self.ra, r_min), max(self.rb, r_min), self.owner, self.group
        )

    def sdf(self, x, y, z) -> np.ndarray:
        """Signed distance at points given by broadcastable coordinate arrays ``x, y, z``."""
        ab = self.b - self.a
        ll = float(ab @ ab)
        dx, dy, dz = x - self.a[0], y - self.a[1], z - self.a[2]
        if ll > 0:
            t = np.clip((dx * ab[0] + dy * ab[1] + dz * ab[2]) / ll, 0.0, 1.0)
        else:
            t = np.zeros(np.broadcast(dx, dy, dz).shape, dtype=np.result_type(dx, np.float32))
        ex, ey, ez = dx - t * ab[0], dy - t * ab[1], dz - t * ab[2]
        return np.sqrt(ex * ex + ey * ey + ez * ez) - (self.ra + t * (self.rb - self.ra))


@dataclass(frozen=True)
class Ellipsoid:
    """An ellipsoid owned by joint ``owner``.

    Attributes
    ----------
    center : (3,) array of float
    radii : (3,) array of float
        Semi-axes along the columns of ``rotation``.
    rotation : (3, 3) array of float
        Orthonormal; column ``i`` is the direction of semi-axis ``i``.
    owner : int
    group : int
        As for :class:`Capsule`.
    """

    center: np.ndarray
    radii: np.ndarray
    rotation: np.ndarray
    owner: int
    group: int = -1

    @property
    def size(self) -> float:
        """Characteristic thickness (the smallest semi-axis)."""
        return float(np.min(self.radii))

    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounding box ``[lo, hi]`` (exact for a rotated ellipsoid)."""
        half = np.sqrt(((self.rotation * self.radii[None, :]) ** 2).sum(axis=1))
        return np.stack([self.center - half, self.center + half])

    def with_min_radius(self, r_min: float) -> Ellipsoid:
        """The same ellipsoid with every semi-axis raised to at least ``r_min``."""
        return Ellipsoid(
            self.center, np.maximum(self.radii, r_min), self.rotation, self.owner, self.group
        )

    def sdf(self, x, y, z) -> np.ndarray:
        """Approximate signed distance (``k0 (k0 - 1) / k1``) at broadcastable ``x, y, z``."""
        dx, dy, dz = x - self.center[0], y - self.center[1], z - self.center[2]
        r = self.rotation
        k0 = 0.0
        k1 = 0.0
        for i in range(3):
            q = dx * r[0, i] + dy * r[1, i] + dz * r[2, i]
            k0 = k0 + (q / self.radii[i]) ** 2
            k1 = k1 + (q / self.radii[i] ** 2) ** 2
        k0 = np.sqrt(k0)
        k1 = np.sqrt(k1)
        inside = -float(np.min(self.radii))
        return np.where(k1 > 1e-9, k0 * (k0 - 1.0) / np.maximum(k1, 1e-9), inside)


Primitive = Capsule | Ellipsoid


def primitive_distances(primitives, points: np.ndarray) -> np.ndarray:
    """Signed distance of every point to every primitive.

    Parameters
    ----------
    primitives : sequence of Capsule or Ellipsoid
        P primitives.
    points : (N, 3) array of float

    Returns
    -------
    (N, P) array of float64
    """
    p = np.asarray(points, dtype=np.float64)
    out = np.empty((len(p), len(primitives)))
    for i, prim in enumerate(primitives):
        out[:, i] = prim.sdf(p[:, 0], p[:, 1], p[:, 2])
    return out
