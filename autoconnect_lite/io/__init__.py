"""Reading and writing rigged characters: skinned glTF, RigNet rig_info, MagicArticulate npz.

``load_character(path)`` and ``save_character(character, path)`` choose the format from
the suffix (:mod:`.dispatch`); ``validate_gltf(path)`` runs the Khronos glTF Validator on
a file. ``load_gltf_skeleton(path)`` reads a glTF file's mesh and skeleton without its
weights (a skin or a node hierarchy), ``load_rignet_skeleton(path)`` a RigNet rig_info's
skeleton alone. Every problem with a file raises :class:`CharacterFileError` (a ``ValueError``)
naming the file and what is wrong.

Explained in lesson 00.
"""

from .dispatch import SUPPORTED_SUFFIXES, load_character, save_character
from .errors import CharacterFileError
from .gltf_skeleton import GltfSkeleton, load_gltf_mesh, load_gltf_skeleton
from .rignet import load_rignet_skeleton, rig_candidates
from .validate import ValidatorUnavailable, validate_gltf, validator_available

__all__ = [
    "SUPPORTED_SUFFIXES",
    "CharacterFileError",
    "GltfSkeleton",
    "ValidatorUnavailable",
    "load_character",
    "load_gltf_mesh",
    "load_gltf_skeleton",
    "load_rignet_skeleton",
    "rig_candidates",
    "save_character",
    "validate_gltf",
    "validator_available",
]
