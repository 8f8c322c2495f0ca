"""Skeletons the checks try answers on: zoo skeletons renumbered, random trees, small
hand-made trees whose numbering puts children before their parents.

Explained in lessons 00 and 01 (their exercises).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..character import Character
from ..skeleton import Skeleton, dequantize
from ..zoo import FAMILIES, make_character


def random_tree(rng: np.random.Generator, n_joints: int) -> Skeleton:
    """A tree of ``n_joints`` joints, each hanging from a random earlier one, at random
    7-bit bin centres, renumbered at random (the root is rarely joint 0, children often
    come before their parents)."""
    parents = [-1] + [int(rng.integers(i)) for i in range(1, n_joints)]
    joints = dequantize(rng.integers(0, 128, size=(n_joints, 3)))
    return Skeleton(joints, parents).reordered(rng.permutation(n_joints))


def chain(n_joints: int) -> Skeleton:
    """A vertical chain numbered from the leaf up: joint ``i`` hangs from ``i + 1``."""
    parents = list(range(1, n_joints)) + [-1]
    joints = [[0.0, 0.0, 0.4 - 0.8 * i / max(n_joints - 1, 1)] for i in range(n_joints)]
    return Skeleton(joints, parents)


def star(n_leaves: int) -> Skeleton:
    """A root with ``n_leaves`` leaf children around it."""
    angles = np.linspace(0, 2 * np.pi, n_leaves, endpoint=False)
    leaves = np.stack([0.3 * np.cos(angles), 0.3 * np.sin(angles), 0.1 * angles / np.pi], 1)
    return Skeleton(np.vstack([[0.0, 0.0, 0.0], leaves]), [-1] + [0] * n_leaves)


@cache
def zoo_character(family: str, seed: int = 3) -> Character:
    """The zoo character ``(family, seed)``, made once per process."""
    return make_character(family, seed)


def zoo_skeleton(family: str, seed: int = 3) -> Skeleton:
    """The skeleton of the zoo character ``(family, seed)``."""
    return zoo_character(family, seed).skeleton


def renumbered_zoo_skeletons(
    rng: np.random.Generator, families=FAMILIES, seed: int = 3
) -> list[tuple[str, Skeleton]]:
    """``(family, skeleton)`` of one zoo character per family (training seed ``seed``), its
    joints renumbered at random."""
    out = []
    for family in families:
        sk = zoo_skeleton(family, seed)
        out.append((family, sk.reordered(rng.permutation(sk.n_joints))))
    return out


def small_skeletons() -> list[tuple[str, Skeleton]]:
    """Edge cases of the tree: one joint, a chain numbered backwards, a star, and a tree
    whose root is joint 3 with a leaf above the deepest level."""
    return [
        ("a single joint (parents [-1])", Skeleton([[0.0, 0.0, 0.0]], [-1])),
        ("a chain of 6 joints numbered from the leaf up (parents [1, 2, 3, 4, 5, -1])", chain(6)),
        ("a star: joint 0 with 5 leaf children", star(5)),
        (
            (
                "root 3, children before parents, a leaf above the deepest level "
                "(parents [3, 0, 3, -1, 1])"
            ),
            Skeleton(
                [
                    [0.1, 0.0, 0.1],
                    [0.1, 0.0, 0.3],
                    [-0.2, 0.0, 0.2],
                    [0.0, 0.0, 0.0],
                    [0.2, 0, 0.4],
                ],
                [3, 0, 3, -1, 1],
            ),
        ),
    ]
