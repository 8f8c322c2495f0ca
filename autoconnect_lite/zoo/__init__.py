"""The zoo: procedurally generated rigged characters, the course's training data.

``make_character(family, seed)`` builds a skeleton and body parts with a family builder
(:mod:`.families`), meshes the smooth union of the parts (:mod:`.mesher`), paints
artist-like weights from part ownership (:mod:`.painter`) and returns a normalized
:class:`~autoconnect_lite.Character` (DESIGN §1: z up; the character faces -y, its left
side at +x). The same ``(family, seed)`` always gives the same character.

- :data:`FAMILIES`: biped, quadruped, bird, fish, snake, spider, octopus, dragon.
- Seeds below :data:`VAL_SEED_START` are for training, those up to :data:`TEST_SEED_START`
  for validation; the rest are the test split, and :func:`check_training_seeds` refuses
  them (DESIGN §9).
- ``make_character(family, seed, pose="rest", detail="base", shape="base")``:
  ``pose="contact"`` poses the character into near contact with its rest weights
  (:mod:`.posing`), ``detail="dense"`` adds dense joints (:mod:`.dense`),
  ``shape="varied"`` widens the proportions (:mod:`.proportions`) and builds the surface
  of several separate, intersecting and open pieces (:mod:`.outfits`, :mod:`.pieces`); the
  defaults are the original characters. :func:`character_parts`: the body and pieces
  before they are joined.
- :func:`near_contact_mask`: vertices whose Euclidean-nearest bone does not move them;
  :func:`mass_outside_nearest_share`: ground-truth weight outside the 6 nearest handles.
- :mod:`.stats`: per-character statistics, per-family summaries, the shipped JSON;
  :mod:`.likeness`: head, limb and surface measures shared with real characters.

Explained in lesson 00.
"""

from .contact import (
    mass_outside_nearest,
    mass_outside_nearest_share,
    near_contact_mask,
    near_contact_share,
)
from .generate import (
    DETAILS,
    FAMILIES,
    POSES,
    SHAPES,
    ZooConfig,
    character_parts,
    character_specs,
    family_index,
    iter_characters,
    make_character,
)
from .splits import TEST_SEED_START, VAL_SEED_START, check_seed, check_training_seeds
from .stats import (
    STATISTICS_FILE,
    compute_statistics,
    describe_character,
    family_summary,
    format_table,
    load_statistics,
)

__all__ = [
    "DETAILS",
    "FAMILIES",
    "POSES",
    "SHAPES",
    "STATISTICS_FILE",
    "TEST_SEED_START",
    "VAL_SEED_START",
    "ZooConfig",
    "character_parts",
    "character_specs",
    "check_seed",
    "check_training_seeds",
    "compute_statistics",
    "describe_character",
    "family_index",
    "family_summary",
    "format_table",
    "iter_characters",
    "load_statistics",
    "make_character",
    "mass_outside_nearest",
    "mass_outside_nearest_share",
    "near_contact_mask",
    "near_contact_share",
]
