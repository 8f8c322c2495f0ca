"""The zoo: procedurally generated rigged characters, the course's training data.

``make_character(family, seed)`` builds a skeleton and body parts with a family builder
(:mod:`.families`), meshes the smooth union of the parts (:mod:`.mesher`), paints
artist-like weights from part ownership (:mod:`.painter`) and returns a normalized
:class:`~autoconnect_lite.Character` (z up, facing -y, left side at +x).

Explained in lesson 00.
"""

from .contact import handle_distances, near_contact_mask, near_contact_share
from .generate import FAMILIES, ZooConfig, family_index, iter_characters, make_character
from .splits import TEST_SEED_START, check_seed, check_training_seeds

__all__ = [
    "FAMILIES",
    "TEST_SEED_START",
    "ZooConfig",
    "check_seed",
    "check_training_seeds",
    "family_index",
    "handle_distances",
    "iter_characters",
    "make_character",
    "near_contact_mask",
    "near_contact_share",
]
