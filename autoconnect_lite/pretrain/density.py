"""Joint density: one zoo character rigged coarse, standard, or with its digits.

Riggers ask for different densities of the same character: a game's background animal
wants a short tail and a stiff body, a hero character wants fingers and toes. A RigFormer
trained with a density condition (``RigFormerConfig.n_densities``) is asked for one of
:data:`~autoconnect_lite.model.config.DENSITIES`, and this module makes the zoo characters it learns them from. Each is
the character of ``make_character(..., detail="dense")`` (so the surface shows the same
fingers, toes, hair and cloth whatever the density) with the skeleton cut to a density:

- ``standard``: the base character's joints (what ``detail="base"`` builds);
- ``digits``: those and the digits of the dense character (fingers, thumbs, toes, claws:
  :data:`DIGIT_PREFIXES`), the hair, cloth and other dense chains left out;
- ``coarse``: the standard joints with every axial chain (a run of joints of one child
  each that starts at a spine, neck, tail or tentacle joint, :data:`AXIAL_PREFIXES`: a
  snake's body, a dragon's tail) thinned to every second joint, counted from its end; the
  limbs keep their elbows and knees.

A joint that is cut hands its skinning weights and its children to its nearest kept
ancestor (:func:`keep_joints`), so the result is a valid character with the same mesh.

Explained in lesson 02.
"""

from __future__ import annotations

import numpy as np

from ..character import Character
from ..model.config import DENSITIES, density_index
from ..skeleton import Skeleton, SkeletonError
from ..zoo.generate import joint_names, make_character

#: Name prefixes of the dense joints that ``digits`` keeps.
DIGIT_PREFIXES: tuple[str, ...] = ("finger_", "thumb_", "toe_", "claw_")
#: Name prefixes of the first joint of the chains that ``coarse`` thins.
AXIAL_PREFIXES: tuple[str, ...] = ("spine", "neck", "tail", "tentacle")


def keep_joints(skeleton: Skeleton, keep) -> tuple[Skeleton, np.ndarray]:
    """The skeleton of some of its joints, each re-parented to its nearest kept ancestor.

    Parameters
    ----------
    skeleton : Skeleton
        J joints.
    keep : (J,) array_like of bool
        The joints to keep; the root must be one of them.

    Returns
    -------
    skeleton : Skeleton
        K joints (the kept ones, in their order), names kept.
    owner : (J,) int64 array
        For every old joint, the new index of the kept joint that takes its place: itself
        when kept, else its nearest kept ancestor (where its skinning weights go).

    Examples
    --------
    >>> sk = Skeleton([[0, 0, 0], [0, 0, 1], [0, 0, 2], [1, 0, 1]], [-1, 0, 1, 1])
    >>> short, owner = keep_joints(sk, [True, False, True, True])
    >>> short.parents.tolist(), owner.tolist()
    ([-1, 0, 0], [0, 0, 1, 2])
    """
    keep = np.asarray(keep, dtype=bool).reshape(-1)
    if keep.shape != (skeleton.n_joints,):
        raise SkeletonError(
            f"keep must hold one flag per joint ({skeleton.n_joints}), got {keep.shape}"
        )
    if not keep[skeleton.root]:
        raise SkeletonError("the root must be kept")
    new_index = np.cumsum(keep) - 1
    owner = np.empty(skeleton.n_joints, dtype=np.int64)
    for j in skeleton.bfs_order.tolist():  # parents before children
        owner[j] = new_index[j] if keep[j] else owner[skeleton.parents[j]]
    kept = np.flatnonzero(keep)
    parents = np.array([-1 if j == skeleton.root else owner[skeleton.parents[j]] for j in kept])
    names = [skeleton.names[j] for j in kept]
    return Skeleton(skeleton.joints[kept], parents, names), owner


def coarse_mask(skeleton: Skeleton) -> np.ndarray:
    """(J,) bool: the joints ``coarse`` keeps (see the module docstring).

    A run is a maximal path of non-root joints with exactly one child each; a run whose
    first joint's name starts with one of :data:`AXIAL_PREFIXES` keeps ``ceil(k / 2)`` of
    its ``k`` joints: its last and every second one above it. Every other joint is kept.

    Examples
    --------
    >>> tail = Skeleton([[0, i, 0] for i in range(6)], [-1, 0, 1, 2, 3, 4],
    ...                 ["root", "tail_1", "tail_2", "tail_3", "tail_4", "tail_end"])
    >>> coarse_mask(tail).tolist()
    [True, False, True, False, True, True]
    """
    children = skeleton.children
    one_child = np.array([len(c) == 1 for c in children])
    one_child[skeleton.root] = False
    keep = np.ones(skeleton.n_joints, dtype=bool)
    for j in range(skeleton.n_joints):
        # a run starts at a one-child joint whose parent is not one
        if not one_child[j] or one_child[skeleton.parents[j]]:
            continue
        if not skeleton.names[j].startswith(AXIAL_PREFIXES):
            continue
        run = [j]
        while one_child[children[run[-1]][0]]:
            run.append(children[run[-1]][0])
        for i, joint in enumerate(run):
            keep[joint] = (len(run) - 1 - i) % 2 == 0
    return keep


def density_mask(names, standard_names, density: str) -> np.ndarray:
    """(J,) bool: which joints of a dense character (``names``, in order) a density keeps,
    the base character's joint names given (``coarse`` needs the tree: see
    :func:`skeleton_at_density`)."""
    density_index(density)
    standard = set(standard_names)
    base = np.array([n in standard for n in names])
    if density == "digits":
        return base | np.array([n.startswith(DIGIT_PREFIXES) for n in names])
    return base


def character_at_density(family: str, seed: int, density: str, shape: str = "base") -> Character:
    """The dense zoo character ``(family, seed, shape)`` with its skeleton at ``density``.

    The mesh is that of ``make_character(family, seed, detail="dense", shape=shape)``; the
    weights of every joint that is cut go to its nearest kept ancestor.

    Parameters
    ----------
    family, seed, shape
        As for :func:`~autoconnect_lite.zoo.make_character`.
    density : str
        One of :data:`DENSITIES`.

    Returns
    -------
    Character
        Normalized frame, the skeleton's joints a subset of the dense character's.
    """
    density_index(density)
    dense = make_character(family, seed, detail="dense", shape=shape)
    keep = density_mask(dense.skeleton.names, joint_names(family, seed, shape=shape), density)
    character = keep_character_joints(dense, keep)
    if density == "coarse":
        character = keep_character_joints(character, coarse_mask(character.skeleton))
    return character


def keep_character_joints(character: Character, keep) -> Character:
    """The character with some of its joints (:func:`keep_joints`): each cut joint's
    children and skinning weights go to its nearest kept ancestor, so the weights still sum
    to 1 on every vertex.

    Parameters
    ----------
    character : Character
        V vertices, J joints.
    keep : (J,) array_like of bool
        The joints to keep; the root must be one of them.

    Returns
    -------
    Character
        The same mesh and family, K joints, (V, K) weights.
    """
    skeleton, owner = keep_joints(character.skeleton, keep)
    weights = np.zeros((len(character.weights), skeleton.n_joints))
    np.add.at(weights.T, owner, character.weights.T)
    return Character(character.mesh, skeleton, weights, family=character.family)


__all__ = [
    "AXIAL_PREFIXES",
    "DENSITIES",
    "DIGIT_PREFIXES",
    "character_at_density",
    "coarse_mask",
    "density_mask",
    "keep_character_joints",
    "keep_joints",
]
