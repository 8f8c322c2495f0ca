"""Outfits (``shape="varied"``): which separate pieces a character wears, and their weights.

:func:`dress` puts :mod:`.pieces` on a meshed, painted body: bipeds get helmets or hair
caps, eyes, tunics, chest plates, belts, sleeves, bracers, trousers, boots, shoulder pads,
skirts, capes, backpacks and props held in the hands (swords, staffs, shields); animals get
eyes, collars, saddles, armour plates, horns, leg bands, shells, rings and fin sails. Each
item is drawn with its own probability from the shape knob's random stream. Shells and
bands are fitted to the body they cover: a tube's section at each ring is measured from the
body vertices moved mostly by the joints it covers, then grown or shrunk by a random
factor, so some pieces float just off the skin and others cut into it. Many are open
surfaces (caps short of a full ellipsoid, tubes without end caps, sheets).

Ground-truth weights (:func:`piece_weights`) follow the painter (:mod:`.painter`): a rigid
piece (a helmet, a sword, a plate) is moved by the one joint it is attached to, like the
primitive a joint owns; a skinned piece (a sleeve, a cape, a saddle) takes, vertex by
vertex, the weights of the nearest body vertex moved mostly by the joints it follows. No
joint is added or moved: the skeleton is the body's.

Lesson 00 tours the base zoo; the varied shape is not in a lesson yet (its measures
beside the real characters are in ``data_samples/README.md``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from ..skeleton import Skeleton
from .builder import X, Y, Z, frame_from, unit
from .pieces import Piece, box, cap, ring_frames, sheet, torus, tube
from .primitives import Ellipsoid


class _Body:
    """What the outfit makers read: joints by name, owned ellipsoids, fitted sections."""

    def __init__(self, skeleton: Skeleton, primitives, vertices, weights):
        self.skeleton = skeleton
        self.index = {n: i for i, n in enumerate(skeleton.names)}
        self.primitives = primitives
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.main = np.asarray(weights).argmax(axis=1)  # the joint moving each vertex most
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.size = float((hi - lo).max())
        self.bottom = float(lo[2])

    def joint(self, name: str) -> int | None:
        return self.index.get(name)

    def has(self, *names: str) -> bool:
        return all(n in self.index for n in names)

    def pos(self, name_or_index) -> np.ndarray:
        j = self.index[name_or_index] if isinstance(name_or_index, str) else name_or_index
        return self.skeleton.joints[j]

    def ids(self, *names: str) -> tuple[int, ...]:
        return tuple(self.index[n] for n in names if n in self.index)

    def prefixed(self, prefix: str) -> list[int]:
        """Joints whose name starts with ``prefix``, in index order."""
        return [i for n, i in self.index.items() if n.startswith(prefix)]

    def ellipsoid(self, name: str) -> Ellipsoid | None:
        """The largest ellipsoid owned by joint ``name``."""
        j = self.index.get(name)
        owned = [p for p in self.primitives if isinstance(p, Ellipsoid) and p.owner == j]
        return max(owned, key=lambda p: float(np.prod(p.radii)), default=None)

    def sections(self, path, joints, reference=X, quantile: float = 0.95) -> np.ndarray | None:
        """(n, 2) semi-axes along ``u, v`` of the body's section at each point of ``path``,
        ``None`` when the body has too few vertices there.

        A point's section is the ``quantile`` of the distances across the path of the body
        vertices moved mostly by ``joints`` that lie in a slab around the point and nearer
        to it than to any other point of the path (so a bent limb's other segment, which
        crosses the slab further away, does not count)."""
        path = np.asarray(path, dtype=np.float64)
        t, u, v = ring_frames(path, reference)
        pts = self.vertices[np.isin(self.main, joints)]
        if len(pts) < 8:
            return None
        half = 0.6 * float(np.linalg.norm(np.diff(path, axis=0), axis=1).mean())
        half = max(half, 0.01 * self.size)
        _, ring = cKDTree(path).query(pts)
        out = np.full((len(path), 2), np.nan)
        for k in range(len(path)):
            o = pts - path[k]
            near = (np.abs(o @ t[k]) < half) & (ring == k)
            if near.sum() >= 4:
                out[k] = np.quantile(np.abs(o[near] @ np.stack([u[k], v[k]], 1)), quantile, 0)
        ok = np.flatnonzero(np.isfinite(out[:, 0]))
        if len(ok) == 0:
            return None
        k = np.arange(len(path))
        return np.stack([np.interp(k, ok, out[ok, i]) for i in range(2)], 1)


def _along(points, t0: float, t1: float, n: int) -> np.ndarray:
    """(n, 3) points evenly spaced by arc length between fractions ``t0`` and ``t1`` of a
    polyline."""
    p = np.asarray(points, dtype=np.float64)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    at = np.linspace(t0, t1, n) * s[-1]
    return np.stack([np.interp(at, s, p[:, i]) for i in range(3)], 1)


def _support(e: Ellipsoid, direction) -> float:
    """The ellipsoid's extent from its centre along a unit ``direction``."""
    return float(np.linalg.norm(e.radii * (e.rotation.T @ direction)))


