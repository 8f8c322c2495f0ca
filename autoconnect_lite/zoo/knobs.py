"""The zoo's knobs on the command line: ``--pose rest|contact``, ``--detail base|dense`` and
``--shape base|varied``.

``train-skin``, ``evaluate-skin``, ``zoo-samples`` and ``zoo-stats`` take all three
(DESIGN §0); ``train-rig`` and ``evaluate-rig`` take ``--shape``. The defaults are the
original characters. :func:`add_knob_arguments` adds them to a parser and
:func:`knob_suffix` names a setting in file names and logs.

Explained in lesson 00.
"""

from __future__ import annotations

import argparse

from .generate import DETAILS, POSES, SHAPES


def add_knob_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--pose``, ``--detail`` and ``--shape`` (choices :data:`POSES`,
    :data:`DETAILS`, :data:`SHAPES`)."""
    add_pose_argument(parser)
    parser.add_argument(
        "--detail",
        choices=DETAILS,
        default=DETAILS[0],
        help="zoo detail: base (default) or dense (fingers, toes, faces, "
        "hair, cloth and other chains)",
    )
    add_shape_argument(parser)


def add_pose_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--pose`` (choices :data:`POSES`, default ``rest``)."""
    parser.add_argument(
        "--pose",
        choices=POSES,
        default=POSES[0],
        help="zoo pose: rest (default) or contact (posed into near contact "
        "by LBS with the rest weights)",
    )


def add_shape_argument(
    parser: argparse.ArgumentParser,
    default: str | None = SHAPES[0],
    choices: tuple[str, ...] = SHAPES,
) -> None:
    """Add ``--shape`` (choices :data:`SHAPES`, or ``choices``: ``train-rig`` also takes
    ``mixed``); ``default=None`` leaves it unset when not given (``train-rig``: the
    training data's ``zoo_shape``)."""
    said = default or "the training data's zoo_shape"
    mixed = ", or mixed (half of each)" if "mixed" in choices else ""
    parser.add_argument(
        "--shape",
        choices=choices,
        default=default,
        help="zoo shape: base or varied (stylized proportions, T and A poses, a surface of "
        f"separate, intersecting and open pieces){mixed}; default {said}",
    )


def is_default(pose: str, detail: str, shape: str = "base") -> bool:
    """True for the original characters (``rest``, ``base``, ``base``)."""
    return pose == POSES[0] and detail == DETAILS[0] and shape == SHAPES[0]


def knob_suffix(pose: str, detail: str, shape: str = "base") -> str:
    """``""`` for the defaults, else ``"_{pose}_{detail}"`` when either differs, then
    ``"_{shape}"`` when the shape does (for cache and file names).

    Examples
    --------
    >>> knob_suffix("rest", "base"), knob_suffix("contact", "dense")
    ('', '_contact_dense')
    >>> knob_suffix("rest", "base", "varied"), knob_suffix("contact", "base", "varied")
    ('_varied', '_contact_base_varied')
    """
    knobs = "" if pose == POSES[0] and detail == DETAILS[0] else f"_{pose}_{detail}"
    return knobs + ("" if shape == SHAPES[0] else f"_{shape}")
