"""Convert a skinned glTF file to FBX with Blender's own importer and FBX exporter.

Run by the Python of the Blender environment (PyPI ``bpy``; ``make blender-env`` creates
``.venv-blender``), never by the course's own ``.venv``::

    .venv-blender/bin/python tools/blender_fbx.py character.glb character.fbx

The glTF file is imported into an empty scene with ``bpy.ops.import_scene.gltf`` (default
options), the importer's display helpers (bone shapes) are removed, and the armature and
mesh are written with ``bpy.ops.export_scene.fbx`` in the settings game engines expect:
-z forward and y up (Unity's and Unreal's FBX importers convert from there), FBX units
scale (1 Blender metre is 100 FBX centimetres, read back as 1 m), no leaf bones added,
every bone kept (also weightless end joints), the mesh without its armature modifier
applied (the bind pose), and the imported action, when there is one, baked with a key on
every frame and no simplification. Blender's log goes to stderr; the exit status is 0
when the FBX was written, 1 with a one-line reason on stderr otherwise.
"""

from __future__ import annotations

import sys
from pathlib import Path

import bpy

#: The collection holding the glTF importer's display helpers (bone shapes).
HELPER_COLLECTION = "glTF_not_exported"


def convert(source: Path, target: Path) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.import_scene.gltf(filepath=str(source))
    if "FINISHED" not in result:
        raise RuntimeError(f"the glTF importer returned {sorted(result)}")
    helpers = [
        o
        for o in bpy.context.scene.objects
        if any(c.name == HELPER_COLLECTION for c in o.users_collection)
    ]
    for obj in helpers:
        bpy.data.objects.remove(obj, do_unlink=True)
    animated = len(bpy.data.actions) > 0
    if animated:
        action = bpy.data.actions[0]
        start, end = (int(round(f)) for f in action.frame_range)
        bpy.context.scene.frame_start, bpy.context.scene.frame_end = start, end
    result = bpy.ops.export_scene.fbx(
        filepath=str(target),
        use_selection=False,
        object_types={"ARMATURE", "MESH"},
        apply_unit_scale=True,
        apply_scale_options="FBX_SCALE_UNITS",
        axis_forward="-Z",
        axis_up="Y",
        add_leaf_bones=False,
        use_armature_deform_only=False,
        use_mesh_modifiers=False,
        mesh_smooth_type="FACE",
        bake_anim=animated,
        bake_anim_use_all_actions=False,
        bake_anim_use_nla_strips=False,
        bake_anim_force_startend_keying=True,
        bake_anim_step=1.0,
        bake_anim_simplify_factor=0.0,
    )
    if "FINISHED" not in result:
        raise RuntimeError(f"the FBX exporter returned {sorted(result)}")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: blender_fbx.py IN.glb OUT.fbx", file=sys.stderr)
        return 1
    sys.stdout.flush()
    import os

    os.dup2(2, 1)  # Blender's own output goes to stderr
    try:
        convert(Path(argv[0]).resolve(), Path(argv[1]).resolve())
    except (RuntimeError, OSError) as exc:
        print(f"blender_fbx: {str(exc).strip().splitlines()[-1]}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
