"""``python -m autoconnect_lite`` is the ``autoconnect-lite`` command."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
