"""Skin glTF characters with Blender's Automatic Weights and print the weights, as JSON.

Run by the Python of the Blender environment (PyPI ``bpy``; ``make blender-env`` creates
``.venv-blender``), never by the course's own ``.venv``::

    .venv-blender/bin/python tools/blender_autoweights.py character.glb [more.glb ...]
    .venv-blender/bin/python tools/blender_autoweights.py --deform Hips --deform Spine a.glb

Each file is skinned again as a Blender user would do it, in an empty scene:

1. File > Import > glTF 2.0 (``bpy.ops.import_scene.gltf``, default options);
2. on every mesh the file skins (a mesh with an Armature modifier): the artist's vertex
   groups and the modifier are removed, the mesh is unparented (keeping its transform),
   and Mesh > Clean Up > Merge by Distance (``bpy.ops.mesh.remove_doubles``, Blender's
   default distance) welds the vertices glTF split along seams;
3. with ``--deform``, only the named bones deform (the others' Deform box unticked);
4. those meshes selected, the file's own armature active, Ctrl+P > With Automatic Weights
   (``bpy.ops.object.parent_set(type="ARMATURE_AUTO")``: Blender's bone heat, Baran and
   Popović 2007).

The JSON printed on stdout is ``{"blender_version": str, "files": [...]}``; each file's
entry holds ``path`` and either ``error`` (why it could not be skinned) or ``armature``
(its name), ``bones`` (the armature's bone names) and ``meshes``: per skinned mesh its
``name``, ``vertices`` (after the merge, world coordinates, Blender's z-up frame, which is
the course's own) and ``groups`` (per vertex group: ``name``, the ``indices`` of the
vertices it weights above 0 and their ``weights``), and ``warnings`` (what Blender
reported while weighting, e.g. that bone heat found no solution for some bones).

Blender's own log goes to stderr, so stdout holds only the JSON. The exit status is 0 when
the JSON was written, whether or not every file could be skinned.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import bpy

#: The collection holding the importer's display helpers (bone shapes).
HELPER_COLLECTION = "glTF_not_exported"


def _is_helper(obj) -> bool:
    return any(c.name == HELPER_COLLECTION for c in obj.users_collection)


def _armature_of(obj):
    return next(
        (mod.object for mod in obj.modifiers if mod.type == "ARMATURE" and mod.object), None
    )


def _merge_by_distance(obj) -> None:
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.remove_doubles()
    bpy.ops.object.mode_set(mode="OBJECT")


def _weights(obj) -> list[dict]:
    members: list[tuple[list[int], list[float]]] = [([], []) for _ in obj.vertex_groups]
    for v in obj.data.vertices:
        for g in v.groups:
            if g.weight > 0:
                members[g.group][0].append(v.index)
                members[g.group][1].append(float(g.weight))
    return [
        {"name": group.name, "indices": indices, "weights": weights}
        for group, (indices, weights) in zip(obj.vertex_groups, members)
    ]


def skin(path: Path, deform: list[str]) -> dict:
    """Import ``path``, skin its meshes with automatic weights and describe the result.

    ``deform``: when not empty, only these bones deform (Bone > Deform unticked on the
    others, as a user does for IK targets and helpers); the file's names must all be there.
    """
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not path.is_file():
        return {"path": str(path), "error": "no such file"}
    try:
        result = bpy.ops.import_scene.gltf(filepath=str(path))
    except RuntimeError as exc:  # the operator reports import errors this way
        return {"path": str(path), "error": str(exc).strip()}
    if "FINISHED" not in result:
        return {"path": str(path), "error": f"the glTF importer returned {sorted(result)}"}
    objects = [o for o in bpy.context.scene.objects if not _is_helper(o)]
    skinned = [o for o in objects if o.type == "MESH" and _armature_of(o) is not None]
    armatures = {_armature_of(o).name: _armature_of(o) for o in skinned}
    if len(armatures) != 1:
        return {
            "path": str(path),
            "error": f"expected the skinned meshes to share one armature, found {len(armatures)}",
        }
    (armature,) = armatures.values()
    if deform:
        missing = sorted(set(deform) - {bone.name for bone in armature.data.bones})
        if missing:
            return {"path": str(path), "error": f"the armature has no bones {missing}"}
        for bone in armature.data.bones:
            bone.use_deform = bone.name in deform
    for obj in skinned:
        obj.vertex_groups.clear()
        for mod in [m for m in obj.modifiers if m.type == "ARMATURE"]:
            obj.modifiers.remove(mod)
        matrix = obj.matrix_world.copy()
        obj.parent = None
        obj.matrix_world = matrix
        _merge_by_distance(obj)
    bpy.ops.object.select_all(action="DESELECT")
    for obj in skinned:
        obj.select_set(True)
    armature.select_set(True)
    bpy.context.view_layer.objects.active = armature
    warnings = []
    try:
        done = bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    except RuntimeError as exc:  # bone heat reports its failures as operator warnings
        warnings.append(str(exc).strip())
        done = {"FINISHED"}
    if "FINISHED" not in done:
        return {"path": str(path), "error": f"parenting with automatic weights returned {done}"}
    return {
        "path": str(path),
        "armature": armature.name,
        "bones": [bone.name for bone in armature.data.bones],
        "meshes": [
            {
                "name": obj.name,
                "vertices": [
                    [float(x) for x in obj.matrix_world @ v.co] for v in obj.data.vertices
                ],
                "groups": _weights(obj),
            }
            for obj in skinned
        ],
        "warnings": warnings,
    }


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", type=Path, help=".glb or .gltf files")
    parser.add_argument(
        "--deform",
        action="append",
        default=[],
        metavar="BONE",
        help="a bone that deforms (repeatable; default: every bone, the importer's choice)",
    )
    args = parser.parse_args(argv)
    # Blender and its importer print to the process's stdout: send that to stderr while
    # working, and keep the real stdout for the JSON alone.
    sys.stdout.flush()
    json_out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)
    files = [skin(p.resolve(), args.deform) for p in args.files]
    sys.stdout.flush()
    json.dump({"blender_version": bpy.app.version_string, "files": files}, json_out)
    json_out.write("\n")
    json_out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
