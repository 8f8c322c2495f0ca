"""Random skeletons for property tests, in one place.

:func:`trees` is a hypothesis strategy built from small choices (each joint's parent, its
three coordinate bins, the numbering), so when a property fails hypothesis shrinks it to a
minimal tree: few joints, parents at the root, bins at 0, the identity numbering.
:func:`random_tree` draws the same kind of tree from a numpy generator, for tests that want
many fixed examples without hypothesis. :func:`skinned_characters` dresses a drawn tree in a
small mesh and weights, for the file formats' round trips.
"""

from __future__ import annotations

import numpy as np
import trimesh
from hypothesis import strategies as st

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.skeleton import dequantize


@st.composite
def trees(
    draw, min_joints: int = 1, max_joints: int = 60, spread: int | None = None, shuffle: bool = True
) -> Skeleton:
    """A tree of ``min_joints`` … ``max_joints`` joints at 7-bit bin centres.

    Parameters
    ----------
    min_joints, max_joints : int
    spread : int, optional
        Bins are drawn from a window of this many per axis (1 … 128); a small window makes
        siblings share positions (ties of the canonical order, coincident joints). Default:
        drawn, the full range or a window of 4.
    shuffle : bool
        Number the joints in a random order (the root not at 0); shrinks to the order in
        which the tree was grown.

    Returns
    -------
    Skeleton
    """
    n = draw(st.integers(min_joints, max_joints))
    parents = [-1] + [draw(st.integers(0, i - 1)) for i in range(1, n)]
    if spread is None:
        spread = draw(st.sampled_from([128, 4]))
    lo = draw(st.integers(0, 128 - spread))
    bins = np.array(
        draw(st.lists(st.tuples(*[st.integers(lo, lo + spread - 1)] * 3), min_size=n, max_size=n)),
        dtype=np.int64,
    ).reshape(n, 3)
    order = draw(st.permutations(range(n))) if shuffle else list(range(n))
    return relabelled(Skeleton(dequantize(bins), parents), order)


def relabelled(skeleton: Skeleton, perm) -> Skeleton:
    """The same tree with old joint ``k`` renumbered ``perm[k]``."""
    perm = np.asarray(perm, dtype=np.int64)
    parents = np.empty(skeleton.n_joints, dtype=np.int64)
    joints = np.empty_like(skeleton.joints)
    for k, p in enumerate(skeleton.parents):
        parents[perm[k]] = -1 if p < 0 else perm[p]
        joints[perm[k]] = skeleton.joints[k]
    return Skeleton(joints, parents)


def random_tree(rng: np.random.Generator, n_joints: int, spread: int = 128) -> Skeleton:
    """A random tree of ``n_joints`` joints at 7-bit bin centres, root not at index 0.

    Its shape is one of three kinds, drawn: bushy (each joint hangs from a uniformly random
    earlier one), long chains (recent joints preferred) or wide levels (a few hubs).
    ``spread`` < 128 draws bins from a small range, so siblings often share a position.
    """
    shape = rng.integers(3)
    parents = [-1]
    for i in range(1, n_joints):
        if shape == 0:  # uniform recursive tree: bushy
            parents.append(int(rng.integers(i)))
        elif shape == 1:  # prefer recent joints: long chains
            parents.append(int(max(0, i - 1 - rng.geometric(0.5) + 1)))
        else:  # a few hubs: wide levels
            parents.append(int(rng.integers(min(i, 3))))
    perm = rng.permutation(n_joints)  # new index of old joint k is perm[k]
    new_parents = np.empty(n_joints, dtype=np.int64)
    for k, p in enumerate(parents):
        new_parents[perm[k]] = -1 if p < 0 else perm[p]
    lo = rng.integers(0, 129 - spread)
    bins = rng.integers(lo, lo + spread, size=(n_joints, 3))
    return Skeleton(dequantize(bins), new_parents)


#: Reward lists for preference-pair properties: 0 … 5 points, as the reward scores.
rewards = st.lists(st.floats(0.0, 5.0, allow_nan=False), max_size=12)


@st.composite
def skinned_characters(draw, max_joints: int = 10, max_vertices: int = 30) -> Character:
    """A small skinned character: a :func:`trees` skeleton with its own joint names, a
    triangle soup of random vertices and faces, and weights on 1 … 6 joints per vertex.

    Coordinates are drawn in [-1, 1] (float64, not only bin centres) and each vertex's
    weights from [0.05, 1] before normalizing, so the file formats' float precision and
    their multi-influence layouts (more than four joints a vertex) are both exercised.
    Shrinks to one joint, three vertices and one face.
    """
    skeleton = draw(trees(min_joints=1, max_joints=max_joints))
    n = skeleton.n_joints
    coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    joints = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)))
    prefix = draw(st.sampled_from(["joint", "Bone_", "mixamorig:Hips", "j"]))
    skeleton = Skeleton(joints.reshape(n, 3), skeleton.parents, [f"{prefix}{i}" for i in range(n)])
    v = draw(st.integers(3, max_vertices))
    vertices = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=v, max_size=v)))
    faces = draw(
        st.lists(
            st.lists(st.integers(0, v - 1), min_size=3, max_size=3, unique=True),
            min_size=1,
            max_size=2 * v,
        )
    )
    weights = np.zeros((v, n))
    for row in weights:
        k = draw(st.integers(1, min(n, 6)))
        cols = draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True))
        row[cols] = draw(st.lists(st.floats(0.05, 1.0), min_size=k, max_size=k))
    weights /= weights.sum(axis=1, keepdims=True)
    mesh = trimesh.Trimesh(vertices.reshape(v, 3), np.array(faces), process=False)
    family = draw(st.sampled_from([None, "biped", "drawn"]))
    return Character(mesh, skeleton, weights, family=family)
