"""Subcommands of ``autoconnect-lite``; one module each (see :mod:`autoconnect_lite.cli`).

Every command that runs a model takes ``--device`` (:func:`add_device_argument`).
"""

import argparse
from pathlib import Path

from ..runs.devices import DEVICE_CHOICES


def add_device_argument(parser: argparse.ArgumentParser) -> None:
    """``--device auto|cpu|cuda|cuda:N|mps`` (default ``auto``: CUDA when present, else CPU)."""
    parser.add_argument(
        "--device",
        default="auto",
        help=f"where the model runs: {DEVICE_CHOICES} (default auto: the first CUDA GPU "
        "when torch sees one, else the CPU)",
    )


def add_character_arguments(parser: argparse.ArgumentParser) -> None:
    """``--families``, ``--shape`` and ``--pose``: which zoo characters a RigFormer is
    scored on (``evaluate-rig``, ``compare-rigs``)."""
    from ..zoo.generate import FAMILIES
    from ..zoo.knobs import add_pose_argument, add_shape_argument

    parser.add_argument(
        "--families",
        nargs="+",
        choices=FAMILIES,
        help="zoo families that take turns (default all; one alone tests a held-out family)",
    )
    add_shape_argument(parser)
    add_pose_argument(parser)


def add_real_rigs_argument(parser: argparse.ArgumentParser, help: str) -> None:
    """``--real-rigs [FILE ...]``: real rigged glTF files instead of zoo characters (none
    given: the shared real rigs, resolved by :func:`~autoconnect_lite.paths.real_rig_files`)."""
    parser.add_argument(
        "--real-rigs", type=Path, nargs="*", default=None, metavar="FILE", help=help
    )


def add_end_joints_argument(parser: argparse.ArgumentParser, when: str = "") -> None:
    """``--end-joints keep|drop``: :attr:`~autoconnect_lite.rigging.RigOptions.end_joints`."""
    parser.add_argument(
        "--end-joints",
        choices=("keep", "drop"),
        default="keep",
        help=when + "keep the predicted skeleton's end joints (tips that move nothing, the zoo's "
        "convention) or drop them before skinning, as artists' rigs for game engines end",
    )


def add_facing_argument(parser: argparse.ArgumentParser) -> None:
    """``--facing given|search``: :attr:`~autoconnect_lite.rigging.RigOptions.facing`."""
    from ..rigging.facing import FACINGS

    parser.add_argument(
        "--facing",
        choices=FACINGS,
        default="given",
        help="read the mesh as it comes (given: it stands z up facing -y, as the zoo's "
        "characters and loaded glTF files do) or try the four quarter turns about z and keep "
        "the one the model finds most likely (search: a mesh of unknown orientation)",
    )


def add_refine_argument(parser: argparse.ArgumentParser) -> None:
    """``--refine none|snap|center|learned``: :attr:`~autoconnect_lite.rigging.RigOptions.refine`."""
    from ..pretrain.refine import REFINEMENTS

    parser.add_argument(
        "--refine",
        choices=REFINEMENTS,
        default="learned",
        help="joint placement after decoding: center each joint in its limb's cross-section, "
        "move it by the offset of the refiner trained on the model's errors, "
        "then snap joints outside or near the surface to the deepest point inside within "
        "4.5%% of the character's size (learned, the default); center without the offsets; "
        "snap alone; or none",
    )


def add_density_argument(parser: argparse.ArgumentParser) -> None:
    """``--density coarse|standard|digits``: :attr:`~autoconnect_lite.rigging.RigOptions.density`."""
    from ..model.config import DENSITIES

    parser.add_argument(
        "--density",
        choices=DENSITIES,
        default="standard",
        help="joint density: standard (default); coarse (spines, necks, tails, bodies and "
        "tentacles at half their joints) or digits (with fingers, thumbs, toes and claws; "
        "the shipped checkpoint writes only part of them: see its README), from the "
        "density-aware RigFormer (data_samples/checkpoints/rigformer_shape_density) unless "
        "--checkpoint names another",
    )


def add_rigging_run_arguments(parser: argparse.ArgumentParser) -> None:
    """``--threads``, ``--quiet`` and ``--device``: how ``rig`` and ``skin`` run."""
    parser.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch CPU threads (one is fastest on a busy 2-core machine)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_device_argument(parser)
