"""Bone names a game engine or a motion library understands, found from the skeleton's shape.

A rig made by ``rig`` calls its joints ``joint_7``; game engines and motion clips want
``hips``, ``leftUpperArm``, ``leftFoot``. The names here are found from the tree and the
joints' positions only (never from joint order or existing names), in the canonical frame
(z up, DESIGN §1):

* **Limbs.** A limb is a child's single-child path (it stops at a leaf or where the chain
  branches, as at a hand with fingers) of at least 3 joints and a sixth of the skeleton's
  height; a pair is two limbs of one joint, of lengths within 20 %, apart, and mirror
  images (their first two joints as far from the joint as each other). Exactly two joints
  with pairs, one below the other in the tree, are needed: the lower one is the hips.
  When the path between them rises more than it runs, the character is a biped (legs,
  then arms); else a quadruped, whose pairs (hind and front legs, the lowest pair of the
  front joint, so not wings) must reach within 30 % of the height of the lowest joint.
* **Facing.** Feet point forward: the horizontal direction from the ankle to the toes
  (or the mean of the ankle's children), else the knees (which bend forward), else glTF's
  own convention (+z of the file, -y here); for a quadruped, from the hips towards the
  chest. The character's own left is ``up x forward``.
* **Biped (humanoid map, DESIGN §10).** The hips carry the legs, the joint above them
  the arms; of that joint's other children, the one reaching highest and least to the
  side is the neck. A limb's upper and lower bones are the consecutive pair of its path
  with the largest summed length, so a clavicle or a pelvis joint before them becomes
  the shoulder (arms) or stays unnamed (legs), and the joint after the lower bone is the
  hand or the foot, the next one the toes. Between the hips and the arms' joint:
  ``spine``, then ``chest`` and ``upperChest`` as far as there are joints (with four or
  more, the first is ``spine``, the last two ``chest`` and ``upperChest``).
  The neck's path ends at the head: its last joint, unless that is a leaf whose bone is
  longer than 1.5 times the mean of the others (a crown tip, which stays unnamed).
  Fingers, when the hand has two to five child chains of two or more joints: the one
  whose base is furthest from its nearest neighbour's is the thumb, the others are
  index, middle, ring and little by their distance from the thumb's base.
* **Quadruped (this course's map).** ``hips`` (the hind legs' joint), ``spine`` for the
  joints on the way to ``chest`` (the front legs' joint), ``neck`` and ``head`` as for a
  biped, ``tail``, ``tail1``, ... down the hips' remaining child, and per leg
  ``{left,right}{Front,Hind}{UpperLeg,LowerLeg,Foot,Toes}`` for its first four joints.

Checks that keep a wrong map out: the arms' joint above the hips by a tenth of the
height, the head above the arms' joint, two limbs on each side. A skeleton that fails
any of them gets no map (:class:`NamingError` says which), and :func:`name_skeleton` then
keeps generic names (``joint_<i>``) and says why in a one-line note.

Explained in lesson 06.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..skeleton import Skeleton

#: The naming schemes ``rig --names`` accepts: ``humanoid`` (a biped's VRM names, a
#: quadruped's map, whichever fits) or ``generic`` (``joint_<i>`` for every joint).
SCHEMES = ("humanoid", "generic")
#: The maps :func:`find_bone_map` can return.
MAP_KINDS = ("humanoid", "quadruped")
#: The humanoid map's bones that every biped gets (VRM 1.0's required bones).
HUMANOID_REQUIRED = (
    "hips",
    "spine",
    "head",
    "leftUpperArm",
    "leftLowerArm",
    "leftHand",
    "rightUpperArm",
    "rightLowerArm",
    "rightHand",
    "leftUpperLeg",
    "leftLowerLeg",
    "leftFoot",
    "rightUpperLeg",
    "rightLowerLeg",
    "rightFoot",
)
#: The quadruped map's bones that every quadruped gets.
QUADRUPED_REQUIRED = ("hips", "chest") + tuple(
    f"{side}{end}{part}"
    for side in ("left", "right")
    for end in ("Front", "Hind")
    for part in ("UpperLeg", "LowerLeg", "Foot")
)
_REQUIRED = {"humanoid": HUMANOID_REQUIRED, "quadruped": QUADRUPED_REQUIRED}
_FINGERS = ("Index", "Middle", "Ring", "Little")
#: Every bone name of each map (a quadruped's tail runs on as ``tail<k>``).
MAP_BONES = {
    "humanoid": frozenset(
        ["hips", "spine", "chest", "upperChest", "neck", "head"]
        + [
            f"{side}{part}"
            for side in ("left", "right")
            for part in (
                ["Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot", "Toes"]
                + [f"Thumb{p}" for p in ("Metacarpal", "Proximal", "Distal")]
                + [f"{f}{p}" for f in _FINGERS for p in ("Proximal", "Intermediate", "Distal")]
            )
        ]
    ),
    "quadruped": frozenset(["hips", "spine", "chest", "neck", "head", "tail"])
    | {
        f"{side}{end}{part}"
        for side in ("left", "right")
        for end in ("Front", "Hind")
        for part in ("UpperLeg", "LowerLeg", "Foot", "Toes")
    },
}
_UP = np.array([0.0, 0.0, 1.0])
#: glTF's front is +z of the file, which is -y in the canonical frame.
_CONVENTION_FORWARD = np.array([0.0, -1.0, 0.0])


class NamingError(ValueError):
    """The skeleton does not fit the map; the message says what is missing."""


@dataclass(frozen=True)
class BoneMap:
    """Which joint is which bone of a map.

    Attributes
    ----------
    kind : str
        ``"humanoid"`` or ``"quadruped"``.
    bones : dict of str to int
        Bone name -> joint index.
    forward : (3,) array of float
        The character's horizontal forward direction (unit, canonical frame).
    facing_from : str
        How ``forward`` was found: ``"toes"``, ``"knees"``, ``"convention"``, ``"body"``
        or ``"names"``.
    """

    kind: str
    bones: dict[str, int]
    forward: np.ndarray
    facing_from: str

    def names_for(self, n_joints: int) -> list[str]:
        """(J,) joint names: the map's bone where there is one, ``joint_<i>`` elsewhere."""
        names = [f"joint_{i}" for i in range(n_joints)]
        for bone, j in self.bones.items():
            names[j] = bone
        return names


