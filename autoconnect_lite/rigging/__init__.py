"""Rig any mesh (lesson 06): a mesh in, a skinned character out, in the mesh's own frame.

- :mod:`.mesh`: loading any mesh file z up, checking and preparing it (cleaning, decimation);
- :mod:`.pipeline`: :func:`rig_mesh`, its stages, options and result;
- :mod:`.facing`: the quarter turn about the vertical a mesh is best read in (``--facing search``);
- :mod:`.skin`: :func:`skin_mesh`, skin weights for a skeleton the mesh already has;
- :mod:`.real_rigs`: :func:`rig_real_characters`, real characters rigged from their bare
  meshes and scored against their artists' skeletons, in the artists' convention
  (:func:`scored_skeleton`);
- :mod:`.stages`: the stage timing both share.

Explained in lesson 06.
"""

from .mesh import (
    MAX_VERTICES,
    MESH_SUFFIXES,
    RigInputError,
    check_mesh,
    decimate,
    load_mesh,
    prepare_mesh,
)
from .pipeline import (
    DEFAULT_RIGFORMER,
    RIG_STAGES,
    RigOptions,
    RigResult,
    choose_candidate,
    default_rigformer,
    predict_weights,
    rig_mesh,
)
from .real_rigs import (
    RIGGED_CHARACTERS,
    RealRigResult,
    rig_real_characters,
    scored_skeleton,
)
from .skin import (
    OUTSIDE_TOLERANCE,
    SKIN_STAGES,
    SkeletonInput,
    SkinMeshResult,
    check_skeleton_fits,
    load_skeleton_input,
    skin_mesh,
)

__all__ = [
    "DEFAULT_RIGFORMER",
    "MAX_VERTICES",
    "MESH_SUFFIXES",
    "OUTSIDE_TOLERANCE",
    "RIGGED_CHARACTERS",
    "RIG_STAGES",
    "SKIN_STAGES",
    "RealRigResult",
    "RigInputError",
    "RigOptions",
    "RigResult",
    "SkeletonInput",
    "SkinMeshResult",
    "check_mesh",
    "check_skeleton_fits",
    "choose_candidate",
    "decimate",
    "default_rigformer",
    "load_mesh",
    "load_skeleton_input",
    "predict_weights",
    "prepare_mesh",
    "rig_mesh",
    "rig_real_characters",
    "scored_skeleton",
    "skin_mesh",
]