def _surface_point(e: Ellipsoid, direction) -> np.ndarray:
    """Where the ray from the centre along ``direction`` leaves the ellipsoid."""
    d = unit(direction)
    return e.center + d / float(np.linalg.norm((e.rotation.T @ d) / e.radii))


# ---------------------------------------------------------------------- generic items
def _pole_frame(pole) -> np.ndarray:
    """A right-handed frame whose third column is ``pole``."""
    p = unit(pole)
    e0 = unit(np.cross(Y if abs(p @ Y) < 0.9 else X, p))
    return np.stack([e0, np.cross(p, e0), p], 1)


def _shell(b: _Body, name: str, pole, scale, polar_max, kind, rigid=True) -> list[Piece]:
    """A cap over the ellipsoid of joint ``name``, its pole along ``pole``: the ellipsoid
    re-aligned with a frame whose third axis is ``pole`` (semi-axes: its extents along the
    new axes), scaled by ``scale``; rigid with the joint, or skinned following it."""
    e = b.ellipsoid(name)
    if e is None:
        return []
    rot = _pole_frame(pole)
    radii = np.array([_support(e, rot[:, i]) for i in range(3)]) * scale
    v, f = cap(e.center, radii, rot, polar_max, n_around=18, n_polar=7)
    j = b.index[name]
    return [Piece(kind, v, f, owner=j) if rigid else Piece(kind, v, f, follow=(j,))]


def _eyes(b: _Body, name: str, front, rng, size=(0.15, 0.3), spread=0.45) -> list[Piece]:
    """Two balls set into the front of joint ``name``'s ellipsoid, rigid with it."""
    e = b.ellipsoid(name)
    if e is None:
        return []
    front = unit(front)
    side = unit(np.cross(Z, front)) if abs(front @ Z) < 0.95 else X
    up = np.cross(front, side)
    r = rng.uniform(*size) * float(e.radii.min())
    lift = rng.uniform(0.1, 0.45)
    out = []
    for s in (1.0, -1.0):
        on = _surface_point(e, front + s * spread * side + lift * up)
        center = on - 0.45 * r * unit(on - e.center)
        v, f = cap(center, [r, r, r], np.eye(3), np.pi, n_around=10, n_polar=6)
        out.append(Piece("eye", v, f, owner=b.index[name]))
    return out


def _band(b: _Body, chain, mask, t0, t1, factor, kind, rigid=None, capped=False, n=7):
    """A tube around the polyline through the joints ``chain`` between fractions ``t0`` and
    ``t1``, its radius the fitted body section (vertices moved mostly by ``mask``) times
    ``factor``; rigid with joint ``rigid``, or skinned following ``mask``."""
    path = _along([b.pos(j) for j in chain], t0, t1, n)
    sec = b.sections(path, mask, quantile=0.9)
    if sec is None:
        return []
    radius = np.hypot(sec[:, 0], sec[:, 1]) / np.sqrt(2) * factor + 0.004 * b.size
    v, f = tube(path, radius, n_around=14, capped=capped)
    if rigid is None:
        return [Piece(kind, v, f, follow=tuple(mask))]
    return [Piece(kind, v, f, owner=rigid)]


