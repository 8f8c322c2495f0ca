"""The zoo's knobs on the command line: ``--pose rest|contact`` and ``--detail base|dense``.

``train-skin``, ``evaluate-skin`` and ``zoo-samples`` take both (DESIGN §0); the defaults are
the original characters. :func:`add_knob_arguments` adds them to a parser and
:func:`knob_suffix` names a setting in file names and logs.

Explained in lesson 00.
"""

from __future__ import annotations

import argparse

from .generate import DETAILS, POSES


def add_knob_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--pose`` and ``--detail`` (choices :data:`POSES`, :data:`DETAILS`)."""
    parser.add_argument(
        "--pose",
        choices=POSES,
        default=POSES[0],
        help="zoo pose: rest (default) or contact (posed into near contact "
        "by LBS with the rest weights)",
    )
    parser.add_argument(
        "--detail",
        choices=DETAILS,
        default=DETAILS[0],
        help="zoo detail: base (default) or dense (fingers, toes, faces, "
        "hair, cloth and other chains)",
    )


def is_default(pose: str, detail: str) -> bool:
    """True for the original characters (``rest``, ``base``)."""
    return pose == POSES[0] and detail == DETAILS[0]


def knob_suffix(pose: str, detail: str) -> str:
    """``""`` for the defaults, else ``"_{pose}_{detail}"`` (for cache and file names)."""
    return "" if is_default(pose, detail) else f"_{pose}_{detail}"
