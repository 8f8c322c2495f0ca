"""The package's layering rule: a module imports only from its own package or from a lower
layer (README, "The library"), so data flows one way, mesh to tokens to skeleton to file.

Every import is checked, including those inside functions.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import autoconnect_lite

PACKAGE = Path(autoconnect_lite.__file__).parent

#: Lowest first. A room (a package, or a top-level module) imports only from rooms of lower
#: layers; rooms of one layer do not import each other.
LAYERS = [
    {"paths", "runs"},  # where things live; run scaffolding (and where models run: runs.devices)
    {"skeleton"},
    {"character", "lbs"},  # core: the tree, the character, posing
    {"zoo", "io", "viz"},  # characters made, read and written, drawn
    {"tokenizer"},  # lesson 01
    {"scoring"},  # lesson 03: metrics, reward, reports
    {"model", "skinning"},  # lesson 02's network; lesson 05
    {"pretrain"},  # lesson 02: data, training, sampling
    {"dpo"},  # lesson 04
    {"rigging"},  # lesson 06
    {"paper"},  # lesson 07
    {"exercises"},  # every lesson's exercise checks
    {"benchmarks"},
    {"cli"},
]
#: Top-level modules that belong to a room: the documented paths of scoring's modules, and
#: the command line.
ROOM = {"metrics": "scoring", "reward": "scoring", "commands": "cli", "__main__": "cli"}
RANK = {room: i for i, layer in enumerate(LAYERS) for room in layer}


def room_of(module: str) -> str:
    """``autoconnect_lite.pretrain.data`` -> ``pretrain``; the package itself is ``""``."""
    parts = module.split(".")
    room = parts[1] if len(parts) > 1 else ""
    return ROOM.get(room, room)


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every ``autoconnect_lite`` import in ``path``."""
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    package = parts if parts[-1] == "__init__" else parts[:-1]
    if parts[-1] == "__init__":
        package = parts[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("autoconnect_lite"):
                continue
            if target == "autoconnect_lite" or room_of(target) == "":
                names = [f"{target}.{a.name}" for a in node.names]
                out += [(node.lineno, n) for n in names]
            else:
                out.append((node.lineno, target))
        elif isinstance(node, ast.Import):
            out += [
                (node.lineno, a.name) for a in node.names if a.name.startswith("autoconnect_lite")
            ]
    return out


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_room_has_a_layer():
    rooms = {
        ROOM.get(r, r)
        for r in (p.relative_to(PACKAGE).parts[0].removesuffix(".py") for p in MODULES)
    }
    assert rooms - {"__init__"} <= set(RANK), rooms - set(RANK) - {"__init__"}


def test_the_top_level_holds_at_most_eight_modules():
    top = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", "__main__"))
    assert len(top) <= 8, f"{len(top)} modules at the top of the package: {top}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_higher_layer(path):
    rel = path.relative_to(PACKAGE)
    room = ROOM.get(rel.parts[0].removesuffix(".py"), rel.parts[0].removesuffix(".py"))
    # the package's own __init__ re-exports the core names (Skeleton, Character, ...)
    rank = RANK["character"] + 1 if room == "__init__" else RANK[room]
    wrong = []
    for line, target in imports_of(path):
        other = room_of(target)
        if other in ("", "__init__") or other == room:
            continue
        if other not in RANK:  # a name re-exported by the package (Skeleton, ...)
            continue
        if RANK[other] >= rank:
            wrong.append(f"line {line}: {target} (layer {RANK[other]} >= {rank})")
    assert not wrong, f"{rel} (layer {rank}) imports upward or sideways: {wrong}"
