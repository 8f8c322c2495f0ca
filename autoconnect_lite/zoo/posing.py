"""The contact pose (``make_character(..., pose="contact")``): the same character in near contact.

The paper's hard skinning cases are characters whose parts touch: hands resting on the
thighs, arms against the torso, legs together, a tail curled down against the legs, wings
folded along the flanks, tentacles hanging together, a snake coiled with its turns
touching. This module poses a zoo character into such a pose without repainting it:

1. a family rule (:data:`FAMILY_POSES`) asks, joint by joint, where a bone should point
   (:class:`Poser`: "aim the upper arm at the elbow target", "aim every spine bone along a
   spiral"); solving those root to leaves gives each joint a local rotation about its rest
   position, the pose of DESIGN §7;
2. the mesh is moved by linear blend skinning with the rest pose's ground-truth weights
   (:func:`autoconnect_lite.lbs.linear_blend_skinning`) and the joints by their parents'
   transforms (:func:`autoconnect_lite.lbs.posed_joints`): contact changes distances, not
   which bone moves a vertex;
3. the posed mesh must be valid (:func:`pose_is_valid`: positive volume, no face turned
   by more than 90 degrees from its rest normal carried by its blended rotation); when it is
   not, the angles of the joints that turn the inverted faces are scaled down step by
   step, then, if need be, every angle by the factors of :data:`ANGLE_SCALES`, until it is
   (the rest pose, factor 0, always is; :func:`reduce_until_valid`);
4. the result is normalized again (DESIGN §1).

Everything is deterministic: a pose depends on the rest character alone.

Explained in lesson 00 (and lesson 05, where these characters are the hard cases).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from .. import lbs
from ..character import Character, normalize
from ..skeleton import Skeleton, handle_distances
from .builder import X, Y, Z, rotation, unit

#: Angle factors tried in turn until the posed mesh is valid (0 is the rest pose).
ANGLE_SCALES = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0)
#: Rounds of reducing only the joints that turn inverted faces, and the factor per round.
REDUCTION_ROUNDS = 40
REDUCTION_STEP = 0.8
#: A face is inverted when its normal turns more than 90 degrees plus this (degrees) from
#: its rest normal carried by the face's blended rotation.
FLIP_TOLERANCE_DEG = 1.0


def align(a, b) -> np.ndarray:
    """(3, 3) smallest rotation taking the direction of ``a`` to that of ``b``."""
    a, b = unit(a), unit(b)
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.clip(a @ b, -1.0, 1.0))
    if s < 1e-9:
        if c > 0:
            return np.eye(3)
        perp = np.cross(a, X if abs(a[0]) < 0.9 else Y)
        return rotation(perp, np.pi)
    return rotation(axis, np.arctan2(s, c))


class Poser:
    """Collects bone targets and solves them into local joint rotations (DESIGN §7).

    A target says where the bone from a joint to one of its children should point in the
    world, either a direction or a point (relative to the joint's posed position); an
    optional roll turns the joint about that bone so that a rest-frame vector points as
    near as possible to a wanted one. Joints without a target keep their rest rotation
    relative to their parent (they move rigidly with it).

    Parameters
    ----------
    skeleton : Skeleton
        The rest skeleton, with joint names.
    """

    def __init__(self, skeleton: Skeleton):
        self.skeleton = skeleton
        self.index = {n: i for i, n in enumerate(skeleton.names or ())}
        self.rest = skeleton.joints
        self.children: dict[int, list[int]] = {}
        for p, c in skeleton.bones:
            self.children.setdefault(int(p), []).append(int(c))
        self._targets: dict[int, tuple] = {}

    def has(self, name: str) -> bool:
        return name in self.index

    def position(self, name: str) -> np.ndarray:
        """(3,) rest position of a joint."""
        return self.rest[self.index[name]]

    def length(self, name: str, child: str | None = None) -> float:
        """Rest length of the bone from ``name`` to ``child`` (default its first child)."""
        j = self.index[name]
        c = self.index[child] if child else self.children[j][0]
        return float(np.linalg.norm(self.rest[c] - self.rest[j]))

    def aim(
        self,
        name: str,
        direction=None,
        point=None,
        child: str | None = None,
        roll: tuple | None = None,
    ) -> None:
        """Ask the bone ``name -> child`` to point along ``direction`` or at ``point``.

        ``roll = (rest_vector, wanted_vector)``: then turn about the bone so that
        ``rest_vector`` (in the rest frame, carried by the joint) lies as near as possible
        to ``wanted_vector``. Names that are not in the skeleton and leaves are ignored.
        """
        j = self.index.get(name)
        if j is None or j not in self.children:
            return
        c = self.index[child] if child else self.children[j][0]
        self._targets[j] = (c, direction, point, roll)

    def solve(self) -> tuple[np.ndarray, np.ndarray]:
        """Local rotations (J, 3, 3) and the posed joint positions (J, 3) they give."""
        n = self.skeleton.n_joints
        world = np.tile(np.eye(3), (n, 1, 1))
        local = np.tile(np.eye(3), (n, 1, 1))
        pos = self.rest.copy()
        parents = self.skeleton.parents
        for j in self.skeleton.bfs_order:
            p = parents[j]
            if p >= 0:
                world[j] = world[p]
                pos[j] = pos[p] + world[p] @ (self.rest[j] - self.rest[p])
            if j in self._targets:
                c, direction, point, roll = self._targets[j]
                want = np.asarray(
                    direction if point is None else np.asarray(point) - pos[j], dtype=np.float64
                )
                bone = world[j] @ (self.rest[c] - self.rest[j])
                if np.linalg.norm(want) > 1e-9 and np.linalg.norm(bone) > 1e-9:
                    world[j] = align(bone, want) @ world[j]
                    if roll is not None:
                        world[j] = (
                            _roll(
                                unit(want),
                                world[j] @ np.asarray(roll[0], float),
                                np.asarray(roll[1], float),
                            )
                            @ world[j]
                        )
            local[j] = world[j] if p < 0 else world[p].T @ world[j]
        return local, pos


def _roll(axis, current, wanted) -> np.ndarray:
    """Rotation about ``axis`` taking ``current``'s component across it to ``wanted``'s."""
    a = current - (current @ axis) * axis
    b = wanted - (wanted @ axis) * axis
    if np.linalg.norm(a) < 1e-9 or np.linalg.norm(b) < 1e-9:
        return np.eye(3)
    a, b = unit(a), unit(b)
    return rotation(axis, np.arctan2(np.cross(a, b) @ axis, a @ b))


def joint_thickness(character: Character) -> np.ndarray:
    """(J,) the body's radius around each joint's handle: the median distance from the
    vertices it mostly moves (weight >= 0.5) to its handle (0 for joints owning none)."""
    d = handle_distances(character.vertices, character.skeleton)
    w = character.weights
    out = np.zeros(character.skeleton.n_joints)
    for j in range(len(out)):
        m = w[:, j] >= 0.5
        if m.any():
            out[j] = float(np.median(d[m, j]))
    return out


# ------------------------------------------------------------------ validity
def face_normals(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (F, 3) and areas (F,) of a triangle mesh."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area = 0.5 * np.linalg.norm(n, axis=1)
    return n / np.maximum(2 * area, 1e-300)[:, None], area


def inverted_faces(
    rest_vertices, posed_vertices, faces, skeleton: Skeleton, weights, rotations
) -> np.ndarray:
    """Faces turned over by a pose.

    A face's expected normal is its rest normal carried by the face's blended rotation
    (the mean over its three vertices of ``sum_j W_vj G_j``, DESIGN §7's linear parts);
    the face is inverted when its posed normal is more than ``90 + FLIP_TOLERANCE_DEG``
    degrees from that. Faces of (numerically) zero rest area are never counted.

    Parameters
    ----------
    rest_vertices, posed_vertices : (V, 3) arrays
    faces : (F, 3) int array
    skeleton : Skeleton
        The rest skeleton (J joints).
    weights : (V, J) array
    rotations : (J, 3, 3) array
        The pose.

    Returns
    -------
    (F,) array of bool
    """
    n0, a0 = face_normals(rest_vertices, faces)
    n1, _ = face_normals(posed_vertices, faces)
    m = lbs.skinning_matrices(skeleton, rotations)[:, :3, :3]  # (J, 3, 3)
    f = np.asarray(faces)
    w_face = np.asarray(weights, dtype=np.float64)[f].mean(axis=1)  # (F, J)
    blend = np.einsum("fj,jab->fab", w_face, m)
    expected = np.einsum("fab,fb->fa", blend, n0)
    expected /= np.maximum(np.linalg.norm(expected, axis=1, keepdims=True), 1e-300)
    cos = (n1 * expected).sum(axis=1)
    limit = -np.sin(np.deg2rad(FLIP_TOLERANCE_DEG))
    scale = np.median(a0[a0 > 0]) if (a0 > 0).any() else 1.0
    return (cos < limit) & (a0 > 1e-6 * scale)


def pose_is_valid(
    rest_vertices, posed_vertices, faces, skeleton: Skeleton, weights, rotations
) -> bool:
    """A pose is valid when the posed mesh keeps a positive signed volume and no face is
    inverted (:func:`inverted_faces`)."""
    posed = trimesh.Trimesh(posed_vertices, faces, process=False)
    if not posed.volume > 0:
        return False
    return not inverted_faces(
        rest_vertices, posed_vertices, faces, skeleton, weights, rotations
    ).any()


def scale_rotations(rotations, factor: float) -> np.ndarray:
    """(J, 3, 3) rotations with every angle multiplied by ``factor`` (same axes)."""
    r = Rotation.from_matrix(np.asarray(rotations, dtype=np.float64))
    return Rotation.from_rotvec(r.as_rotvec() * factor).as_matrix()


# ------------------------------------------------------------------ the pose
def contact_rotations(character: Character) -> np.ndarray:
    """(J, 3, 3) the family's contact pose of a rest character (before any reduction)."""
    rule = FAMILY_POSES.get(character.family or "")
    if rule is None:
        raise ValueError(
            f"no contact pose for family {character.family!r}; "
            f"the families with one are {', '.join(FAMILY_POSES)}"
        )
    poser = Poser(character.skeleton)
    rule(poser, joint_thickness(character))
    return poser.solve()[0]


def contact_pose(character: Character) -> Character:
    """The character posed into near contact, with the same weights (DESIGN §7).

    Parameters
    ----------
    character : Character
        A rest zoo character (``family`` set), normalized.

    Returns
    -------
    Character
        Mesh: the LBS-posed rest mesh (same faces, vertices in order); skeleton: the
        posed joints (same parents and names); weights: unchanged; normalized again.
        The pose is the family's contact pose (:func:`contact_rotations`) reduced by
        :func:`reduce_until_valid`.
    """
    sk, w = character.skeleton, character.weights
    rot, posed = reduce_until_valid(character, contact_rotations(character))
    joints = lbs.posed_joints(sk, rot)
    mesh = trimesh.Trimesh(posed, np.asarray(character.mesh.faces), process=False)
    mesh, skeleton, _ = normalize(mesh, sk.with_joints(joints))
    return Character(mesh, skeleton, w, family=character.family)


def reduce_until_valid(
    character: Character, rotations, max_rounds: int = REDUCTION_ROUNDS
) -> tuple[np.ndarray, np.ndarray]:
    """Scale a pose's angles down until the posed mesh is valid (:func:`pose_is_valid`).

    First, for up to ``max_rounds`` rounds, only the joints that turn the inverted faces
    are reduced: for every inverted face, of the tree branches joining the joints that
    weigh its vertices (below their deepest common ancestor: the rotations that differ
    across the face), the one whose angles add up to most has its angles multiplied by
    :data:`REDUCTION_STEP` (a face that bridges two parts fused in the rest mesh, a hand
    on a hip, keeps the part that moves least where it was). If faces are still inverted, every angle of that
    pose is scaled by the factors of :data:`ANGLE_SCALES` in turn (factor 0, the rest pose,
    is always valid). Deterministic.

    Parameters
    ----------
    character : Character
        The rest character (V vertices, J joints).
    rotations : (J, 3, 3) array
        The wanted pose (local rotations, DESIGN §7).
    max_rounds : int

    Returns
    -------
    rotations : (J, 3, 3) array
        The pose applied.
    vertices : (V, 3) array
        The posed vertices.
    """
    sk, w = character.skeleton, character.weights
    rest_v = character.vertices
    faces = np.asarray(character.mesh.faces)
    rotvec = Rotation.from_matrix(np.asarray(rotations, dtype=np.float64)).as_rotvec()
    factor = np.ones(sk.n_joints)
    ancestors = _ancestor_lists(sk.parents)
    for _ in range(max_rounds + 1):
        rot = Rotation.from_rotvec(rotvec * factor[:, None]).as_matrix()
        posed = lbs.linear_blend_skinning(rest_v, sk, w, rot)
        bad = inverted_faces(rest_v, posed, faces, sk, w, rot)
        if not bad.any():
            posed_mesh = trimesh.Trimesh(posed, faces, process=False)
            if posed_mesh.volume > 0:
                return rot, posed
            break
        turned = np.zeros(sk.n_joints, dtype=bool)
        angle = np.linalg.norm(rotvec, axis=1) * factor
        for members in sorted({tuple(np.flatnonzero(w[f].sum(axis=0) > 0)) for f in faces[bad]}):
            paths = [p for p in _between(members, ancestors) if angle[p].sum() > 1e-6]
            if paths:  # reduce the branch that turns most across this face
                turned[max(paths, key=lambda p: angle[p].sum())] = True
        turned &= angle > 1e-6
        if not turned.any():
            break
        factor[turned] *= REDUCTION_STEP
    for scale in ANGLE_SCALES:
        rot = Rotation.from_rotvec(rotvec * factor[:, None] * scale).as_matrix()
        posed = lbs.linear_blend_skinning(rest_v, sk, w, rot)
        if scale == 0.0 or pose_is_valid(rest_v, posed, faces, sk, w, rot):
            return rot, posed
    raise AssertionError("unreachable: the rest pose is valid")


def _ancestor_lists(parents) -> list[list[int]]:
    """For every joint, itself and its ancestors up to the root."""
    out = []
    for j in range(len(parents)):
        chain = [j]
        while parents[chain[-1]] >= 0:
            chain.append(int(parents[chain[-1]]))
        out.append(chain)
    return out


def _between(members, ancestors) -> list[list[int]]:
    """The branches along which local rotations differ across ``members``: for each member,
    itself and its ancestors below the members' deepest common ancestor (one list each)."""
    common = set(ancestors[members[0]])
    for m in members[1:]:
        common &= set(ancestors[m])
    out = []
    for m in members:
        path = []
        for j in ancestors[m]:
            if j in common:
                break
            path.append(j)
        out.append(path)
    return out


# ------------------------------------------------------------------ family rules
def _names(poser: Poser, prefix: str, start: int = 1) -> list[str]:
    """``prefix1, prefix2, ...`` while they exist."""
    out, k = [], start
    while poser.has(f"{prefix}{k}"):
        out.append(f"{prefix}{k}")
        k += 1
    return out


def _two_bone(shoulder, target, upper: float, lower: float, pole) -> np.ndarray:
    """The elbow of a two-bone chain from ``shoulder`` reaching for ``target``."""
    s, t = np.asarray(shoulder, float), np.asarray(target, float)
    d = float(np.linalg.norm(t - s))
    d = min(max(d, 1e-6), 0.999 * (upper + lower))
    u = unit(t - s)
    a = (upper * upper - lower * lower + d * d) / (2 * d)
    h = np.sqrt(max(upper * upper - a * a, 0.0))
    q = np.asarray(pole, float) - (np.asarray(pole, float) @ u) * u
    q = unit(q) if np.linalg.norm(q) > 1e-9 else unit(np.cross(u, X))
    return s + a * u + h * q


def _thick(poser: Poser, thick: np.ndarray, name: str, fallback: float = 0.02) -> float:
    j = poser.index.get(name)
    return float(thick[j]) if j is not None and thick[j] > 0 else fallback


def _together(p: Poser, name: str, s: float, x: float) -> np.ndarray | None:
    """Aim the bone ``name -> first child`` so that the child lands at ``x`` across (the
    sagittal plane at 0), keeping its height and depth as far as the bone length allows;
    returns the child's target (``None`` when ``name`` is missing)."""
    if not p.has(name):
        return None
    top = p.position(name)
    child = p.rest[p.children[p.index[name]][0]]
    length = p.length(name)
    d = child - top
    dx = x - top[0]
    rest_yz = d[1:]
    yz = np.sqrt(max(length * length - dx * dx, 1e-12))
    yz_dir = rest_yz / np.linalg.norm(rest_yz) if np.linalg.norm(rest_yz) > 1e-9 else -Z[1:]
    target = top + np.array([dx, *(yz * yz_dir)])
    p.aim(name, point=target)
    return target


def _biped(p: Poser, thick: np.ndarray) -> None:
    """Legs together, arms against the torso with the hands resting on the thighs, a tail
    hanging against the back of the legs."""
    thighs = {}
    for side, s in (("l", 1.0), ("r", -1.0)):
        knee = _together(p, f"leg_{side}_1", s, s * 1.0 * _thick(p, thick, f"leg_{side}_1"))
        if knee is not None:
            thighs[side] = (p.position(f"leg_{side}_1"), knee)
    for side, s in (("l", 1.0), ("r", -1.0)):
        if not p.has(f"arm_{side}_1") or side not in thighs:
            continue
        shoulder = p.position(f"arm_{side}_1")
        upper, lower = p.length(f"arm_{side}_1"), p.length(f"arm_{side}_2")
        r_leg = _thick(p, thick, f"leg_{side}_1")
        r_hand = _thick(p, thick, f"hand_{side}")
        hip, knee = thighs[side]
        axis = unit(knee - hip)
        reach = 0.97 * (upper + lower)
        wrist = None
        for t in np.linspace(0.7, 0.0, 15):  # as far down the thigh as the arm reaches
            q = hip + t * (knee - hip)
            out = shoulder - q
            out = out - (out @ axis) * axis
            out = unit(out) if np.linalg.norm(out) > 1e-9 else s * X
            w = q + (r_leg + r_hand) * out
            if np.linalg.norm(w - shoulder) <= reach:
                wrist = w
                break
        if wrist is None:
            wrist = hip + (r_leg + r_hand) * s * X
        elbow = _two_bone(shoulder, wrist, upper, lower, [s * 0.6, 1.0, 0.0])
        p.aim(f"arm_{side}_1", point=elbow)
        p.aim(f"arm_{side}_2", point=wrist)
        p.aim(f"hand_{side}", axis - 0.3 * unit(wrist - hip - ((wrist - hip) @ axis) * axis))
    tail = _names(p, "tail_")
    for name in tail:
        p.aim(name, [0.0, -0.35, -1.0])


def _four_legged(p: Poser, thick: np.ndarray) -> None:
    """Legs together in pairs, the tail curled down against the hind legs, the ears folded
    back (quadrupeds and dragons)."""
    for where in ("f", "b"):
        for side, s in (("l", 1.0), ("r", -1.0)):
            name = f"leg_{where}{side}_1"
            if not p.has(name):
                continue
            _together(p, name, s, s * 0.9 * _thick(p, thick, name))
    for name in _names(p, "tail_"):
        p.aim(name, [0.0, -0.2, -1.0])
    if p.has("head") and p.has("head_end"):
        back = unit(p.position("head") - p.position("head_end"))
        for side, s in (("l", 1.0), ("r", -1.0)):
            p.aim(f"ear_{side}_1", back + 0.35 * s * X - 0.2 * Z)


def _quadruped(p: Poser, thick: np.ndarray) -> None:
    _four_legged(p, thick)


def _dragon(p: Poser, thick: np.ndarray) -> None:
    """A quadruped's contact pose with the wings folded along the flanks."""
    _four_legged(p, thick)
    for side, s in (("l", 1.0), ("r", -1.0)):
        p.aim(f"wing_{side}_1", [s * 0.4, 0.3, 0.5])
        p.aim(f"wing_{side}_2", [s * 0.2, 1.0, -0.3])
        for k in range(3):
            p.aim(f"wing_{side}_finger{k + 1}_1", [s * 0.15, 1.0, -0.4 - 0.3 * k])


def _bird(p: Poser, thick: np.ndarray) -> None:
    """Wings folded back along the flanks (feathers hanging down), legs tucked."""
    for side, s in (("l", 1.0), ("r", -1.0)):
        for k, d in zip(
            (1, 2, 3),
            ([s * 0.3, 1.0, -0.3], [s * 0.05, 1.0, -0.1], [-s * 0.05, 1.0, 0.0]),
            strict=True,
        ):
            name = f"wing_{side}_{k}"
            if not p.has(name):
                continue
            nxt = f"wing_{side}_{k + 1}" if k < 3 else f"wing_{side}_tip"
            trailing = _trailing(p, name, nxt)
            p.aim(name, d, child=nxt, roll=(trailing, -Z))
        p.aim(f"leg_{side}_1", [0.0, -1.0, -0.4])
        p.aim(f"leg_{side}_2", [0.0, 1.0, -0.3])


def _trailing(p: Poser, name: str, nxt: str) -> np.ndarray:
    """The rest direction across a wing bone towards its trailing edge (+y, or -z when the
    bone already points back)."""
    bone = unit(p.position(nxt) - p.position(name))
    t = Y - (Y @ bone) * bone
    return t if np.linalg.norm(t) > 0.3 else -Z


def _fish(p: Poser, thick: np.ndarray) -> None:
    """The body bent into a tight C (the tail fin towards the head), pectoral fins folded
    flat against the flanks."""
    spine = _names(p, "spine_")
    if p.has("root"):
        chain = ["root"] + spine
        n = len(spine)
        total = 3.4
        for k, name in enumerate(chain[:-1]):
            d = rotation(Z, total * (k + 0.5) / n) @ Y
            p.aim(name, d, child=chain[k + 1])
    for side, s in (("l", 1.0), ("r", -1.0)):
        name = f"fin_pec_{side}_1"
        if p.has(name):
            p.aim(name, [s * 0.15, 1.0, -0.1], roll=(_trailing(p, name, f"fin_pec_{side}_2"), -Z))


def _snake(p: Poser, thick: np.ndarray) -> None:
    """A flat coil with touching turns, the neck on the outside."""
    spine = _names(p, "spine_")
    if not p.has("neck") or not spine:
        return
    chain = ["neck"] + spine
    pts = np.stack([p.position(n) for n in chain])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    radius = float(np.median([_thick(p, thick, n) for n in chain[:-1]]))
    pitch = 2.0 * radius
    a = pitch / (2 * np.pi)
    r0 = 4.0 * radius
    length = float(seg.sum())
    phi_max = (-r0 + np.sqrt(r0 * r0 + 2 * a * length)) / a
    # arc length from the outer end: s(phi) = (r(phi_max)^2 - r(phi)^2) / (2 a)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    r_out = r0 + a * phi_max
    r = np.sqrt(np.maximum(r_out**2 - 2 * a * s, r0 * r0))
    phi = (r - r0) / a
    start = pts[0]
    centre = start - r_out * np.array([np.cos(phi_max), np.sin(phi_max), 0.0])
    target = centre + np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros_like(r)], axis=1)
    target[:, 2] = start[2]
    for k, name in enumerate(chain[:-1]):
        p.aim(name, point=target[k + 1], child=chain[k + 1])


