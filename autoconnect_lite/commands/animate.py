"""``autoconnect-lite animate RIGGED.glb --clip SOURCE.glb[:ANIMATION] -o OUT.glb``.

A motion clip of one rigged file played by another rigged character: both skeletons get
their bone map (:func:`~autoconnect_lite.rigging.naming.find_bone_map`: from the names
when the file already carries a map's names, else from the skeleton's shape), the clip is
read (:func:`~autoconnect_lite.io.gltf_animation.load_clip`) and transferred
(:func:`~autoconnect_lite.rigging.retarget.retarget`), and the character is written with
the clip as its animation (glTF rotation channels, a translation channel for root
motion; or FBX through Blender). The character keeps its own joint names.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cli import UserError
from .rig import check_character_output, write_atomically

HELP = "play a motion clip of one rigged glb/gltf on another rigged character; writes .glb or .fbx"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "input", type=Path, metavar="RIGGED.glb", help="the rigged character (.glb or .gltf)"
    )
    parser.add_argument(
        "--clip",
        required=True,
        metavar="SOURCE.glb[:ANIMATION]",
        help="a rigged .glb/.gltf with animations, and which one (default its first)",
    )
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="OUT.glb",
        help="the animated character (.glb, .gltf, or .fbx through Blender)",
    )
    parser.add_argument("--fps", type=float, default=30.0, help="frames per second sampled")


def parse_clip(text: str) -> tuple[Path, str | None]:
    """``SOURCE.glb[:ANIMATION]`` -> (path, animation or None)."""
    for suffix in (".glb", ".gltf"):
        at = text.lower().rfind(suffix + ":")
        if at >= 0:
            return Path(text[: at + len(suffix)]), text[at + len(suffix) + 1 :] or None
    return Path(text), None


def run(args: argparse.Namespace) -> int:
    from ..io import load_character, save_character
    from ..io.gltf_animation import load_clip
    from ..rigging.naming import NamingError, find_bone_map
    from ..rigging.retarget import retarget

    source_path, animation = parse_clip(args.clip)
    if source_path.suffix.lower() not in (".glb", ".gltf"):
        raise UserError(f"--clip {args.clip}: the clip's file must be a .glb or .gltf")
    check_character_output(args.output)
    for given in (args.input, source_path):
        if args.output.resolve() == given.resolve():
            raise UserError(f"writing {args.output} would overwrite the input {given}")
    target = load_character(args.input)
    source, clip = load_clip(source_path, animation, fps=args.fps)
    maps = {}
    for what, path, character in (("character", args.input, target), ("clip", source_path, source)):
        try:
            maps[what] = find_bone_map(character.skeleton)
        except NamingError as exc:
            raise UserError(
                f"{path}: no humanoid or quadruped bone map fits the {what}'s skeleton ({exc})"
            ) from None
    moved = retarget(target, maps["character"], source, maps["clip"], clip)
    write_atomically(
        {
            args.output: lambda t: save_character(
                target,
                t[args.output],
                animation=moved.rotations,
                fps=moved.fps,
                root_positions=moved.root_positions,
            )
        }
    )
    print(
        f"{clip.name!r} of {source_path.name}: {clip.n_frames} frames at {clip.fps:g} fps "
        f"({clip.duration:.2f} s), {maps['clip'].kind} map: {len(moved.bones)} of the "
        f"character's {len(maps['character'].bones)} mapped bones move"
    )
    print(f"wrote {args.output}")
    return 0