def _collar(b: _Body, at, axis, mask, factor, minor, kind) -> list[Piece]:
    """A closed ring (belt, collar, scarf) around the body at ``at`` about ``axis``."""
    axis = unit(axis)
    path = np.stack([at - 0.01 * b.size * axis, at + 0.01 * b.size * axis])
    ref = X if abs(axis @ X) < 0.9 else Z
    sec = b.sections(path, mask, reference=ref)
    if sec is None:
        return []
    # torus's first semi-axis leans to the same reference as the sections' u
    v, f = torus(at, axis, sec.mean(axis=0) * factor + minor, minor)
    return [Piece(kind, v, f, follow=tuple(mask))]


def _plates(b: _Body, joints, up, rng, kind="plate") -> list[Piece]:
    """Boxes standing on the body above each of ``joints`` (armour, back plates), each
    rigid with its joint."""
    out = []
    for j in joints:
        if not b.skeleton.children[j]:
            continue
        c = b.skeleton.children[j][0]
        along = b.pos(c) - b.pos(j)
        length = float(np.linalg.norm(along))
        if length < 1e-6:
            continue
        sec = b.sections(np.stack([b.pos(j), b.pos(j) + 0.5 * along]), (j,), reference=up)
        if sec is None:
            continue
        height = rng.uniform(0.6, 1.0) * 0.05 * b.size
        rot = frame_from(along, up)
        center = b.pos(j) + 0.5 * along + (sec[0, 0] * 0.9 + 0.5 * height) * rot[:, 1]
        half = [0.45 * length, 0.5 * height, rng.uniform(0.2, 0.4) * sec[0, 1]]
        out.append(Piece(kind, *box(center, half, rot), owner=j))
    return out


