"""The ``autoconnect-lite`` command line: thin wrappers that parse, call and print.

Each subcommand is a module in :mod:`autoconnect_lite.commands` that defines

- ``HELP``: a one-line description,
- ``add_arguments(parser)``: its options,
- ``run(args) -> int``: the work, returning the exit code.

The module name, with ``_`` written as ``-``, is the subcommand's name
(``commands/evaluate_rig.py`` is ``autoconnect-lite evaluate-rig``). Benchmarks live in
:mod:`autoconnect_lite.benchmarks` and run through ``autoconnect-lite bench NAME``.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import __version__, commands


class UserError(Exception):
    """A problem with the user's input: printed as one line, exit code 2."""


def _command_modules():
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            yield (
                info.name.replace("_", "-"),
                importlib.import_module(f"{commands.__name__}.{info.name}"),
            )


def build_parser() -> argparse.ArgumentParser:
    """The parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="autoconnect-lite",
        description="Auto-Connect at laptop scale: tokenize, train, evaluate and rig.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in _command_modules():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``autoconnect-lite``; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 0
    try:
        return int(args._run(args) or 0)
    except (UserError, ValueError, FileNotFoundError, PermissionError, IsADirectoryError) as exc:
        print(f"autoconnect-lite {args.command}: error: {exc}", file=sys.stderr)
        return 2
