"""Rig any mesh (lesson 06): a mesh in, a skinned character out, in the mesh's own frame.

- :mod:`.mesh`: loading any mesh file z up and preparing it (cleaning, decimation);
- :mod:`.pipeline`: :func:`rig_mesh`, its stages, options and result.

Explained in lesson 06.
"""

from .mesh import MAX_VERTICES, MESH_SUFFIXES, RigInputError, decimate, load_mesh, prepare_mesh
from .pipeline import STAGES, RigOptions, RigResult, choose_candidate, predict_weights, rig_mesh

__all__ = [
    "MAX_VERTICES",
    "MESH_SUFFIXES",
    "STAGES",
    "RigInputError",
    "RigOptions",
    "RigResult",
    "choose_candidate",
    "decimate",
    "load_mesh",
    "predict_weights",
    "prepare_mesh",
    "rig_mesh",
]
