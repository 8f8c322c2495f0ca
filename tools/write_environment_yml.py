"""Write environment.yml (the conda environment) from the lock, so both install the same versions.

    python tools/write_environment_yml.py requirements.txt environment.yml

Run by ``make lock``; ``tests/test_packaging.py`` checks that the two files agree.
"""

from __future__ import annotations

import sys
from pathlib import Path

HEADER = """\
# Conda environment for autoconnect-lite, generated from the lock requirements.txt by
# `make lock` (tools/write_environment_yml.py): the same exact versions as `make env`.
# Do not edit by hand. Create it with
#   conda env create -f environment.yml && conda activate autoconnect-lite
# torch is the CPU build (2.13.0+cpu): where pip cannot find it, add PyTorch's CPU wheel index
# (pip's --extra-index-url) before creating the environment.
name: autoconnect-lite
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
"""


def pinned_lines(lock: Path) -> list[str]:
    """The requirement lines of a pip-compile lock: ``name==version`` with any marker.

    Parameters
    ----------
    lock : Path
        A file written by ``pip-compile`` (comments and ``# via`` lines are skipped).

    Returns
    -------
    list of str
        One line per pinned package, in the lock's order.
    """
    lines = []
    for raw in lock.read_text().splitlines():
        line = raw.split(" #", 1)[0].strip()
        if not line or line.startswith(("#", "-")):
            continue
        if "==" not in line:
            raise ValueError(f"{lock}: {raw!r} is not pinned with ==")
        lines.append(line)
    return lines


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    lock, out = Path(argv[1]), Path(argv[2])
    body = "".join(f"      - {line}\n" for line in pinned_lines(lock))
    out.write_text(HEADER + body + "      - -e .\n")
    print(f"wrote {out} ({len(pinned_lines(lock))} pinned packages from {lock})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