@dataclass(frozen=True)
class Naming:
    """The result of :func:`name_skeleton`.

    Attributes
    ----------
    skeleton : Skeleton
        The same joints and tree with the new names.
    bone_map : BoneMap or None
        The map that was used; ``None`` for generic names.
    note : str or None
        One line saying why a map was asked for and not used.
    """

    skeleton: Skeleton
    bone_map: BoneMap | None
    note: str | None


def name_skeleton(skeleton: Skeleton, scheme: str = "humanoid") -> Naming:
    """Rename a skeleton's joints with the map that fits it, or generic names.

    Parameters
    ----------
    skeleton : Skeleton
        J joints, z up.
    scheme : {"humanoid", "generic"}
        ``humanoid``: the humanoid map for a biped, the quadruped map for a quadruped,
        generic names with a note for anything else. ``generic``: ``joint_<i>``.

    Returns
    -------
    Naming
    """
    if scheme not in SCHEMES:
        raise ValueError(f"unknown naming scheme {scheme!r}: use one of {', '.join(SCHEMES)}")
    generic = [f"joint_{i}" for i in range(skeleton.n_joints)]
    if scheme == "generic":
        return Naming(Skeleton(skeleton.joints, skeleton.parents, generic), None, None)
    try:
        bone_map = find_bone_map(skeleton, from_names=False)
    except NamingError as exc:
        note = f"no humanoid or quadruped map fits this skeleton ({exc}): generic joint names"
        return Naming(Skeleton(skeleton.joints, skeleton.parents, generic), None, note)
    names = bone_map.names_for(skeleton.n_joints)
    return Naming(Skeleton(skeleton.joints, skeleton.parents, names), bone_map, None)


def find_bone_map(skeleton: Skeleton, kind: str | None = None, from_names: bool = True) -> BoneMap:
    """The bone map of a skeleton: from its names when it already carries a map's names,
    else from its shape (the module docstring says how).

    Parameters
    ----------
    skeleton : Skeleton
        J joints, z up.
    kind : {"humanoid", "quadruped"}, optional
        The map wanted; by default whichever fits.
    from_names : bool
        Accept a skeleton whose names already hold every required bone of a map.

    Raises
    ------
    NamingError
        When no map (or not the ``kind`` asked for) fits, saying why.
    """
    if kind is not None and kind not in MAP_KINDS:
        raise ValueError(f"unknown map {kind!r}: use one of {', '.join(MAP_KINDS)}")
    if from_names:
        for k in (kind,) if kind else MAP_KINDS:
            if set(_REQUIRED[k]) <= set(skeleton.names):
                return _map_from_names(skeleton, k)
    found = _Shape(skeleton).bone_map()
    if kind is not None and found.kind != kind:
        raise NamingError(f"the skeleton is a {found.kind}, not a {kind}")
    return found


