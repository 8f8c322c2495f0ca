"""``make_character(family, seed)``: a family builder, the mesher and the painter together.

A character is deterministic per ``(family, seed, pose, detail)``: its random numbers come
from ``numpy.random.default_rng([family_index, seed])`` and, for the dense details only,
from ``numpy.random.default_rng([family_index, seed, DETAIL_STREAM])`` (a stream of their
own, so adding details never changes a draw of the base character). It is returned in the
normalized frame (DESIGN §1: z up, the mesh's bounding box centred and its longest side 1),
facing **-y** with its left side towards ``+x``.

Two knobs make the hard cases of the paper's skinning experiments (issue 18), where the
Euclidean-nearest bones are not the bones that move a vertex:

- ``detail="dense"`` adds dense joints: fingers and toes, jaws and ears, hair, cloth,
  feather, fin-ray and whisker chains, finer spines and tentacles (:mod:`.dense`);
- ``pose="contact"`` poses the character into near contact (hands resting on the thighs,
  arms against the torso, legs together, wings folded, tentacles touching, the snake
  coiled; :mod:`.posing`) with the rest pose's weights, carried by linear blend skinning
  (DESIGN §7: contact changes distances, not ownership).

The defaults (``pose="rest", detail="base"``) are the original characters, byte for byte.

Explained in lesson 00.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ..character import Character, normalize
from .families import FAMILY_BUILDERS
from .mesher import MesherConfig, mesh_primitives
from .painter import PainterConfig, paint_weights
from .splits import check_seed

#: The morphology families, in the order that fixes their index in the random seed.
FAMILIES: tuple[str, ...] = tuple(FAMILY_BUILDERS)
#: The values of ``make_character``'s knobs (the first of each is the default).
POSES: tuple[str, ...] = ("rest", "contact")
DETAILS: tuple[str, ...] = ("base", "dense")
#: The third entry of the dense details' random seed (their own stream).
DETAIL_STREAM = 18


@dataclass(frozen=True)
class ZooConfig:
    """How characters are meshed and painted (the defaults make the shipped zoo)."""

    mesher: MesherConfig = field(default_factory=MesherConfig)
    painter: PainterConfig = field(default_factory=PainterConfig)


def family_index(family: str) -> int:
    """Position of ``family`` in :data:`FAMILIES`; ``ValueError`` naming the known ones."""
    try:
        return FAMILIES.index(family)
    except ValueError:
        raise ValueError(
            f"unknown zoo family {family!r}; the families are {', '.join(FAMILIES)}"
        ) from None


def check_knobs(pose: str, detail: str) -> None:
    """``ValueError`` (one line naming the allowed values) for an unknown pose or detail."""
    if pose not in POSES:
        raise ValueError(f"unknown zoo pose {pose!r}; the poses are {', '.join(POSES)}")
    if detail not in DETAILS:
        raise ValueError(f"unknown zoo detail {detail!r}; the details are {', '.join(DETAILS)}")


def make_character(
    family: str,
    seed: int,
    pose: str = "rest",
    detail: str = "base",
    config: ZooConfig | None = None,
) -> Character:
    """Generate one rigged character of a family.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    seed : int
        Non-negative. Seeds ``>= TEST_SEED_START`` (1,000,000) are the test split.
    pose : {"rest", "contact"}
        ``"contact"``: the same character posed into near contact by linear blend skinning
        with its rest-pose weights (:func:`.posing.contact_pose`); the mesh is the posed
        mesh, the skeleton the posed joints, the weights unchanged.
    detail : {"base", "dense"}
        ``"dense"``: the same character with dense joints added (:mod:`.dense`).
    config : ZooConfig, optional
        (For compatibility, a ZooConfig given as the third argument is taken as ``config``.)

    Returns
    -------
    Character
        Normalized frame, z up, facing -y; ``family`` set; weights (V, J) per DESIGN §7.
    """
    if isinstance(pose, ZooConfig):  # the old call make_character(family, seed, config)
        pose, config = "rest", pose
    check_knobs(pose, detail)
    config = config or ZooConfig()
    index = family_index(family)
    seed = check_seed(seed)
    rng = np.random.default_rng([index, seed])
    if detail == "base":
        builder = FAMILY_BUILDERS[family](rng)
    else:
        dense_rng = np.random.default_rng([index, seed, DETAIL_STREAM])
        builder = FAMILY_BUILDERS[family](rng, dense=dense_rng)
    skeleton = builder.skeleton()
    mesh, primitives = mesh_primitives(builder.primitives, config.mesher)
    weights, _ = paint_weights(mesh.vertices, skeleton, primitives, config.painter)
    mesh, skeleton, _ = normalize(mesh, skeleton)
    character = Character(mesh, skeleton, weights, family=family)
    if pose == "contact":
        from .posing import contact_pose

        character = contact_pose(character)
    return character


def character_specs(
    count: int, seed_start: int, families: Iterable[str] | None = None
) -> list[tuple[str, int]]:
    """``(family, seed)`` of the ``count`` zoo characters from ``seed_start``: the families in
    turn, character ``i`` is ``families[i % F]`` with seed ``seed_start + i``.

    Training, validation and the test split (``evaluate-rig``, ``evaluate-skin``) all
    enumerate characters this way.

    Parameters
    ----------
    count, seed_start : int
    families : iterable of str, optional
        Defaults to all of :data:`FAMILIES`.

    Returns
    -------
    list of (str, int)

    Examples
    --------
    >>> character_specs(3, 10, families=("fish", "bird"))
    [('fish', 10), ('bird', 11), ('fish', 12)]
    """
    fams = FAMILIES if families is None else tuple(families)
    return [(fams[i % len(fams)], seed_start + i) for i in range(count)]


def iter_characters(
    families: Iterable[str] | None = None,
    seeds: Iterable[int] = range(10),
    config: ZooConfig | None = None,
    pose: str = "rest",
    detail: str = "base",
) -> Iterator[tuple[str, int, Character]]:
    """Yield ``(family, seed, character)`` for every family (outer loop) and seed.

    Parameters
    ----------
    families : iterable of str, optional
        Defaults to all of :data:`FAMILIES`.
    seeds : iterable of int
    config : ZooConfig, optional
    pose, detail : str
        As for :func:`make_character`.
    """
    check_knobs(pose, detail)
    fams = FAMILIES if families is None else tuple(families)
    for f in fams:
        family_index(f)
    seeds = [check_seed(s) for s in seeds]
    for f in fams:
        for s in seeds:
            yield f, s, make_character(f, s, pose, detail, config)
