"""autoconnect-lite: the Auto-Connect method for automatic rigging, at laptop scale.

The public names a student meets first are re-exported here; everything else lives in the
package of its lesson (the README's module map). The contract is ``docs/design.md``.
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
    "__version__",
    "normalize",
]
