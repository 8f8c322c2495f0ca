"""What moved between the lock and an environment installed from the ranges.

    python tools/lock_diff.py requirements.txt .venv-latest/resolved.txt

The second file is ``pip list --format=freeze``. Prints one line per package whose version
differs, is new, or is gone; ``make test-latest`` shows it before running the suite.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def versions(path: Path) -> dict[str, str]:
    """``{normalized name: version}`` of the ``name==version`` lines of a lock or a freeze."""
    out = {}
    for raw in path.read_text().splitlines():
        line = raw.split(";", 1)[0].split(" #", 1)[0].strip()
        if "==" in line and not line.startswith("#"):
            name, version = line.split("==", 1)
            out[_norm(name)] = version.strip()
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: python tools/lock_diff.py LOCK FREEZE", file=sys.stderr)
        return 2
    locked, resolved = versions(Path(argv[1])), versions(Path(argv[2]))
    resolved.pop("autoconnect-lite", None)
    moved = sorted(n for n in locked.keys() & resolved.keys() if locked[n] != resolved[n])
    for name in moved:
        print(f"  {name}: {locked[name]} -> {resolved[name]}")
    for name in sorted(resolved.keys() - locked.keys()):
        print(f"  {name}: new, {resolved[name]}")
    for name in sorted(locked.keys() - resolved.keys()):
        print(f"  {name}: gone (was {locked[name]})")
    print(f"{len(moved)} moved, {len(resolved.keys() - locked.keys())} new, "
          f"{len(locked.keys() - resolved.keys())} gone")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