# ---------------------------------------------------------------------- bipeds
def _biped(b: _Body, rng: np.random.Generator) -> list[Piece]:
    if not b.has("head", "hips", "shoulder_l", "arm_l_1", "leg_l_1"):
        return []
    out: list[Piece] = []
    chest = int(b.skeleton.parents[b.index["shoulder_l"]])
    spine = b.prefixed("spine_") or [chest]
    trunk = (b.index["hips"], *spine)
    head_dir = unit(b.pos("head_end") - b.pos("head")) if b.has("head_end") else Z
    h = rng.uniform(0, 1)  # headwear
    if h < 0.35:
        out += _shell(
            b, "head", head_dir, rng.uniform(1.08, 1.25), rng.uniform(0.5, 0.72) * np.pi, "helmet"
        )
    elif h < 0.5:
        out += _shell(b, "head", head_dir, rng.uniform(1.05, 1.15), np.pi, "helmet")
    elif h < 0.85:
        back = unit(head_dir + rng.uniform(0.3, 0.8) * Y)
        out += _shell(
            b, "head", back, rng.uniform(1.03, 1.12), rng.uniform(0.4, 0.6) * np.pi, "hair"
        )
    if rng.random() < 0.5:
        out += _eyes(b, "head", -Y, rng)
    top = b.pos(chest) + 0.3 * (b.pos(chest) - b.pos(spine[0]))
    if rng.random() < 0.55:  # a tunic from below the hips to the chest
        path = _along(
            [b.pos("hips") - 0.06 * b.size * Z] + [b.pos(j) for j in spine] + [top], 0, 1, 8
        )
        sec = b.sections(path, trunk, reference=X)
        if sec is not None:
            v, f = tube(path, sec * rng.uniform(0.97, 1.15) + 0.004 * b.size, n_around=18)
            out.append(Piece("tunic", v, f, follow=trunk))
    if rng.random() < 0.35:
        out += _shell(
            b,
            b.skeleton.names[chest],
            -Y,
            rng.uniform(1.05, 1.2),
            rng.uniform(0.3, 0.5) * np.pi,
            "chest_plate",
        )
    if rng.random() < 0.6:  # a belt with a buckle
        at = b.pos("hips") + rng.uniform(0.0, 0.05) * b.size * Z
        ring = _collar(
            b, at, Z, trunk[:2], rng.uniform(1.0, 1.1), rng.uniform(0.008, 0.016) * b.size, "belt"
        )
        out += ring
        if ring:
            front = ring[0].vertices[np.argmin(ring[0].vertices[:, 1])]
            half = np.array([0.03, 0.008, 0.025]) * b.size
            out.append(Piece("buckle", *box(front, half, np.eye(3)), owner=b.index["hips"]))
    sleeves, bracers = rng.random() < 0.5, rng.random() < 0.35
    trousers, boots = rng.random() < 0.45, rng.random() < 0.45
    pads = rng.random() < 0.3
    for side in ("l", "r"):
        a1, a2, hand = b.ids(f"arm_{side}_1", f"arm_{side}_2", f"hand_{side}")
        if sleeves:
            out += _band(
                b,
                (a1, a2, hand),
                (a1, a2),
                0.02,
                rng.uniform(0.35, 0.95),
                rng.uniform(0.98, 1.35),
                "sleeve",
            )
        if bracers:
            out += _band(
                b, (a2, hand), (a2,), 0.45, 0.95, rng.uniform(1.05, 1.4), "bracer", rigid=a2, n=5
            )
        if pads:
            up = unit(Z + 0.6 * unit(b.pos(a1) - b.pos(chest)))
            r = 1.6 * _radius(b, a1)
            v, f = cap(
                b.pos(a1) + 0.3 * r * up,
                [r, r, 0.8 * r],
                _pole_frame(up),
                rng.uniform(0.35, 0.5) * np.pi,
                n_around=14,
                n_polar=5,
            )
            out.append(Piece("shoulder_pad", v, f, owner=a1))
        l1, l2, foot, toe = b.ids(f"leg_{side}_1", f"leg_{side}_2", f"foot_{side}", f"toe_{side}")
        if trousers:
            out += _band(
                b,
                (l1, l2, foot),
                (l1, l2),
                0.0,
                rng.uniform(0.5, 0.97),
                rng.uniform(1.0, 1.3),
                "trouser",
            )
        if boots:
            out += _band(
                b,
                (l2, foot, toe),
                (l2, foot),
                rng.uniform(0.35, 0.6),
                0.98,
                rng.uniform(1.05, 1.3),
                "boot",
                n=9,
            )
    if rng.random() < 0.25:  # a skirt from the hips
        z0 = b.pos("hips")[2] + 0.02 * b.size
        length = rng.uniform(0.25, 0.6) * max(z0 - b.bottom, 0.1 * b.size)
        path = np.stack(
            [b.pos("hips") * [1, 1, 0] + [0, 0, z0 - length * t] for t in np.linspace(0, 1, 6)]
        )
        sec = b.sections(path[:2], trunk[:1], reference=X)
        if sec is not None:
            flare = np.linspace(1.02, rng.uniform(1.2, 1.7), len(path))[:, None]
            v, f = tube(path, sec[:1] * flare, n_around=20)
            out.append(Piece("skirt", v, f, follow=trunk[:1] + b.ids("leg_l_1", "leg_r_1")))
    if rng.random() < 0.3:
        out += _cape(b, chest, trunk, rng)
    if rng.random() < 0.15:  # a backpack
        sec = b.sections(np.stack([b.pos(chest), top]), (chest,), reference=X)
        if sec is not None:
            half = np.array(
                [0.8 * sec[0, 0], 0.5 * sec[0, 1], 0.35 * np.linalg.norm(top - b.pos("hips"))]
            )
            center = 0.5 * (b.pos(chest) + top) + (sec[0, 1] + half[1] * 0.8) * Y
            out.append(Piece("backpack", *box(center, half, np.eye(3)), owner=chest))
    out += _held(b, rng)
    return out


def _radius(b: _Body, j: int) -> float:
    """The body's thickness around joint ``j``'s first bone."""
    c = b.skeleton.children[j]
    path = np.stack([b.pos(j), b.pos(c[0])]) if c else np.stack([b.pos(j), b.pos(j) + 0.01 * Z])
    sec = b.sections(_along(path, 0.2, 0.6, 3), (j,), quantile=0.9)
    return 0.03 * b.size if sec is None else float(np.hypot(*sec.mean(0)) / np.sqrt(2))


