"""``autoconnect-lite fetch-real-rigs``: download the real rigged characters and check them.

Seven files (about 4.4 MB: six rigged characters made by others and one buffer) from the
public repositories they come from, at pinned commits, each checked against the sha256 kept
in the library (:mod:`autoconnect_lite.io.real_rigs`). Files already there with the right
checksum are skipped; a download with another checksum is refused and not kept (exit 2).
The folder then holds ``LICENSES.md`` (licences, attribution, sources) and
``manifest.json``, and :func:`autoconnect_lite.paths.real_rigs_dir` finds it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "download the real rigged characters (CC0 / CC BY) from their sources, checking sha256"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..io.real_rigs import RAW_GITHUB
    from ..paths import REAL_RIGS_VAR, real_rigs_cache_dir

    parser.add_argument(
        "--dest",
        type=Path,
        default=None,
        help=f"folder to download to (default ${REAL_RIGS_VAR}, else {real_rigs_cache_dir()})",
    )
    parser.add_argument(
        "--base-url",
        default=RAW_GITHUB,
        help=f"where OWNER/REPO/COMMIT/PATH are served (default {RAW_GITHUB})",
    )
    parser.add_argument(
        "--timeout", type=float, default=30.0, help="seconds to wait for the server (30)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no tqdm bar")


def run(args: argparse.Namespace) -> int:
    from ..cli import UserError
    from ..io.real_rigs import DownloadError, fetch_real_rigs
    from ..paths import real_rigs_cache_dir

    if not args.timeout > 0:
        raise UserError(f"--timeout must be positive, got {args.timeout:g}")
    dest = args.dest if args.dest is not None else real_rigs_cache_dir()
    try:
        status = fetch_real_rigs(dest, args.base_url, args.timeout, not args.no_progress)
    except DownloadError as exc:
        raise UserError(str(exc)) from None
    for name, what in status.items():
        print(f"{what:<8} {name}")
    fetched = sum(what == "fetched" for what in status.values())
    print(
        f"{fetched} fetched, {len(status) - fetched} already present, all checked, in {dest}"
        f" (licences: {dest / 'LICENSES.md'})"
    )
    return 0
