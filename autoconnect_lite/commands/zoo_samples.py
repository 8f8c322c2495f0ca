"""``autoconnect-lite zoo-samples``: write a few zoo characters as skinned ``.glb`` files.

The committed ``data_samples/characters/`` is made by this command with its defaults; it
also writes the folder's ``README.md`` (a table of family, seed, V and J). The files are
byte-deterministic, so running it again reproduces them exactly.
"""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "write zoo characters as skinned .glb files plus a README table (data_samples/characters)"

COMMAND = "autoconnect-lite zoo-samples --out data_samples/characters"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..paths import DATA_SAMPLES

    parser.add_argument(
        "--out",
        default=str(DATA_SAMPLES / "characters"),
        help="output folder (default: data_samples/characters)",
    )
    parser.add_argument("--per-family", type=int, default=2, help="characters per family (2)")
    parser.add_argument(
        "--seed-start",
        type=int,
        default=0,
        help="first seed (default 0; must stay below the test split)",
    )
    from ..zoo.knobs import add_knob_arguments

    add_knob_arguments(parser)


def sample_file_name(
    family: str, seed: int, pose: str = "rest", detail: str = "base", shape: str = "base"
) -> str:
    """``{family}_{seed:03d}.glb``, with :func:`~autoconnect_lite.zoo.knobs.knob_suffix`
    before ``.glb`` off the defaults (``fish_000_contact_dense.glb``, ``fish_000_varied.glb``)."""
    from ..zoo.knobs import knob_suffix

    return f"{family}_{seed:03d}{knob_suffix(pose, detail, shape)}.glb"


def write_samples(
    out: Path,
    per_family: int = 2,
    seed_start: int = 0,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
) -> list[dict]:
    """Write ``per_family`` characters of every family and the README; returns the rows."""
    from ..io import save_character
    from ..zoo import FAMILIES, check_training_seeds, make_character
    from ..zoo.generate import check_knobs

    check_knobs(pose, detail, shape)
    seeds = check_training_seeds(range(seed_start, seed_start + per_family))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for family in FAMILIES:
        for seed in seeds:
            c = make_character(family, seed, pose, detail, shape)
            name = sample_file_name(family, seed, pose, detail, shape)
            save_character(c, out / name)
            rows.append(
                {
                    "family": family,
                    "seed": seed,
                    "V": c.n_vertices,
                    "J": c.skeleton.n_joints,
                    "file": name,
                }
            )
    (out / "README.md").write_text(readme(rows, pose, detail, shape))
    return rows


def readme(rows: list[dict], pose: str = "rest", detail: str = "base", shape: str = "base") -> str:
    """The folder's README: what the files are, the command that makes them, the table."""
    from ..zoo.knobs import is_default

    if is_default(pose, detail, shape):
        call, command = "make_character(family, seed)", COMMAND
    else:
        knobs = {"pose": (pose, "rest"), "detail": (detail, "base"), "shape": (shape, "base")}
        given = {k: v for k, (v, default) in knobs.items() if v != default}
        call = "make_character(family, seed, " + ", ".join(f"{k}={v!r}" for k, v in given.items())
        call += ")"
        flags = " ".join(f"--{k} {v}" for k, v in given.items())
        command = f"autoconnect-lite zoo-samples {flags} --out <folder>"
    lines = [
        "# Zoo sample characters",
        "",
        f"Procedural rigged characters from `autoconnect_lite.zoo.{call}`,",
        "saved as skinned binary glTF (`autoconnect_lite.io.save_character`): mesh, joint",
        "hierarchy and skinning weights. In the library's frame they are normalized (DESIGN §1),",
        "z up, facing -y with their left side at +x (glTF: y up, facing +z).",
        "",
        "Regenerate them, byte for byte, from the repository root with:",
        "",
        "```",
        command,
        "```",
        "",
        "| family | seed | V | J | file |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['family']} | {r['seed']} | {r['V']} | {r['J']} | `{r['file']}` |" for r in rows
    ]
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    if args.per_family < 1:
        raise ValueError(f"--per-family must be at least 1, got {args.per_family}")
    rows = write_samples(
        Path(args.out), args.per_family, args.seed_start, args.pose, args.detail, args.shape
    )
    for r in rows:
        print(f"{r['file']:<20} V={r['V']:>6}  J={r['J']:>3}")
    print(f"wrote {len(rows)} characters and README.md to {args.out}")
    return 0
