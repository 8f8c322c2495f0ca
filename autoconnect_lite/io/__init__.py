"""Reading and writing rigged characters: skinned glTF, RigNet rig_info, MagicArticulate npz.

``load_character(path)`` and ``save_character(character, path)`` choose the format from
the suffix (:mod:`.dispatch`); ``validate_gltf(path)`` runs the Khronos glTF Validator on
a file. Every problem with a file raises :class:`CharacterFileError` (a ``ValueError``)
naming the file and what is wrong.

Explained in lesson 00.
"""

from .dispatch import SUPPORTED_SUFFIXES, load_character, save_character
from .errors import CharacterFileError
from .validate import ValidatorUnavailable, validate_gltf, validator_available

__all__ = [
    "SUPPORTED_SUFFIXES",
    "CharacterFileError",
    "ValidatorUnavailable",
    "load_character",
    "save_character",
    "validate_gltf",
    "validator_available",
]