def _cape(b: _Body, chest: int, trunk, rng) -> list[Piece]:
    """An open sheet hanging from the shoulders down the back, skinned to the trunk."""
    pts = b.vertices[np.isin(b.main, trunk)]
    if len(pts) < 8:
        return []
    z_top = b.pos(chest)[2] + 0.02 * b.size
    length = rng.uniform(0.45, 0.85) * (z_top - b.bottom)
    half_w = 0.9 * float(np.abs(pts[:, 0]).max())
    back = float(pts[:, 1].max()) + rng.uniform(0.005, 0.02) * b.size
    rows, cols = 9, 7
    s = np.linspace(0, 1, rows)[:, None]  # down the cape
    x = np.linspace(-1, 1, cols)[None, :] * half_w * (1 + rng.uniform(0.1, 0.5) * s)
    y = back + rng.uniform(0.05, 0.2) * length * s**1.5 + 0.2 * half_w * (1 - (x / half_w) ** 2)
    z = np.broadcast_to(z_top - length * s, x.shape)
    grid = np.stack([x + b.pos(chest)[0], np.broadcast_to(y, x.shape), z], -1)
    return [Piece("cape", *sheet(grid), follow=tuple(trunk))]


def _held(b: _Body, rng) -> list[Piece]:
    """Props in the hands: a sword or a staff in one, a shield on the other forearm."""
    out: list[Piece] = []
    side = "r" if rng.random() < 0.7 else "l"
    other = "l" if side == "r" else "r"
    hand, end = b.index[f"hand_{side}"], b.index[f"hand_{side}_end"]
    grip = 0.5 * (b.pos(hand) + b.pos(end))
    d = unit(b.pos(end) - b.pos(hand))
    forward = -Y - (-Y @ d) * d
    forward = unit(forward) if np.linalg.norm(forward) > 0.2 else unit(Z - (Z @ d) * d)
    prop = rng.uniform()
    if prop < 0.35:  # a sword: grip, guard and blade, pointing forward out of the fist
        blade = rng.uniform(0.18, 0.35) * b.size
        width = rng.uniform(0.018, 0.03) * b.size
        rot = frame_from(forward, d)
        v, f = tube(
            np.stack([grip - 0.04 * b.size * forward, grip + 0.03 * b.size * forward]),
            np.full(2, 0.3 * width),
            n_around=8,
            capped=True,
        )
        out.append(Piece("sword", v, f, owner=hand))
        out.append(
            Piece(
                "sword",
                *box(
                    grip + 0.035 * b.size * forward, [0.006 * b.size, 2.2 * width, 0.6 * width], rot
                ),
                owner=hand,
            )
        )
        out.append(
            Piece(
                "sword",
                *box(
                    grip + (0.04 * b.size + 0.5 * blade) * forward,
                    [0.5 * blade, width, 0.2 * width],
                    rot,
                ),
                owner=hand,
            )
        )
    elif prop < 0.5:  # a staff through the fist
        up = Z - (Z @ d) * d
        up = unit(up) if np.linalg.norm(up) > 0.2 else forward
        length = rng.uniform(0.5, 0.9) * b.size
        path = np.stack([grip - 0.35 * length * up, grip + 0.65 * length * up])
        v, f = tube(path, np.full(2, rng.uniform(0.008, 0.014) * b.size), n_around=8, capped=True)
        out.append(Piece("staff", v, f, owner=hand))
    if rng.random() < 0.35:  # a shield on the other forearm
        a2, hand2 = b.index[f"arm_{other}_2"], b.index[f"hand_{other}"]
        fore = unit(b.pos(hand2) - b.pos(a2))
        s = 1.0 if other == "l" else -1.0
        out_dir = s * X - (s * X @ fore) * fore
        out_dir = unit(out_dir) if np.linalg.norm(out_dir) > 0.2 else forward
        center = 0.5 * (b.pos(a2) + b.pos(hand2)) + (_radius(b, a2) + 0.012 * b.size) * out_dir
        radius = rng.uniform(0.08, 0.15) * b.size
        thick = 0.012 * b.size
        path = np.stack([center - thick * out_dir, center + thick * out_dir])
        v, f = tube(path, np.full(2, radius), n_around=20, capped=True)
        out.append(Piece("shield", v, f, owner=a2))
    return out


