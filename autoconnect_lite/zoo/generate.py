"""``make_character(family, seed)``: a family builder, the mesher and the painter together.

A character is deterministic per ``(family, seed)``: its random numbers come from
``numpy.random.default_rng([family_index, seed])`` and nothing else. It is returned in the
normalized frame (DESIGN §1: z up, the mesh's bounding box centred and its longest side 1),
facing **-y** with its left side towards ``+x``.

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


def make_character(family: str, seed: int, config: ZooConfig | None = None) -> Character:
    """Generate one rigged character of a family.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`.
    seed : int
        Non-negative. Seeds ``>= TEST_SEED_START`` (1,000,000) are the test split.
    config : ZooConfig, optional

    Returns
    -------
    Character
        Normalized frame, z up, facing -y; ``family`` set; weights (V, J) per DESIGN §7.
    """
    config = config or ZooConfig()
    index = family_index(family)
    rng = np.random.default_rng([index, check_seed(seed)])
    builder = FAMILY_BUILDERS[family](rng)
    skeleton = builder.skeleton()
    mesh, primitives = mesh_primitives(builder.primitives, config.mesher)
    weights, _ = paint_weights(mesh.vertices, skeleton, primitives, config.painter)
    mesh, skeleton, _ = normalize(mesh, skeleton)
    return Character(mesh, skeleton, weights, family=family)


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
) -> Iterator[tuple[str, int, Character]]:
    """Yield ``(family, seed, character)`` for every family (outer loop) and seed.

    Parameters
    ----------
    families : iterable of str, optional
        Defaults to all of :data:`FAMILIES`.
    seeds : iterable of int
    config : ZooConfig, optional
    """
    fams = FAMILIES if families is None else tuple(families)
    for f in fams:
        family_index(f)
    seeds = [check_seed(s) for s in seeds]
    for f in fams:
        for s in seeds:
            yield f, s, make_character(f, s, config)
