"""Subcommands of ``autoconnect-lite``; one module each (see :mod:`autoconnect_lite.cli`)."""
