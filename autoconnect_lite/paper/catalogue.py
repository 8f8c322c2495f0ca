"""The shipped checkpoints, one table: every name a lesson may load, what it is, and which
lessons name it.

Every row is read from the files, not typed: the checkpoints are the folders of
``data_samples/checkpoints`` holding a ``config.json``; what each is comes from that
config (the model's preset, tokenizer, width and depth, steps and training characters, or
a skinning network's bone selection) and from the first heading of the README beside it
(or of its group's README, for ``ablations/*`` and ``scaling/*``); the lessons are the
notebooks of ``notebooks/`` that name it in quotes, backticks or a path (:func:`_mentions`).

Introduced in lesson 00.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..paths import CHECKPOINTS, REPO_ROOT
from ..runs import read_json

#: Where the lessons are, in a clone of the repository.
NOTEBOOKS = REPO_ROOT / "notebooks"


@dataclass(frozen=True)
class CheckpointEntry:
    """One shipped checkpoint.

    Attributes
    ----------
    name : str
        Its folder relative to ``data_samples/checkpoints`` (``"ablations/no_augment"``),
        the name every loader takes.
    kind : str
        ``"RigFormer"``, ``"RigFormer + DPO"``, ``"skinning"``, ``"joint refiner"`` or
        ``"shape encoder"``.
    title : str
        The first heading of its README (or its group's).
    recipe : str
        The facts of its ``config.json``, in words.
    lessons : tuple of str
        The lessons (``"02"``) whose notebook names it.
    """

    name: str
    kind: str
    title: str
    recipe: str
    lessons: tuple[str, ...]


def _title(folder: Path) -> str:
    for readme in (folder / "README.md", folder.parent / "README.md"):
        if readme.is_file() and readme.parent != CHECKPOINTS.parent:
            for line in readme.read_text(encoding="utf-8").splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return ""


def _recipe(config: dict) -> tuple[str, str]:
    """(kind, recipe in words) of a checkpoint's ``config.json``."""
    c, meta = config.get("config", {}), config.get("meta", {})
    if config.get("kind") == "autoconnect-lite/skinning":
        return "skinning", f"{c.get('selection')} bone selection, top {c.get('k')}"
    if config.get("kind") == "autoconnect-lite/joint-refiner":
        return "joint refiner", (
            f"PointNet {c.get('width')} wide on {c.get('neighbours')} points per joint, "
            f"{meta.get('steps', 0):,} steps on `{Path(str(meta.get('rigformer', '?'))).name}`'s "
            "predictions"
        )
    if config.get("kind") == "autoconnect-lite/shape-encoder":
        return "shape encoder", (
            f"`{c.get('preset')}` point encoder pre-trained on occupancy, "
            f"{meta.get('step', 0):,} steps over {c.get('train_count', 0):,} characters"
        )
    shape = f"{c.get('d_model')} wide × {c.get('n_layers')} layers"
    if meta.get("stage"):
        kind = "RigFormer + DPO"
        steps = f"{meta['stage']} from `{Path(str(meta.get('init', '?'))).name}`"
        steps += f", {meta.get('steps', '?'):,} steps"
    else:
        kind = "RigFormer"
        # the training characters: the first checkpoints keep their count in the config,
        # later ones in the run's data record (zoo characters plus the dense ones)
        data = meta.get("data", {})
        count = c.get("train_count") or data.get("train_count", 0) + data.get("density_count", 0)
        steps = f"{meta.get('step', 0):,} steps over {count:,} characters"
        for key, words in (("init", "warm start from"), ("shape_encoder", "encoder from")):
            if meta.get(key):
                steps += f", {words} `{Path(str(meta[key])).name}`"
    return kind, f"`{c.get('name')}` preset, {c.get('tokenizer')} tokens, {shape}, {steps}"


def _mentions(name: str, notebooks: Path) -> tuple[str, ...]:
    """The lessons whose notebooks name checkpoint ``name`` in quotes, backticks or as a
    path segment: its full name, or for a grouped one its leaf when that is a compound
    word (``no_augment``, not ``baseline``)."""
    leaf = name.rsplit("/", 1)[-1]
    names = {name, leaf} if "_" in leaf else {name}
    pattern = re.compile("|".join(rf"(?<=[`\"'/]){re.escape(n)}(?=[`\"'/])" for n in sorted(names)))
    found = []
    for path in sorted(notebooks.glob("[0-9][0-9]_*.ipynb")):
        cells = read_json(path, "notebook").get("cells", [])
        text = "\n".join("".join(cell.get("source", "")) for cell in cells)
        if pattern.search(text):
            found.append(path.name[:2])
    return tuple(found)


def checkpoint_catalogue(notebooks: Path = NOTEBOOKS) -> list[CheckpointEntry]:
    """Every shipped checkpoint, sorted by name.

    Parameters
    ----------
    notebooks : path
        The lessons' folder (the lessons column is empty where it is absent).

    Raises
    ------
    FileNotFoundError
        When ``data_samples/checkpoints`` holds no checkpoint.
    """
    configs = sorted(CHECKPOINTS.rglob("config.json"))
    if not configs:
        raise FileNotFoundError(f"no checkpoint (a folder with config.json) in {CHECKPOINTS}")
    entries = []
    for path in configs:
        folder = path.parent
        name = folder.relative_to(CHECKPOINTS).as_posix()
        kind, recipe = _recipe(read_json(path, "checkpoint config"))
        lessons = _mentions(name, notebooks) if notebooks.is_dir() else ()
        entries.append(CheckpointEntry(name, kind, _title(folder), recipe, lessons))
    return entries


def catalogue_markdown(entries: list[CheckpointEntry]) -> str:
    """The catalogue as a markdown table: name, lessons, what it is (kind and README
    heading), recipe."""
    lines = ["| checkpoint | lessons | what it is | recipe (`config.json`) |"]
    lines.append("|---|---|---|---|")
    for e in entries:
        lessons = ", ".join(e.lessons) or "none"
        lines.append(f"| `{e.name}` | {lessons} | {e.kind}: {e.title} | {e.recipe} |")
    return "\n".join(lines)


__all__ = ["NOTEBOOKS", "CheckpointEntry", "catalogue_markdown", "checkpoint_catalogue"]
