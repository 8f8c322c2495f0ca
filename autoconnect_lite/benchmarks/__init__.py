"""Benchmarks run by ``autoconnect-lite bench NAME``: one module each.

A benchmark module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``, and prints its figures. Performance targets live here, never in
timed unit tests.
"""
