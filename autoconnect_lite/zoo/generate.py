"""``make_character(family, seed)``: a family builder, the mesher and the painter together.

A character is deterministic per ``(family, seed, pose, detail, shape)``: its random
numbers come from ``numpy.random.default_rng([family_index, seed])``, for the dense details
only from ``numpy.random.default_rng([family_index, seed, DETAIL_STREAM])`` and for the
varied shape only from ``numpy.random.default_rng([family_index, seed, SHAPE_STREAM])``
(streams of their own, so a knob never changes a draw of the base character). It is
returned in the normalized frame (DESIGN §1: z up, the mesh's bounding box centred and its
longest side 1), facing **-y** with its left side towards ``+x``.

Two knobs make the hard cases of the paper's skinning experiments, where the
Euclidean-nearest bones are not the bones that move a vertex:

- ``detail="dense"`` adds dense joints: fingers and toes, jaws and ears, hair, cloth,
  feather, fin-ray and whisker chains, finer spines and tentacles (:mod:`.dense`);
- ``pose="contact"`` poses the character into near contact (hands resting on the thighs,
  arms against the torso, legs together, wings folded, tentacles touching, the snake
  coiled; :mod:`.posing`) with the rest pose's weights, carried by linear blend skinning
  (DESIGN §7: contact changes distances, not ownership).

A third knob makes characters look like real ones: ``shape="varied"`` widens
the families' proportions (:mod:`.proportions`: bipeds with heads up to 3x larger, short
or long limbs and torsos, T and A poses; animals with big heads, stubby or long legs, long
necks and tails) and builds the surface from several separate, intersecting and often open
pieces (:mod:`.outfits`: clothes, armour, helmets and hair, belts, eyes, props), each vertex
of them weighted by the joint it is attached to or the nearest body vertex; the skeleton is
the body's. :func:`character_parts` returns the body and the pieces before they are joined.

The defaults (``pose="rest", detail="base", shape="base"``) are the original characters,
byte for byte.

Explained in lesson 00.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
import trimesh

from ..character import Character, normalize
from ..skeleton import Skeleton
from .families import FAMILY_BUILDERS
from .mesher import MesherConfig, mesh_primitives
from .outfits import dress, join
from .painter import PainterConfig, paint_weights
from .pieces import Piece
from .proportions import BASE, draw_proportions
from .splits import check_seed

#: The morphology families, in the order that fixes their index in the random seed.
FAMILIES: tuple[str, ...] = tuple(FAMILY_BUILDERS)
#: The values of ``make_character``'s knobs (the first of each is the default).
POSES: tuple[str, ...] = ("rest", "contact")
DETAILS: tuple[str, ...] = ("base", "dense")
SHAPES: tuple[str, ...] = ("base", "varied")
#: The third entry of the dense details' random seed (their own stream).
DETAIL_STREAM = 18
#: The third entry of the varied shape's random seed (proportions, then the outfit).
SHAPE_STREAM = 17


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


def check_knobs(pose: str, detail: str, shape: str = "base") -> None:
    """``ValueError`` (one line naming the allowed values) for an unknown pose, detail or
    shape."""
    if pose not in POSES:
        raise ValueError(f"unknown zoo pose {pose!r}; the poses are {', '.join(POSES)}")
    if detail not in DETAILS:
        raise ValueError(f"unknown zoo detail {detail!r}; the details are {', '.join(DETAILS)}")
    if shape not in SHAPES:
        raise ValueError(f"unknown zoo shape {shape!r}; the shapes are {', '.join(SHAPES)}")


@dataclass
class CharacterParts:
    """A character before its pieces are joined and it is normalized (builder frame).

    Attributes
    ----------
    skeleton : Skeleton
        J joints.
    body : trimesh.Trimesh
        The meshed smooth union of the primitives (one closed surface, V vertices).
    body_weights : (V, J) array
        The painter's weights of its vertices.
    primitives : list of Capsule or Ellipsoid
        The primitives as meshed.
    pieces : list of Piece
        The separate pieces worn (``shape="varied"``; empty for the base shape).
    """

    skeleton: Skeleton
    body: trimesh.Trimesh
    body_weights: np.ndarray
    primitives: list
    pieces: list[Piece]


def _builder(family: str, seed: int, detail: str, shape: str):
    """The family's builder for one character (before meshing) and the varied shape's
    random generator (``None`` for the base shape), which then draws the outfit."""
    index = family_index(family)
    seed = check_seed(seed)
    rng = np.random.default_rng([index, seed])
    dense = np.random.default_rng([index, seed, DETAIL_STREAM]) if detail == "dense" else None
    varied = np.random.default_rng([index, seed, SHAPE_STREAM]) if shape == "varied" else None
    proportions = BASE if varied is None else draw_proportions(family, varied)
    return FAMILY_BUILDERS[family](rng, dense=dense, proportions=proportions), varied


def joint_names(
    family: str, seed: int, detail: str = "base", shape: str = "base"
) -> tuple[str, ...]:
    """The names of a character's joints, in order, without meshing it (cheap).

    Examples
    --------
    >>> joint_names("fish", 0)[:2]
    ('root', 'spine_1')
    """
    check_knobs("rest", detail, shape)
    return tuple(_builder(family, seed, detail, shape)[0].skeleton().names)


def character_parts(
    family: str,
    seed: int,
    detail: str = "base",
    shape: str = "base",
    config: ZooConfig | None = None,
) -> CharacterParts:
    """The skeleton, body and pieces of a rest character (see :func:`make_character`)."""
    check_knobs("rest", detail, shape)
    config = config or ZooConfig()
    builder, varied = _builder(family, seed, detail, shape)
    skeleton = builder.skeleton()
    mesh, primitives = mesh_primitives(builder.primitives, config.mesher)
    weights, _ = paint_weights(mesh.vertices, skeleton, primitives, config.painter)
    pieces = []
    if varied is not None:
        pieces = dress(family, skeleton, primitives, mesh.vertices, weights, varied)
    return CharacterParts(skeleton, mesh, weights, primitives, pieces)


def make_character(
    family: str,
    seed: int,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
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
    shape : {"base", "varied"}
        ``"varied"``: widened proportions (:mod:`.proportions`) and a surface of several
        separate, intersecting and open pieces (:mod:`.outfits`); the vertices of the body
        come first, those of the pieces after them.
    config : ZooConfig, optional
        (For compatibility, a ZooConfig given as the third argument is taken as ``config``.)

    Returns
    -------
    Character
        Normalized frame, z up, facing -y; ``family`` set; weights (V, J) per DESIGN §7.
    """
    if isinstance(pose, ZooConfig):  # the old call make_character(family, seed, config)
        pose, config = "rest", pose
    check_knobs(pose, detail, shape)
    parts = character_parts(family, seed, detail, shape, config)
    mesh, weights = parts.body, parts.body_weights
    if parts.pieces:
        mesh, weights = join(mesh, weights, parts.pieces)
    mesh, skeleton, _ = normalize(mesh, parts.skeleton)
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
    shape: str = "base",
) -> Iterator[tuple[str, int, Character]]:
    """Yield ``(family, seed, character)`` for every family (outer loop) and seed.

    Parameters
    ----------
    families : iterable of str, optional
        Defaults to all of :data:`FAMILIES`.
    seeds : iterable of int
    config : ZooConfig, optional
    pose, detail, shape : str
        As for :func:`make_character`.
    """
    check_knobs(pose, detail, shape)
    fams = FAMILIES if families is None else tuple(families)
    for f in fams:
        family_index(f)
    seeds = [check_seed(s) for s in seeds]
    for f in fams:
        for s in seeds:
            yield f, s, make_character(f, s, pose, detail, shape, config)