# ---------------------------------------------------------------------- animals
def _four_legged(b: _Body, rng) -> list[Piece]:
    if not b.has("hips", "head", "neck_1"):
        return []
    out: list[Piece] = []
    spine = b.prefixed("spine_")
    chest = spine[-1] if spine else b.index["hips"]
    head_e = b.ellipsoid("head")
    front = head_e.rotation[:, 0] if head_e is not None else -Y
    if rng.random() < 0.7:
        out += _eyes(b, "head", front, rng, size=(0.2, 0.35), spread=0.8)
    if rng.random() < 0.35:
        n1 = b.index["neck_1"]
        c = b.skeleton.children[n1]
        axis = b.pos(c[0]) - b.pos(n1) if c else Z
        out += _collar(
            b,
            b.pos(n1) + 0.3 * axis,
            axis,
            (n1, chest),
            rng.uniform(1.0, 1.12),
            rng.uniform(0.008, 0.016) * b.size,
            "collar",
        )
    dragon = b.has("wing_l_1")
    if spine and rng.random() < (0.25 if dragon else 0.35):
        mid = b.skeleton.names[spine[len(spine) // 2]]
        out += _shell(
            b,
            mid,
            Z,
            rng.uniform(1.04, 1.15),
            rng.uniform(0.25, 0.42) * np.pi,
            "saddle",
            rigid=False,
        )
    if rng.random() < (0.5 if dragon else 0.25):
        out += _plates(b, spine + b.prefixed("tail_")[:-1], Z, rng, "back_plate")
    if not dragon and rng.random() < 0.3 and head_e is not None:  # horns
        for s in (1.0, -1.0):
            base = _surface_point(head_e, Z + 0.5 * s * X)
            tip_dir = unit(Z + s * rng.uniform(0.3, 1.0) * X + rng.uniform(-0.3, 0.5) * Y)
            length = rng.uniform(0.6, 1.6) * float(head_e.radii.min())
            r0 = rng.uniform(0.15, 0.3) * float(head_e.radii.min())
            path = np.stack(
                [base - 0.3 * r0 * tip_dir + t * length * tip_dir for t in np.linspace(0, 1, 5)]
            )
            v, f = tube(path, np.linspace(r0, 0.15 * r0, 5), n_around=10, capped=True)
            out.append(Piece("horn", v, f, owner=b.index["head"]))
    if rng.random() < 0.3:
        for j in b.prefixed("leg_"):
            if b.skeleton.names[j].endswith("_2"):
                c = b.skeleton.children[j]
                if c:
                    out += _band(
                        b,
                        (j, c[0]),
                        (j,),
                        0.3,
                        0.7,
                        rng.uniform(1.05, 1.3),
                        "leg_band",
                        rigid=j,
                        n=4,
                    )
    return out


def _bird(b: _Body, rng) -> list[Piece]:
    if not b.has("head", "neck_1", "hips"):
        return []
    out: list[Piece] = []
    head_e = b.ellipsoid("head")
    front = head_e.rotation[:, 0] if head_e is not None else -Y
    if rng.random() < 0.8:
        out += _eyes(b, "head", front, rng, size=(0.2, 0.35), spread=0.9)
    if rng.random() < 0.2:
        out += _shell(b, "head", Z, rng.uniform(1.05, 1.2), rng.uniform(0.3, 0.5) * np.pi, "helmet")
    if rng.random() < 0.3:
        n1 = b.index["neck_1"]
        axis = b.pos(b.skeleton.children[n1][0]) - b.pos(n1)
        out += _collar(
            b,
            b.pos(n1) + 0.5 * axis,
            axis,
            (n1,),
            rng.uniform(1.0, 1.15),
            rng.uniform(0.01, 0.02) * b.size,
            "scarf",
        )
    if rng.random() < 0.4:
        for side in ("l", "r"):
            j = b.joint(f"leg_{side}_2")
            if j is not None and b.skeleton.children[j]:
                out += _band(
                    b,
                    (j, b.skeleton.children[j][0]),
                    (j,),
                    0.2,
                    0.6,
                    rng.uniform(1.1, 1.5),
                    "leg_band",
                    rigid=j,
                    n=4,
                )
    if rng.random() < 0.15:
        out += _plates(b, b.ids("hips", "spine_1"), Z, rng, "saddlebag")
    return out


def _fish(b: _Body, rng) -> list[Piece]:
    if not b.has("head", "root"):
        return []
    out: list[Piece] = []
    head_e = b.ellipsoid("head")
    front = head_e.rotation[:, 0] if head_e is not None else -Y
    if rng.random() < 0.85:
        out += _eyes(b, "head", front, rng, size=(0.15, 0.3), spread=1.2)
    spine = b.prefixed("spine_")
    if spine and rng.random() < 0.4:  # a sail: an open fin sheet along the back
        chain = [b.index["root"]] + spine[: max(2, len(spine) // 2)]
        pts = _along([b.pos(j) for j in chain], 0.05, 0.95, 8)
        sec = b.sections(pts, tuple(chain), reference=Z)
        if sec is not None:
            height = rng.uniform(0.5, 1.2) * float(sec[:, 0].max())
            rise = np.sin(np.linspace(0, np.pi, len(pts))) * height
            base = pts + 0.8 * sec[:, :1] * Z
            grid = np.stack([base, base + 0.5 * rise[:, None] * Z, base + rise[:, None] * Z], 1)
            out.append(Piece("fin_sail", *sheet(grid), follow=tuple(chain)))
    if spine and rng.random() < 0.25:  # plates along both flanks
        out += _plates(b, spine[:-1], X, rng, "scale_plate")
        out += _plates(b, spine[:-1], -X, rng, "scale_plate")
    return out


def _snake(b: _Body, rng) -> list[Piece]:
    if not b.has("head"):
        return []
    out: list[Piece] = []
    head_e = b.ellipsoid("head")
    front = head_e.rotation[:, 0] if head_e is not None else -Y
    if rng.random() < 0.85:
        out += _eyes(b, "head", front, rng, size=(0.2, 0.35), spread=0.9)
    spine = b.prefixed("spine_")
    if len(spine) > 4 and rng.random() < 0.4:  # open rings around every few bones
        step = int(rng.integers(3, 7))
        for j in spine[1:-2:step]:
            c = b.skeleton.children[j]
            if c:
                out += _band(
                    b, (j, c[0]), (j,), 0.2, 0.8, rng.uniform(1.05, 1.3), "ring", rigid=j, n=3
                )
    if len(spine) > 3 and rng.random() < 0.3:  # a rattle of closed beads at the tail
        for j in spine[-4:-1]:
            r = 1.2 * _radius(b, j)
            v, f = cap(b.pos(j), [r, r, r], np.eye(3), np.pi, n_around=10, n_polar=6)
            out.append(Piece("rattle", v, f, owner=j))
    return out


def _spider(b: _Body, rng) -> list[Piece]:
    if not b.has("thorax", "abdomen"):
        return []
    out: list[Piece] = []
    if rng.random() < 0.85:
        e = b.ellipsoid("thorax")
        n = int(rng.integers(2, 5))
        for k in range(n):
            lift = 0.3 + 0.25 * k
            for s in (1.0, -1.0):
                on = _surface_point(e, -Y + s * (0.2 + 0.15 * k) * X + lift * Z)
                r = rng.uniform(0.06, 0.12) * float(e.radii.min())
                v, f = cap(on, [r, r, r], np.eye(3), np.pi, n_around=8, n_polar=5)
                out.append(Piece("eye", v, f, owner=b.index["thorax"]))
    if rng.random() < 0.4:
        out += _shell(
            b, "abdomen", Z, rng.uniform(1.03, 1.12), rng.uniform(0.3, 0.5) * np.pi, "carapace"
        )
    if rng.random() < 0.3:
        for j in b.prefixed("leg_"):
            if b.skeleton.names[j].endswith("_2") and b.skeleton.children[j]:
                out += _band(
                    b,
                    (j, b.skeleton.children[j][0]),
                    (j,),
                    0.3,
                    0.7,
                    rng.uniform(1.1, 1.4),
                    "leg_band",
                    rigid=j,
                    n=3,
                )
    return out


def _octopus(b: _Body, rng) -> list[Piece]:
    if not b.has("body", "mantle"):
        return []
    out: list[Piece] = []
    if rng.random() < 0.85:
        out += _eyes(b, "mantle", -Y, rng, size=(0.15, 0.28), spread=0.7)
    if rng.random() < 0.25:
        e = b.ellipsoid("mantle")
        out += _shell(
            b,
            "mantle",
            e.rotation[:, 2],
            rng.uniform(1.03, 1.12),
            rng.uniform(0.3, 0.45) * np.pi,
            "hat",
        )
    if rng.random() < 0.3:
        for j in b.prefixed("tentacle_"):
            if b.skeleton.names[j].endswith("_2") and b.skeleton.children[j]:
                out += _band(
                    b,
                    (j, b.skeleton.children[j][0]),
                    (j,),
                    0.2,
                    0.8,
                    rng.uniform(1.05, 1.3),
                    "ring",
                    rigid=j,
                    n=3,
                )
    return out


#: Family name -> its outfit maker.
OUTFITS: dict[str, Callable[[_Body, np.random.Generator], list[Piece]]] = {
    "biped": _biped,
    "quadruped": _four_legged,
    "bird": _bird,
    "fish": _fish,
    "snake": _snake,
    "spider": _spider,
    "octopus": _octopus,
    "dragon": _four_legged,
}


def dress(family: str, skeleton: Skeleton, primitives, vertices, weights, rng) -> list[Piece]:
    """The separate pieces a character of ``family`` wears (see the module docstring).

    Parameters
    ----------
    family : str
    skeleton : Skeleton
        J joints, in the builder's frame.
    primitives : sequence of Capsule or Ellipsoid
        The body's primitives as meshed.
    vertices : (V, 3) array
        The body mesh's vertices.
    weights : (V, J) array
        Their painted weights.
    rng : numpy Generator
        The shape knob's stream.

    Returns
    -------
    list of Piece
    """
    return OUTFITS[family](_Body(skeleton, primitives, vertices, weights), rng)


def piece_weights(piece: Piece, vertices, weights) -> np.ndarray:
    """(n, J) weights of a piece's vertices: one-hot on a rigid piece's joint, else the
    row of the nearest body vertex moved mostly by one of the joints it follows.

    Parameters
    ----------
    piece : Piece
    vertices : (V, 3) array
        Body vertices.
    weights : (V, J) array
        Their weights.
    """
    weights = np.asarray(weights)
    if piece.owner >= 0:
        out = np.zeros((len(piece.vertices), weights.shape[1]))
        out[:, piece.owner] = 1.0
        return out
    main = weights.argmax(axis=1)
    candidates = np.flatnonzero(np.isin(main, piece.follow)) if piece.follow else []
    if len(candidates) == 0:
        candidates = np.arange(len(vertices))
    _, nearest = cKDTree(np.asarray(vertices)[candidates]).query(piece.vertices)
    return weights[candidates[nearest]]


def join(mesh: trimesh.Trimesh, weights, pieces) -> tuple[trimesh.Trimesh, np.ndarray]:
    """The body mesh with the pieces appended (body vertices first, in order), and the
    weights of all vertices ((V + sum n, J))."""
    vertices, faces, rows = [np.asarray(mesh.vertices)], [np.asarray(mesh.faces)], [weights]
    offset = len(vertices[0])
    for p in pieces:
        vertices.append(p.vertices)
        faces.append(p.faces + offset)
        rows.append(piece_weights(p, mesh.vertices, weights))
        offset += len(p.vertices)
    out = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)
    return out, np.concatenate(rows)
