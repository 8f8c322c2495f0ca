"""``autoconnect-lite bench NAME``: run one of the benchmarks and print its figures."""

from __future__ import annotations

import argparse
import importlib
import pkgutil

from .. import benchmarks

HELP = "run a benchmark and print its figures (`autoconnect-lite bench` lists them)"


def available() -> list[str]:
    """Names of the benchmarks in :mod:`autoconnect_lite.benchmarks`."""
    return sorted(
        i.name for i in pkgutil.iter_modules(benchmarks.__path__) if not i.name.startswith("_")
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="benchmark", metavar="NAME")
    for name in available():
        module = importlib.import_module(f"{benchmarks.__name__}.{name}")
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_bench=module.run)


def run(args: argparse.Namespace) -> int:
    if not getattr(args, "_bench", None):
        print("benchmarks:", ", ".join(available()) or "(none)")
        return 0
    return int(args._bench(args) or 0)