def _spider(p: Poser, thick: np.ndarray) -> None:
    """Legs folded in under the body, each side's legs drawn together."""
    centre = p.position("thorax") if p.has("thorax") else np.zeros(3)
    for side, s in (("l", 1.0), ("r", -1.0)):
        i = 1
        while p.has(f"leg_{side}{i}_1"):
            names = _names(p, f"leg_{side}{i}_")
            out = p.position(names[0]) - centre
            out[2] = 0.0
            az = np.arctan2(out[1], s * out[0])
            out = rotation(Z, s * 0.2 * az) @ np.array([s, 0.0, 0.0])  # drawn together
            angles = np.linspace(0.6, -2.2, len(names) - 1)
            for name, ang in zip(names[:-1], angles, strict=True):
                p.aim(name, np.cos(ang) * out + np.sin(ang) * Z)
            i += 1


def _octopus(p: Poser, thick: np.ndarray) -> None:
    """Tentacles hanging together, converging under the body, their tips curled in."""
    i = 1
    while p.has(f"tentacle_{i}_1"):
        names = _names(p, f"tentacle_{i}_")
        out = p.position(names[0]) - (p.position("body") if p.has("body") else 0.0)
        out[2] = 0.0
        out = unit(out) if np.linalg.norm(out) > 1e-9 else X
        n = len(names) - 1
        for k, name in enumerate(names[:-1]):
            c = 0.15 + 1.4 * (k / max(n - 1, 1)) ** 2
            p.aim(name, -np.cos(c) * Z - np.sin(c) * out)
        i += 1
    i = 1
    while p.has(f"web_{i}_1"):  # the web between two arms follows them down
        names = _names(p, f"web_{i}_")
        out = p.position(names[0]) - (p.position("body") if p.has("body") else 0.0)
        out[2] = 0.0
        out = unit(out) if np.linalg.norm(out) > 1e-9 else X
        for name in names[:-1]:
            p.aim(name, -np.cos(0.15) * Z - np.sin(0.15) * out)
        i += 1


#: Family name -> rule that sets a :class:`Poser`'s targets for the contact pose.
FAMILY_POSES: dict[str, Callable[[Poser, np.ndarray], None]] = {
    "biped": _biped,
    "quadruped": _quadruped,
    "bird": _bird,
    "fish": _fish,
    "snake": _snake,
    "spider": _spider,
    "octopus": _octopus,
    "dragon": _dragon,
}
