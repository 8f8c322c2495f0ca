"""Subcommands of ``autoconnect-lite``; one module each (see :mod:`autoconnect_lite.cli`).

Every command that runs a model takes ``--device`` (:func:`add_device_argument`).
"""

import argparse
from pathlib import Path

from ..devices import DEVICE_CHOICES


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
    given: the shared real rigs, resolved by :func:`real_rig_files`)."""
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


def real_rig_files(files, names, what: str) -> tuple[list, list[str]]:
    """The files a ``--real-rigs [FILE ...]`` option names, and how to show them.

    Parameters
    ----------
    files : list of Path
        The files given; none: ``names`` in the real rigs' folder
        (:func:`autoconnect_lite.paths.real_rigs_dir`).
    names : sequence of str
        The default files, relative to that folder.
    what : str
        What the command does with them, for the error when the folder is absent
        (``"scores the artists' weights of"``).

    Returns
    -------
    paths : list of Path
    shown : list of str
        As JSON and tables name them (``real_rigs/NAME`` for the defaults).
    """
    from ..cli import UserError
    from ..paths import real_rigs_dir

    if files:
        return list(files), [str(f) for f in files]
    root = real_rigs_dir()
    if root is None:
        raise UserError(
            f"--real-rigs without files {what} ../shared/real_rigs, which is absent "
            "(run autoconnect-lite fetch-real-rigs, or name the files)"
        )
    return [root / name for name in names], [f"real_rigs/{name}" for name in names]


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
