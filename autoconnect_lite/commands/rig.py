"""``autoconnect-lite rig INPUT -o OUT.glb``: rig any mesh and save a skinned glTF.

The work is :func:`autoconnect_lite.rigging.rig_mesh`. The outputs are checked before it
starts (suffix, folder, writable) and written to a temporary file in the same folder that
is renamed into place only when complete, so a failure never leaves a partial file.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from ..cli import UserError
from . import (
    add_density_argument,
    add_end_joints_argument,
    add_facing_argument,
    add_refine_argument,
    add_rigging_run_arguments,
)

HELP = "rig a mesh (obj ply stl off glb gltf): skeleton, skin weights, a skinned .glb or .fbx"

#: Suffixes of the main output.
GLTF_SUFFIXES = (".glb", ".gltf")
#: Suffixes of a character output: glTF, or FBX through Blender.
CHARACTER_SUFFIXES = GLTF_SUFFIXES + (".fbx",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..rigging import MAX_VERTICES, MESH_SUFFIXES

    parser.add_argument(
        "input",
        type=Path,
        metavar="INPUT",
        help=f"the mesh ({' '.join(s[1:] for s in MESH_SUFFIXES)}); a rig in it is ignored",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="OUT.glb",
        help="the skinned character (.glb, .gltf, or .fbx through Blender), in the input's "
        "frame and units",
    )
    parser.add_argument(
        "--candidates",
        type=int,
        default=4,
        help="skeleton candidates (greedy + sampled); the model's most likely wins",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the points and the sampling")
    add_end_joints_argument(parser)
    add_refine_argument(parser)
    add_facing_argument(parser)
    add_density_argument(parser)
    parser.add_argument(
        "--names",
        choices=("humanoid", "generic"),
        default="humanoid",
        help="joint names: a humanoid (or quadruped) map found from the skeleton's shape "
        "where one fits, else joint_<i> (default humanoid)",
    )
    parser.add_argument(
        "--temperature",
        type=float,
        default=1.0,
        help="sampling temperature of candidates after the first",
    )
    parser.add_argument(
        "--chooser",
        choices=("likelihood", "implicit_reward", "medial"),
        default="likelihood",
        help="how one candidate is kept: the model's highest mean log-probability per token, "
        "(a DPO checkpoint) the implicit reward against the checkpoint it started from, or "
        "the bones that follow the mesh's medial axis most closely",
    )
    parser.add_argument(
        "--rignet",
        type=Path,
        default=None,
        metavar="OUT.txt",
        help="also write RigNet rig_info text (and its OBJ as OUT.obj)",
    )
    parser.add_argument(
        "--checkpoint",
        type=Path,
        default=None,
        help="RigFormer checkpoint folder (default: data_samples/checkpoints/rigformer_shape)",
    )
    parser.add_argument(
        "--skinning",
        type=Path,
        default=None,
        help="skinning checkpoint folder (default: the shipped skinning_heat)",
    )
    parser.add_argument(
        "--max-vertices",
        type=int,
        default=MAX_VERTICES,
        help="decimate meshes with more vertices than this",
    )
    add_rigging_run_arguments(parser)


def check_output(path: Path, suffixes: tuple[str, ...], what: str) -> None:
    """Refuse an output path that cannot be written, before any work is done.

    Raises
    ------
    UserError
        Wrong suffix, an existing folder of that name, a missing or unwritable folder.
    """
    if path.suffix.lower() not in suffixes:
        raise UserError(f"{what} {path} must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise UserError(f"{what} {path} is a folder")
    folder = path.parent
    if not folder.exists():
        raise UserError(f"cannot write {what} {path}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise UserError(f"cannot write {what} {path}: {folder} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".probe")
    except OSError as exc:
        raise UserError(f"cannot write {what} {path}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)


def check_character_output(path: Path) -> None:
    """:func:`check_output` for a character (glTF or FBX); FBX also needs Blender.

    Raises
    ------
    UserError
        As :func:`check_output`, or ``.fbx`` without ``.venv-blender`` (saying how to make it).
    """
    from ..io.blender import blender_available

    check_output(path, CHARACTER_SUFFIXES, "output")
    if path.suffix.lower() == ".fbx" and (reason := blender_available()) is not None:
        raise UserError(f"writing {path.name} needs Blender: {reason}")


def _temporary_beside(path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    return Path(tmp)


def write_atomically(writes: dict[Path, object]) -> None:
    """Write files through temporaries beside them, renamed into place only when all succeed.

    Parameters
    ----------
    writes : dict
        Final path -> a function ``write(temporary_paths)`` that writes them all; several
        final paths may share one function (it receives the whole temporary mapping).

    Raises
    ------
    UserError
        When a file cannot be written (no space, permissions): nothing is left behind.
    """
    temps = {p: _temporary_beside(p) for p in writes}
    try:
        for fn in dict.fromkeys(writes.values()):
            try:
                fn(temps)
            except OSError as exc:
                raise UserError(
                    f"cannot write {', '.join(map(str, writes))}: {exc.strerror or exc}"
                ) from None
        umask = os.umask(0)
        os.umask(umask)
        for final, tmp in temps.items():
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, final)
    finally:
        for tmp in temps.values():
            tmp.unlink(missing_ok=True)


def run(args: argparse.Namespace) -> int:
    from ..character import Character
    from ..io import save_character
    from ..rigging import RigOptions, rig_mesh
    from ..runs.devices import resolve_device

    options = RigOptions(
        candidates=args.candidates,
        seed=args.seed,
        temperature=args.temperature,
        max_vertices=args.max_vertices,
        threads=args.threads,
        device=str(resolve_device(args.device)),
        end_joints=args.end_joints,
        refine=args.refine,
        facing=args.facing,
        chooser=args.chooser,
        density=args.density,
    )
    check_character_output(args.output)
    outputs = [args.output]
    rignet_obj = None
    if args.rignet is not None:
        check_output(args.rignet, (".txt",), "RigNet output")
        rignet_obj = args.rignet.with_suffix(".obj")
        if args.output.resolve() in (args.rignet.resolve(), rignet_obj.resolve()):
            raise UserError(f"--rignet {args.rignet} would overwrite the output {args.output}")
        outputs += [args.rignet, rignet_obj]
    for path in outputs:
        if path.resolve() == args.input.resolve():
            raise UserError(f"writing {path} would overwrite the input mesh {args.input}")
    try:
        result = rig_mesh(
            args.input,
            options,
            rigformer=args.checkpoint,
            skinning=args.skinning,
            progress=not args.quiet,
        )
    except RuntimeError as exc:
        raise UserError(str(exc)) from None
    naming = result.named(args.names)
    rigged = result.character
    character = Character(rigged.mesh, naming.skeleton, rigged.weights, rigged.family)
    writes = {args.output: lambda t: save_character(character, t[args.output])}
    if args.rignet is not None:

        def write_rignet(t):
            save_character(character, t[args.rignet], obj_path=t[rignet_obj])

        writes[args.rignet] = writes[rignet_obj] = write_rignet
    write_atomically(writes)
    print(result.summary())
    if naming.note:
        print(f"note: {naming.note}")
    elif naming.bone_map is not None:
        print(f"names: the {naming.bone_map.kind} map, {len(naming.bone_map.bones)} bones")
    print(f"wrote {args.output}" + (f", {args.rignet} and {rignet_obj}" if args.rignet else ""))
    return 0