def _map_from_names(skeleton: Skeleton, kind: str) -> BoneMap:
    known = MAP_BONES[kind]
    bones = {
        n: i
        for i, n in enumerate(skeleton.names)
        if n in known or (kind == "quadruped" and re.fullmatch(r"tail\d+", n))
    }
    p = skeleton.joints
    if kind == "humanoid":
        lateral = p[bones["leftUpperLeg"]] - p[bones["rightUpperLeg"]]
        forward = np.cross(lateral, _UP)
    else:
        forward = p[bones["chest"]] - p[bones["hips"]]
    return BoneMap(kind, bones, _horizontal_unit(forward, _CONVENTION_FORWARD), "names")


def _horizontal_unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    h = np.array([v[0], v[1], 0.0])
    n = np.linalg.norm(h)
    return h / n if n > 1e-9 else fallback


class _Shape:
    """The geometry of one skeleton, and the map it fits."""

    def __init__(self, skeleton: Skeleton):
        self.sk = skeleton
        self.p = skeleton.joints
        z = self.p[:, 2]
        self.ground = float(z.min())
        self.height = float(z.max() - z.min())
        if self.height <= 0:
            raise NamingError("the skeleton is flat (all joints at one height)")
        self.subtrees = [skeleton.subtree(j) for j in range(skeleton.n_joints)]

    # ---------------------------------------------------------------- the whole map
    def bone_map(self) -> BoneMap:
        limbs = {j: pairs for j in range(self.sk.n_joints) if (pairs := self._pairs(j))}
        if len(limbs) < 2:
            raise NamingError(f"{len(limbs)} joint(s) carry a pair of limbs (a biped has 2)")
        if len(limbs) > 3:
            raise NamingError(f"{len(limbs)} joints carry a pair of limbs (a quadruped has 2)")
        joints = sorted(limbs, key=lambda j: len(self.sk.ancestors(j)))
        low, high = joints[0], None
        for j in joints[1:]:
            if low in self.sk.ancestors(j):
                high = j
                break
        if high is None:
            raise NamingError("the pairs of limbs are not on one spine")
        rise = self.p[high] - self.p[low]
        if rise[2] >= np.linalg.norm(rise[:2]):
            return self._biped(low, limbs[low][0], limbs[high][0])
        return self._quadruped(low, high, limbs)

    # ---------------------------------------------------------------- limbs
    def _pairs(self, joint: int) -> list[tuple[int, int]]:
        """Symmetric pairs of limbs hanging from ``joint``, longest first.

        A limb is a child's single-child path of at least 3 joints and a sixth of the
        skeleton's height; a pair is two limbs whose lengths up to their last joint (the tip,
        the joint a predicted skeleton places worst) are within 20 %, whose first or second
        joints are apart by 3 % of the height and whose first two joints are as far from
        ``joint`` as each other (within 25 %, plus 3 % of the height: predicted skeletons
        are not exactly symmetric), as mirror images are, in any pose. Pairs of equal joint counts come first, then the
        longer and more alike (shorter length minus the difference); a limb is in one
        pair at most."""
        h = self.height
        limbs = []
        for c in self.sk.children[joint]:
            chain = self._chain(c)
            bones = np.linalg.norm(np.diff(self.p[chain], axis=0), axis=1)
            length = float(bones.sum())
            if len(chain) >= 3 and length >= h / 6:
                reach = np.linalg.norm(self.p[chain[:2]] - self.p[joint], axis=1)
                limbs.append((c, length, len(chain), reach, chain[:2], float(bones[:-1].sum())))
        found = []
        for i, (a, len_a, n_a, reach_a, top_a, body_a) in enumerate(limbs):
            for b, len_b, n_b, reach_b, top_b, body_b in limbs[i + 1 :]:
                apart = float(np.linalg.norm(self.p[top_a] - self.p[top_b], axis=1).max())
                tolerance = 0.25 * np.maximum(reach_a, reach_b) + 0.03 * h
                mirrored = np.abs(reach_a - reach_b) <= tolerance
                if (
                    abs(body_a - body_b) <= 0.2 * max(body_a, body_b)
                    and apart > 0.03 * h
                    and mirrored.all()
                ):
                    found.append((n_a == n_b, min(len_a, len_b) - abs(len_a - len_b), (a, b)))
        found.sort(reverse=True)
        pairs, used = [], set()
        for _, _, (a, b) in found:
            if a not in used and b not in used:
                pairs.append((a, b))
                used |= {a, b}
        return pairs

    def _lowest(self, pair: tuple[int, int]) -> float:
        return float(max(self.p[self.subtrees[c], 2].min() for c in pair))

    def _chain(self, start: int) -> list[int]:
        """The single-child path from ``start``: it stops at a leaf or a branch."""
        chain = [start]
        while len(self.sk.children[chain[-1]]) == 1:
            chain.append(self.sk.children[chain[-1]][0])
        return chain

    def _facing(self, legs: tuple[int, int]) -> tuple[np.ndarray, str]:
        """Forward from the feet (toes, then knees), else the glTF convention."""
        a, b = legs
        lateral = self.p[a] - self.p[b]
        axis = _horizontal_unit(np.cross(lateral, _UP), _CONVENTION_FORWARD)
        votes: dict[str, float] = {"toes": 0.0, "knees": 0.0}
        for leg in legs:
            chain = self._chain(leg)
            _, _, lower, foot = self._limb(chain, "leg")
            ankle = self.p[foot]
            kids = self.sk.children[foot]
            if kids:
                votes["toes"] += float((self.p[list(kids)].mean(axis=0) - ankle) @ axis)
            top, knee = self.p[chain[0]], self.p[lower]
            votes["knees"] += float((knee - (top + ankle) / 2) @ axis)
        for source in ("toes", "knees"):
            if abs(votes[source]) > 0.01 * self.height:
                return axis * np.sign(votes[source]), source
        return _horizontal_unit(_CONVENTION_FORWARD, _CONVENTION_FORWARD), "convention"

    def _limb(self, chain: list[int], what: str) -> tuple[int | None, int, int, int]:
        """(before, upper, lower, end) of a limb path: the consecutive bone pair of largest
        summed length is the upper and lower bones, ``end`` (the hand or foot) the joint
        after them, ``before`` the joint before them, if any."""
        if len(chain) < 3:
            raise NamingError(f"a {what} has {len(chain)} joint(s), fewer than 3")
        lengths = np.linalg.norm(np.diff(self.p[chain], axis=0), axis=1)
        k = int(np.argmax(lengths[:-1] + lengths[1:]))
        return (chain[k - 1] if k else None), chain[k], chain[k + 1], chain[k + 2]

    def _after(self, chain: list[int], joint: int) -> int | None:
        """The joint after ``joint`` on ``chain``, if any."""
        i = chain.index(joint)
        return chain[i + 1] if i + 1 < len(chain) else None

    # ---------------------------------------------------------------- biped
    def _biped(self, hips: int, legs: tuple[int, int], arms: tuple[int, int]) -> BoneMap:
        forward, facing_from = self._facing(legs)
        left = np.cross(_UP, forward)
        bones: dict[str, int] = {"hips": hips}
        for leg in legs:
            side = "left" if (self.p[leg] - self.p[hips]) @ left > 0 else "right"
            chain = self._chain(leg)
            _, upper, lower, foot = self._limb(chain, "leg")
            bones.update({f"{side}UpperLeg": upper, f"{side}LowerLeg": lower, f"{side}Foot": foot})
            toes = self._after(chain, foot)
            if toes is not None:
                bones[f"{side}Toes"] = toes
        top = int(self.sk.parents[arms[0]])
        spine = list(reversed(self.sk.ancestors(top)[: self.sk.ancestors(top).index(hips)]))
        spine.append(top)
        rise = self.p[top] - self.p[hips]
        if rise[2] < 0.1 * self.height:
            raise NamingError("the arms are not above the hips")
        bones.update(
            {bone: j for bone, j in zip(_spine_names(len(spine)), spine, strict=True) if bone}
        )
        self._neck_and_head(top, arms, left, bones)
        for arm in arms:
            reach = (self.p[self.subtrees[arm]] - self.p[top]) @ left
            side = "left" if reach.mean() > 0 else "right"
            chain = self._chain(arm)
            before, upper, lower, hand = self._limb(chain, "arm")
            if before is not None:
                bones[f"{side}Shoulder"] = before
            bones.update({f"{side}UpperArm": upper, f"{side}LowerArm": lower, f"{side}Hand": hand})
            self._fingers(hand, side, bones)
        if "leftUpperLeg" not in bones or "rightUpperLeg" not in bones:
            raise NamingError("both legs are on one side")
        if "leftUpperArm" not in bones or "rightUpperArm" not in bones:
            raise NamingError("both arms are on one side")
        return BoneMap("humanoid", bones, forward, facing_from)

    def _neck_and_head(self, top: int, arms, left, bones: dict[str, int]) -> None:
        others = [c for c in self.sk.children[top] if c not in arms]
        if not others:
            raise NamingError("no head above the arms")

        def score(c):
            sub = self.p[self.subtrees[c]]
            return float(sub[:, 2].max()) - float(np.abs((sub - self.p[top]) @ left).max())

        neck = max(others, key=score)
        chain = self._chain(neck)
        head = _head_of(chain, self.p, top, self.sk)
        if self.p[head, 2] <= self.p[top, 2]:
            raise NamingError("the head is not above the arms")
        bones["head"] = head
        if head != chain[0]:
            bones["neck"] = chain[0]

    def _fingers(self, hand: int, side: str, bones: dict[str, int]) -> None:
        chains = [self._chain(c) for c in self.sk.children[hand]]
        chains = [c for c in chains if len(c) >= 2]
        if not 2 <= len(chains) <= 5:
            return
        bases = self.p[[c[0] for c in chains]]
        gaps = np.linalg.norm(bases[:, None] - bases[None], axis=2) + np.diag(
            np.full(len(chains), np.inf)
        )
        thumb = chains[int(np.argmax(gaps.min(axis=1)))]
        rest = sorted(
            (c for c in chains if c is not thumb),
            key=lambda c: float(np.linalg.norm(self.p[c[0]] - self.p[thumb[0]])),
        )
        for part, j in zip(("Metacarpal", "Proximal", "Distal"), thumb, strict=False):
            bones[f"{side}Thumb{part}"] = j
        for finger, chain in zip(_FINGERS, rest, strict=False):
            for part, j in zip(("Proximal", "Intermediate", "Distal"), chain, strict=False):
                bones[f"{side}{finger}{part}"] = j

    # ---------------------------------------------------------------- quadruped
    def _quadruped(self, hips: int, chest: int, limbs) -> BoneMap:
        hind = limbs[hips][0]
        front = min(limbs[chest], key=self._lowest)  # legs, not wings
        for pair in (hind, front):
            if self._lowest(pair) > self.ground + 0.3 * self.height:
                raise NamingError("the body is not upright and its limbs do not reach the ground")
        forward = _horizontal_unit(self.p[chest] - self.p[hips], _CONVENTION_FORWARD)
        left = np.cross(_UP, forward)
        bones = {"hips": hips, "chest": chest}
        path = self.sk.ancestors(chest)
        spine = list(reversed(path[: path.index(hips)]))
        if spine:
            bones["spine"] = spine[0]
        for end, (joint, legs) in (("Front", (chest, front)), ("Hind", (hips, hind))):
            for leg in legs:
                side = "left" if (self.p[leg] - self.p[joint]) @ left > 0 else "right"
                chain = self._chain(leg)
                if len(chain) < 3:
                    raise NamingError(f"a leg has {len(chain)} joint(s), fewer than 3")
                for part, j in zip(("UpperLeg", "LowerLeg", "Foot", "Toes"), chain, strict=False):
                    bones[f"{side}{end}{part}"] = j
        if not all(b in bones for b in QUADRUPED_REQUIRED):
            raise NamingError("the legs are not two on each side")
        ahead = [c for c in self.sk.children[chest] if c not in front]
        if ahead:
            neck = max(ahead, key=lambda c: float(self.p[self.subtrees[c]].max(axis=0) @ forward))
            chain = self._chain(neck)
            head = _head_of(chain, self.p, chest, self.sk)
            bones["head"] = head
            if head != chain[0]:
                bones["neck"] = chain[0]
        spine_next = spine[0] if spine else chest
        behind = [c for c in self.sk.children[hips] if c not in hind and c != spine_next]
        if behind:
            tail = min(behind, key=lambda c: float(self.p[c] @ forward))
            for k, j in enumerate(self._chain(tail)):
                bones["tail" if k == 0 else f"tail{k}"] = j
        return BoneMap("quadruped", bones, forward, "body")


def _spine_names(n: int) -> list[str | None]:
    """Names of the n joints from the hips' child up to the arms' joint."""
    names: list[str | None] = ["spine", "chest", "upperChest"]
    if n <= 3:
        return names[:n]
    return names[:1] + [None] * (n - 3) + names[1:]


def _head_of(chain: list[int], p: np.ndarray, base: int, sk: Skeleton) -> int:
    """The head on a neck path: its last joint unless that is a crown tip (a leaf whose
    bone is longer than 1.5 times the mean of the path's other bones)."""
    points = p[[base] + chain]
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    last = chain[-1]
    if len(chain) >= 2 and not sk.children[last] and lengths[-1] > 1.5 * lengths[:-1].mean():
        return chain[-2]
    return last
