"""One builder per morphology family: ``build(rng) -> RigBuilder``.

Explained in lesson 00.
"""

from . import biped

#: Family name -> builder, in the fixed order of ``autoconnect_lite.zoo.FAMILIES``.
FAMILY_BUILDERS = {
    "biped": biped.build,
}
