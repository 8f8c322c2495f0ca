"""Subcommands of ``autoconnect-lite``; one module each (see :mod:`autoconnect_lite.cli`).

Every command that runs a model takes ``--device`` (:func:`add_device_argument`).
"""

import argparse

from ..devices import DEVICE_CHOICES


def add_device_argument(parser: argparse.ArgumentParser) -> None:
    """``--device auto|cpu|cuda|cuda:N|mps`` (default ``auto``: CUDA when present, else CPU)."""
    parser.add_argument(
        "--device",
        default="auto",
        help=f"where the model runs: {DEVICE_CHOICES} (default auto: the first CUDA GPU "
        "when torch sees one, else the CPU)",
    )
