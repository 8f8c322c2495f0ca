"""``autoconnect-lite skin INPUT -o OUT.glb``: skin weights for a skeleton the mesh already has.

The work is :func:`autoconnect_lite.rigging.skin_mesh`. The output is checked and written
as ``rig`` does it (:func:`~.rig.check_output`, :func:`~.rig.write_atomically`): before
any work, and through a temporary file renamed into place only when complete.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cli import UserError
from . import add_rigging_run_arguments
from .rig import check_character_output, write_atomically

HELP = (
    "skin a skeleton you already have: a glb/gltf with a skin or joint nodes, or a mesh "
    "plus a RigNet rig_info .txt; writes a skinned .glb"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..rigging import MESH_SUFFIXES

    parser.add_argument(
        "input",
        type=Path,
        metavar="INPUT",
        help="a .glb/.gltf with a skeleton (its weights are replaced), or a mesh "
        f"({' '.join(s[1:] for s in MESH_SUFFIXES)}) with a RigNet rig_info",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="OUT.glb",
        help="the skinned character (.glb, .gltf, or .fbx through Blender): the input's mesh "
        "and skeleton, new weights",
    )
    parser.add_argument(
        "--rig",
        type=Path,
        default=None,
        metavar="FILE",
        help="the RigNet rig_info .txt of the mesh, in the mesh file's coordinates (default: "
        "INPUT's own skeleton for glTF, else <stem>_rig.txt, <stem>.txt or "
        "../rig_info/<stem>.txt beside the mesh)",
    )
    parser.add_argument(
        "--checkpoint",
        type=Path,
        default=None,
        help="skinning checkpoint folder (default: the shipped skinning_heat)",
    )
    add_rigging_run_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from ..io import save_character
    from ..rigging import skin_mesh
    from ..runs.devices import resolve_device

    if args.threads < 1:
        raise UserError(f"--threads must be a whole number >= 1, got {args.threads}")
    device = str(resolve_device(args.device))
    check_character_output(args.output)
    for given in (args.input, args.rig):
        if given is not None and args.output.resolve() == given.resolve():
            raise UserError(f"writing {args.output} would overwrite the input {given}")
    result = skin_mesh(
        args.input,
        rig=args.rig,
        skinning=args.checkpoint,
        threads=args.threads,
        device=device,
        progress=not args.quiet,
    )
    character = result.character
    write_atomically({args.output: lambda t: save_character(character, t[args.output])})
    print(result.summary())
    print(f"wrote {args.output}")
    return 0
