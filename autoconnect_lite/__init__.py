"""autoconnect-lite: the Auto-Connect method for automatic rigging, at laptop scale.

The public names a student meets first are re-exported here; everything else lives in the
module of its lesson (see ``ARCHITECTURE`` in the README).
"""

from .character import Character, CharacterError, Similarity, normalize
from .skeleton import Skeleton, SkeletonError

__version__ = "0.1.0"

__all__ = [
    "Character",
    "CharacterError",
    "Similarity",
    "Skeleton",
    "SkeletonError",
    "normalize",
    "__version__",
]
