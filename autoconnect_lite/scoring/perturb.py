"""Skeleton perturbations: the typical mistakes of a rigging model, made on purpose.

Each function returns a new :class:`~autoconnect_lite.skeleton.Skeleton`; joints keep
their names (a merged joint keeps its parent's, added joints are ``spurious_0``, …), so a
joint can be followed through several perturbations by name. :class:`Perturbation`
chains them for the perturbation lab of lesson 03, where they show which reward parts
punish which mistake.

The token slips act on an Auto-Connect token sequence instead (the sampler's mistakes, one
token wrong): :func:`end_token_positions` lists its ``<E1>`` / ``<E2>`` tokens,
:func:`close_early` writes one ``<E1>`` a child too early (the child passes to the next
parent, and the sequence usually stays valid), :func:`swap_end_token` writes ``<E2>`` for
``<E1>`` or the reverse. Lesson 01 sets them beside one wrong coordinate token.

Explained in lessons 03 (skeletons) and 01 (tokens).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..skeleton import Skeleton
from ..tokenizer import AutoConnectTokenizer


def _joint(skeleton: Skeleton, joint: int | str, what: str = "joint") -> int:
    """Index of ``joint`` (an index or a name), ValueError when it does not exist."""
    if isinstance(joint, str):
        try:
            return skeleton.index(joint)
        except KeyError as exc:
            raise ValueError(f"{what}: {exc.args[0]}") from None
    j = int(joint)
    if not 0 <= j < skeleton.n_joints:
        raise ValueError(f"{what} {j} is out of range for {skeleton.n_joints} joints")
    return j


def _not_root(skeleton: Skeleton, j: int, action: str) -> None:
    if j == skeleton.root:
        raise ValueError(f"cannot {action} the root joint {skeleton.names[j]!r}")


def _keep(
    skeleton: Skeleton, keep: np.ndarray, joints: np.ndarray, parents: np.ndarray
) -> Skeleton:
    """The joints where ``keep`` is True, with ``parents`` (old indices) renumbered."""
    new_index = np.cumsum(keep) - 1
    kept_parents = parents[keep]
    new_parents = np.where(kept_parents >= 0, new_index[np.maximum(kept_parents, 0)], -1)
    names = [n for n, k in zip(skeleton.names, keep, strict=True) if k]
    return Skeleton(joints[keep], new_parents, names)


def jitter(skeleton: Skeleton, sigma: float, rng: np.random.Generator) -> Skeleton:
    """Every joint moved by Gaussian noise of standard deviation ``sigma`` per axis."""
    if not sigma >= 0:
        raise ValueError(f"sigma must be >= 0, got {sigma!r}")
    return skeleton.with_joints(skeleton.joints + rng.normal(0.0, sigma, skeleton.joints.shape))


def drop_branch(skeleton: Skeleton, joint: int | str) -> Skeleton:
    """The skeleton without ``joint`` and all its descendants (a missing limb)."""
    j = _joint(skeleton, joint)
    _not_root(skeleton, j, "drop")
    keep = np.ones(skeleton.n_joints, bool)
    keep[skeleton.subtree(j)] = False
    return _keep(skeleton, keep, skeleton.joints, skeleton.parents)


def reattach(skeleton: Skeleton, joint: int | str, new_parent: int | str) -> Skeleton:
    """``joint`` (with its subtree) hung from ``new_parent`` instead; positions unchanged.

    ``new_parent`` must not lie in ``joint``'s own subtree (that would make a cycle).
    """
    j = _joint(skeleton, joint)
    p = _joint(skeleton, new_parent, "new parent")
    _not_root(skeleton, j, "re-attach")
    if p in set(skeleton.subtree(j).tolist()):
        raise ValueError(
            f"cannot hang {skeleton.names[j]!r} from {skeleton.names[p]!r}: "
            "the new parent lies in its own subtree"
        )
    parents = skeleton.parents.copy()
    parents[j] = p
    return Skeleton(skeleton.joints, parents, skeleton.names)


def merge_with_parent(skeleton: Skeleton, joint: int | str) -> Skeleton:
    """``joint`` and its parent fused into one joint at their midpoint (the parent's name);
    the children of both hang from the fused joint."""
    j = _joint(skeleton, joint)
    _not_root(skeleton, j, "merge")
    p = int(skeleton.parents[j])
    joints = skeleton.joints.copy()
    joints[p] = 0.5 * (joints[p] + joints[j])
    parents = np.where(skeleton.parents == j, p, skeleton.parents)
    keep = np.ones(skeleton.n_joints, bool)
    keep[j] = False
    return _keep(skeleton, keep, joints, parents)


def add_spurious(
    skeleton: Skeleton,
    count: int,
    rng: np.random.Generator,
    offset: float = 0.04,
    on_bones: bool = False,
) -> Skeleton:
    """``count`` extra leaf joints named ``spurious_0``, ….

    Parameters
    ----------
    skeleton : Skeleton
    count : int
        Joints to add (>= 0).
    rng : numpy.random.Generator
    offset : float
        Off the bones: each new joint hangs from a random joint, ``offset`` away in a
        random direction.
    on_bones : bool
        On the bones instead: each new joint sits at a random point (30–70 %) of a random
        bone and hangs from that bone's parent joint, so it adds almost no Chamfer
        distance. Needs at least one bone.
    """
    count = int(count)
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    if on_bones and skeleton.n_joints < 2:
        raise ValueError("a skeleton with one joint has no bones to put joints on")
    joints, parents, names = list(skeleton.joints), list(skeleton.parents), list(skeleton.names)
    bones = skeleton.bones
    for k in range(count):
        if on_bones:
            a, b = bones[rng.integers(0, len(bones))]
            t = rng.uniform(0.3, 0.7)
            point = (1 - t) * skeleton.joints[a] + t * skeleton.joints[b]
            parent = int(a)
        else:
            parent = int(rng.integers(0, skeleton.n_joints))
            direction = rng.normal(size=3)
            point = skeleton.joints[parent] + offset * direction / np.linalg.norm(direction)
        joints.append(point)
        parents.append(parent)
        name = f"spurious_{k}"
        while name in names:
            name += "_"
        names.append(name)
    return Skeleton(np.asarray(joints), parents, names)


@dataclass(frozen=True)
class Perturbation:
    """Several perturbations applied in a fixed order: jitter, re-attach, merge, drop,
    spurious joints. Joints are given by name (or index in the original skeleton).

    Attributes
    ----------
    jitter : float
        Standard deviation of the joint noise (0: none).
    reattach : (joint, new_parent) or None
    merge : joint or None
        Merged with its parent.
    drop : joint or None
        Removed with its subtree.
    spurious : int
        Extra joints (see :func:`add_spurious`).
    spurious_on_bones : bool
    seed : int
        Seed of the random parts (jitter, spurious joints).
    """

    jitter: float = 0.0
    reattach: tuple[int | str, int | str] | None = None
    merge: int | str | None = None
    drop: int | str | None = None
    spurious: int = 0
    spurious_on_bones: bool = False
    seed: int = 0

    def apply(self, skeleton: Skeleton) -> Skeleton:
        """The perturbed copy of ``skeleton``.

        Raises
        ------
        ValueError
            When a joint does not exist, or an earlier step removed it.
        """
        name: dict[str, str] = {}
        for key, joint in (("merge", self.merge), ("drop", self.drop)):
            if joint is not None:
                name[key] = skeleton.names[_joint(skeleton, joint, key)]
        moved = None  # (joint, new parent) of the reattach step, by name
        if self.reattach is not None:
            j, p = self.reattach
            moved = (
                skeleton.names[_joint(skeleton, j)],
                skeleton.names[_joint(skeleton, p, "new parent")],
            )
        rng = np.random.default_rng(self.seed)
        out = jitter(skeleton, self.jitter, rng) if self.jitter else skeleton
        if moved is not None:
            out = reattach(out, *moved)
        if "merge" in name:
            out = merge_with_parent(out, name["merge"])
        if "drop" in name:
            if name["drop"] not in out.names:
                raise ValueError(f"joint {name['drop']!r} was removed by an earlier step")
            out = drop_branch(out, name["drop"])
        if self.spurious:
            out = add_spurious(out, self.spurious, rng, on_bones=self.spurious_on_bones)
        return out


# ---------------------------------------------------------------------- token slips
def end_token_positions(tokens, tokenizer: AutoConnectTokenizer) -> np.ndarray:
    """The positions of the ``<E1>`` and ``<E2>`` tokens of a sequence.

    Parameters
    ----------
    tokens : sequence of int (T,)
    tokenizer : AutoConnectTokenizer

    Returns
    -------
    (K,) int64 array
        Ascending.
    """
    toks = np.asarray(list(tokens), dtype=np.int64)
    return np.flatnonzero((toks == tokenizer.E1) | (toks == tokenizer.E2))


def _end_token(tokens, tokenizer: AutoConnectTokenizer, position: int, kinds, what) -> list[int]:
    """The tokens as a list, after checking that ``position`` holds one of ``kinds``."""
    if not isinstance(tokenizer, AutoConnectTokenizer):
        raise TypeError(f"expected an AutoConnectTokenizer, got {type(tokenizer).__name__}")
    out = [int(t) for t in tokens]
    if not 0 <= position < len(out) or out[position] not in [getattr(tokenizer, k) for k in kinds]:
        raise ValueError(f"position {position} of the {len(out)} tokens does not hold {what}")
    return out


def close_early(tokens, tokenizer: AutoConnectTokenizer, position: int) -> list[int]:
    """The sequence with the ``<E1>`` at ``position`` written one child too early.

    ``[... x y z <E1> ...]`` becomes ``[... <E1> x y z ...]``: the last child of one parent
    becomes the first child of the next parent of its level. Every coordinate stays, and
    the joints keep their order of appearance, so in the decoded skeleton the same joints
    sit at the same places and exactly one has another parent. The result is valid unless
    no parent of that level is left to take the child (the level's last ``<E1>``).

    Parameters
    ----------
    tokens : sequence of int (T,)
        An Auto-Connect sequence.
    tokenizer : AutoConnectTokenizer
    position : int
        Of an ``<E1>`` that follows a child's coordinates.

    Returns
    -------
    list of int (T,)

    Raises
    ------
    ValueError
        When ``position`` does not hold an ``<E1>`` right after three coordinate tokens.
    """
    out = _end_token(tokens, tokenizer, position, ("E1",), "<E1>")
    child = out[position - 3 : position]
    if position < 3 or any(t >= tokenizer.n_bins for t in child):
        raise ValueError(f"the <E1> at position {position} does not follow a child's coordinates")
    out[position - 3 : position + 1] = [tokenizer.E1, *child]
    return out


def swap_end_token(tokens, tokenizer: AutoConnectTokenizer, position: int) -> list[int]:
    """The sequence with the ``<E1>`` at ``position`` written as ``<E2>``, or the reverse.

    Parameters
    ----------
    tokens : sequence of int (T,)
        An Auto-Connect sequence.
    tokenizer : AutoConnectTokenizer
    position : int
        Of an ``<E1>`` or ``<E2>`` (:func:`end_token_positions`).

    Returns
    -------
    list of int (T,)

    Raises
    ------
    ValueError
        When ``position`` holds neither.
    """
    out = _end_token(tokens, tokenizer, position, ("E1", "E2"), "<E1> or <E2>")
    e1, e2 = tokenizer.E1, tokenizer.E2
    out[position] = e2 if out[position] == e1 else e1
    return out
