"""Import glTF (or FBX) files with Blender's own importer and print what Blender made of them,
as JSON.

Run by the Python of the Blender environment (PyPI ``bpy``; ``make blender-env`` creates
``.venv-blender``), never by the course's own ``.venv``::

    .venv-blender/bin/python tools/blender_inspect.py character.glb [more.glb ...]
    .venv-blender/bin/python tools/blender_inspect.py --geometry --pose-frame 0 --pose-frame 6 a.glb

Each file is imported into an empty scene with ``bpy.ops.import_scene.gltf`` (a ``.fbx``
with ``bpy.ops.import_scene.fbx``) and its default options, as a user's File > Import
does. The JSON printed on stdout is
``{"blender_version": str, "files": [one description per file, in order]}``; a description
holds ``path``, and either ``error`` (Blender's message when the import failed) or:

* ``scene_fps``: the scene's frame rate (the importer maps a key at time ``t`` to frame
  ``t * scene_fps``);
* ``armatures``: per armature object, its ``name``, ``bones`` (``name``, ``parent`` name or
  ``null``, ``head`` and ``tail`` in world coordinates, Blender's z-up frame) and
  ``action`` (``name`` and ``frame_range`` of the action it plays, or ``null``);
* ``meshes``: per mesh object, its ``name``, ``parent`` object, ``armature`` (the object
  of its Armature modifier, or ``null``), ``vertex_count``, ``face_count`` and
  ``vertex_groups`` (``name`` and ``n_weighted``, the number of vertices with a weight
  above 0 in the group);
* ``actions``: every action in the file (``name``, ``frame_range``).

``--geometry`` adds each mesh's ``vertices`` (world coordinates) and each group's
``indices``/``weights`` (its vertices with a weight above 0). ``--pose-frame F`` (repeatable)
adds ``poses``: for every such frame ``F``, the bone heads of each armature (``bone_heads``,
by bone name) and, with ``--geometry``, each mesh's deformed ``vertices`` (``mesh_vertices``,
by mesh name), both in world coordinates.

Helper objects the importer adds for display (the bone shape in its ``glTF_not_exported``
collection) are not described. Blender's own log goes to stderr, so stdout holds only the
JSON. The exit status is 0 when the JSON was written, whether or not every import worked.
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


def _vector(v) -> list[float]:
    return [float(x) for x in v]


def _frame_range(action) -> list[float]:
    return _vector(action.frame_range)


def _is_helper(obj) -> bool:
    return any(c.name == HELPER_COLLECTION for c in obj.users_collection)


def _world_points(obj, mesh) -> list[list[float]]:
    m = obj.matrix_world
    return [_vector(m @ v.co) for v in mesh.vertices]


def _describe_armature(obj) -> dict:
    m = obj.matrix_world
    anim = obj.animation_data
    action = anim.action if anim is not None else None
    return {
        "name": obj.name,
        "bones": [
            {
                "name": bone.name,
                "parent": bone.parent.name if bone.parent is not None else None,
                "head": _vector(m @ bone.head_local),
                "tail": _vector(m @ bone.tail_local),
            }
            for bone in obj.data.bones
        ],
        "action": None
        if action is None
        else {"name": action.name, "frame_range": _frame_range(action)},
    }


def _describe_mesh(obj, geometry: bool) -> dict:
    mesh = obj.data
    armature = next(
        (mod.object.name for mod in obj.modifiers if mod.type == "ARMATURE" and mod.object),
        None,
    )
    members: list[tuple[list[int], list[float]]] = [([], []) for _ in obj.vertex_groups]
    for v in mesh.vertices:
        for g in v.groups:
            if g.weight > 0:
                members[g.group][0].append(v.index)
                members[g.group][1].append(float(g.weight))
    groups = []
    for group, (indices, weights) in zip(obj.vertex_groups, members):
        entry = {"name": group.name, "n_weighted": len(indices)}
        if geometry:
            entry["indices"] = indices
            entry["weights"] = weights
        groups.append(entry)
    out = {
        "name": obj.name,
        "parent": obj.parent.name if obj.parent is not None else None,
        "armature": armature,
        "vertex_count": len(mesh.vertices),
        "face_count": len(mesh.polygons),
        "vertex_groups": groups,
    }
    if geometry:
        out["vertices"] = _world_points(obj, mesh)
    return out


def _pose(frame: int, armatures, meshes, geometry: bool) -> dict:
    scene = bpy.context.scene
    scene.frame_set(frame)
    pose = {
        "frame": frame,
        "bone_heads": {
            arm.name: {pb.name: _vector(arm.matrix_world @ pb.head) for pb in arm.pose.bones}
            for arm in armatures
        },
    }
    if geometry:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        posed = {}
        for obj in meshes:
            evaluated = obj.evaluated_get(depsgraph)
            mesh = evaluated.to_mesh()
            posed[obj.name] = _world_points(evaluated, mesh)
            evaluated.to_mesh_clear()
        pose["mesh_vertices"] = posed
    return pose


def describe(path: Path, geometry: bool, pose_frames: list[int]) -> dict:
    """Import ``path`` into an empty scene and describe the result (see the module doc)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not path.is_file():
        return {"path": str(path), "error": "no such file"}
    fbx = path.suffix.lower() == ".fbx"
    importer = bpy.ops.import_scene.fbx if fbx else bpy.ops.import_scene.gltf
    try:
        result = importer(filepath=str(path))
    except RuntimeError as exc:  # the operator reports import errors this way
        return {"path": str(path), "error": str(exc).strip()}
    if "FINISHED" not in result:
        kind = "FBX" if fbx else "glTF"
        return {"path": str(path), "error": f"the {kind} importer returned {sorted(result)}"}
    objects = [o for o in bpy.context.scene.objects if not _is_helper(o)]
    armatures = [o for o in objects if o.type == "ARMATURE"]
    meshes = [o for o in objects if o.type == "MESH"]
    out = {
        "path": str(path),
        "scene_fps": bpy.context.scene.render.fps / bpy.context.scene.render.fps_base,
        "armatures": [_describe_armature(o) for o in armatures],
        "meshes": [_describe_mesh(o, geometry) for o in meshes],
        "actions": [{"name": a.name, "frame_range": _frame_range(a)} for a in bpy.data.actions],
    }
    if pose_frames:
        out["poses"] = [_pose(f, armatures, meshes, geometry) for f in pose_frames]
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", type=Path, help=".glb, .gltf or .fbx files")
    parser.add_argument("--geometry", action="store_true", help="add vertices and weights")
    parser.add_argument(
        "--pose-frame",
        action="append",
        type=int,
        default=[],
        metavar="F",
        help="a frame to pose the scene at (repeatable)",
    )
    args = parser.parse_args(argv)
    # Blender and its importer print to the process's stdout: send that to stderr while
    # working, and keep the real stdout for the JSON alone.
    sys.stdout.flush()
    json_out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)
    files = [describe(p.resolve(), args.geometry, args.pose_frame) for p in args.files]
    sys.stdout.flush()
    json.dump({"blender_version": bpy.app.version_string, "files": files}, json_out)
    json_out.write("\n")
    json_out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
