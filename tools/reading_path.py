"""Write docs/reading.md: per lesson, the library files to read, in order, with their size.

    python tools/reading_path.py          # rewrite docs/reading.md
    python tools/reading_path.py --check  # exit 1 when docs/reading.md is out of date

The path is read off the notebooks, not kept by hand. A lesson reaches the modules that
define what its code cells import from ``autoconnect_lite`` (a name re-exported by a package
is followed to the module that defines it; ``zoo.make_character`` through a module alias
counts as its attribute), in the order the lesson first uses them, each followed by the
modules it imports from its own package, or from another that names the same lesson (the
parts it is built from). A file is listed
under the lesson its docstring says explains it ("Explained in lesson 06") when that lesson
reaches it, else under the first lesson that does; the other lessons that use it name it
as read elsewhere. Modules that serve the lessons without being what they teach (the zoo's
procedural characters, the file formats, viewers and pictures, exercise checks, the
shipped figures, paths and run scaffolding, the command line and benchmarks;
:data:`SCAFFOLDING`) are not on the path, and neither is what no lesson reaches: the end of
the file sums both up by package. ``tests/test_reading_path.py`` checks that
docs/reading.md is what this script writes.
"""

from __future__ import annotations

import ast
import json
import re
import sys
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "autoconnect_lite"
OUT = REPO / "docs" / "reading.md"

#: Modules (dotted, below the package; a package stands for everything in it) that serve
#: the lessons without being what they teach, with the reason shown in docs/reading.md.
SCAFFOLDING = {
    "zoo": "the procedural characters the lessons train and test on (used, not taught)",
    "io": "file formats: glTF, RigNet, npz, OBJ, FBX (used, not taught)",
    "viz": "viewers, drawings and widgets the notebooks show things with",
    "tokenizer.drawing": "pictures of token sequences",
    "skinning.figures": "pictures of scalar fields on a mesh",
    "exercises": "the checks of the lessons' exercises",
    "paper.shipped": "reads the figures shipped beside the checkpoints for the lessons",
    "paths": "where files live",
    "runs": "run scaffolding: logs, atomic saves, JSON",
    "devices": "where models run",
    "commands": "the command line's subcommands",
    "cli": "the command line",
    "__main__": "python -m autoconnect_lite",
    "benchmarks": "benchmarks",
}


@dataclass
class Lesson:
    """One notebook's part of the path."""

    number: str
    title: str
    notebook: str
    files: list[str] = field(default_factory=list)  # read here, in order
    earlier: list[str] = field(default_factory=list)  # used here, read in an earlier lesson


@cache
def module_file(dotted: str) -> Path | None:
    """``autoconnect_lite.x.y`` -> its file (a package's ``__init__.py``), or None."""
    base = REPO.joinpath(*dotted.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


@cache
def _tree(dotted: str) -> ast.Module:
    path = module_file(dotted)
    if path is None:
        raise FileNotFoundError(f"no module {dotted}")
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _absolute(dotted: str, node: ast.ImportFrom) -> str:
    """The module a ``from ... import`` in module ``dotted`` names."""
    if not node.level:
        return node.module or ""
    is_package = module_file(dotted) == REPO.joinpath(*dotted.split("."), "__init__.py")
    parts = dotted.split(".")
    base = parts if is_package else parts[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def resolve(dotted: str, name: str, depth: int = 0) -> str:
    """The module that defines ``name`` as seen from module ``dotted`` (a submodule named
    ``name`` is itself; a relative import anywhere in the module, such as a package's lazy
    ``__getattr__``, is followed)."""
    if module_file(f"{dotted}.{name}") is not None:
        return f"{dotted}.{name}"
    if depth > 10:
        return dotted
    for node in ast.walk(_tree(dotted)):
        if isinstance(node, ast.ImportFrom) and node.level:
            for alias in node.names:
                if (alias.asname or alias.name) == name:
                    return resolve(_absolute(dotted, node), alias.name, depth + 1)
    return dotted


def _code_cells(notebook: Path) -> list[ast.Module]:
    """The notebook's code cells, parsed (IPython's ``%`` and ``!`` lines left out)."""
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    out = []
    for cell in cells:
        if cell["cell_type"] != "code":
            continue
        lines = "".join(cell["source"]).splitlines()
        source = "\n".join("" if ln.lstrip().startswith(("%", "!")) else ln for ln in lines)
        out.append(ast.parse(source, filename=str(notebook)))
    return out


def used_modules(notebook: Path) -> list[str]:
    """The library modules a notebook's code uses, in the order it first uses them."""
    order: list[str] = []
    aliases: dict[str, str] = {}  # local name -> library module it is bound to

    def use(module: str) -> None:
        if module not in order:
            order.append(module)

    for cell in _code_cells(notebook):
        for node in ast.walk(cell):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(PACKAGE):
                for alias in node.names:
                    target = resolve(node.module or PACKAGE, alias.name)
                    if target == f"{node.module}.{alias.name}":  # a module itself
                        aliases[alias.asname or alias.name] = target
                    else:
                        use(target)
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith(PACKAGE) and alias.asname:
                        aliases[alias.asname] = alias.name
            elif (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
            ):
                use(resolve(aliases[node.value.id], node.attr))
    return order


def _package_of(dotted: str) -> str:
    parts = dotted.split(".")
    return ".".join(parts[:2])


def library_imports(dotted: str) -> list[str]:
    """The library modules that ``dotted`` imports at its top, in import order."""
    out = []
    for node in _tree(dotted).body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = _absolute(dotted, node)
            for alias in node.names:
                target = resolve(base, alias.name)
                if target not in out:
                    out.append(target)
    return out


def scaffolding_reason(dotted: str) -> str | None:
    """Why a module is scaffolding (the most specific :data:`SCAFFOLDING` entry), or None."""
    rest = dotted.removeprefix(PACKAGE + ".")
    hits = [s for s in SCAFFOLDING if rest == s or rest.startswith(s + ".")]
    return SCAFFOLDING[max(hits, key=len)] if hits else None


def _dotted(path: str) -> str:
    parts = list(Path(path).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _relative(dotted: str) -> str:
    path = module_file(dotted)
    if path is None:
        raise FileNotFoundError(f"no module {dotted}")
    return path.relative_to(REPO).as_posix()


@cache
def lines_of(path: str) -> int:
    return len((REPO / path).read_text(encoding="utf-8").splitlines())


def only_reexports(path: str) -> bool:
    """A module whose code is imports alone (a package's or a documented path's names)."""
    body = ast.parse((REPO / path).read_text(encoding="utf-8")).body
    return all(
        isinstance(n, (ast.Import, ast.ImportFrom))
        or (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))
        or (isinstance(n, ast.Assign) and [getattr(t, "id", "") for t in n.targets] == ["__all__"])
        for n in body
    )


@cache
def _docstring(path: str) -> str:
    return ast.get_docstring(ast.parse((REPO / path).read_text(encoding="utf-8"))) or ""


def summary_line(path: str) -> str:
    """The first paragraph of a module's docstring, on one line."""
    first = _docstring(path).strip().split("\n\n")[0].replace("\n", " ")
    return first.replace("|", "\\|")


def home_lesson(path: str) -> str | None:
    """The lesson a module's docstring says explains it (the first one named)."""
    doc = _docstring(path)
    match = re.search(r"[Ee]xplained in lessons? (\d\d)", doc) or re.search(
        r"[Ll]essons? (\d\d)", doc
    )
    return match[1] if match else None


def reached(notebook: Path) -> list[str]:
    """The files a notebook reaches (see the module docstring), in reading order."""
    number = _key(notebook)
    order: list[str] = []
    stack = [m for m in reversed(used_modules(notebook)) if scaffolding_reason(m) is None]
    while stack:
        module = stack.pop()
        path = _relative(module)
        if path in order:
            continue
        order.append(path)
        parts = [
            m
            for m in library_imports(module)
            if scaffolding_reason(m) is None
            and (_package_of(m) == _package_of(module) or home_lesson(_relative(m)) == number)
        ]
        stack.extend(reversed(parts))
    return order


def _key(notebook: Path) -> str:
    """``"02"`` for a lesson, ``"appendix_pretraining"`` for an appendix notebook."""
    return notebook.name[:2] if notebook.name[:2].isdigit() else notebook.stem


def _heading(key: str) -> str:
    return f"Lesson {key}" if key.isdigit() else f"Appendix `{key}`"


def _title(notebook: Path) -> str:
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    heading = "".join(cells[0]["source"]).splitlines()[0].lstrip("# ").strip()
    return re.sub(r"^(Lesson \d\d|\d\d|Appendix)\s*[·—-]\s*", "", heading)


def reading_path() -> list[Lesson]:
    """The lessons, each with its files to read (see the module docstring)."""
    folder = REPO / "notebooks"
    notebooks = sorted(folder.glob("[0-9][0-9]_*.ipynb")) + sorted(folder.glob("appendix_*.ipynb"))
    reach = {_key(nb): reached(nb) for nb in notebooks}
    owner: dict[str, str] = {}
    for number, files in reach.items():
        for path in files:
            home = home_lesson(path)
            if home in reach and path in reach[home]:
                owner[path] = home
            else:
                owner.setdefault(path, number)
    lessons = []
    for nb in notebooks:
        number = _key(nb)
        lesson = Lesson(number, _title(nb), f"notebooks/{nb.name}")
        for path in reach[number]:
            (lesson.files if owner[path] == number else lesson.earlier).append(path)
        lessons.append(lesson)
    return lessons


def library_files() -> list[str]:
    return sorted(p.relative_to(REPO).as_posix() for p in (REPO / PACKAGE).rglob("*.py"))


def render(lessons: list[Lesson]) -> str:
    """docs/reading.md's text."""
    on_path = {f: lesson.number for lesson in lessons for f in lesson.files}
    everything = library_files()
    total = sum(lines_of(f) for f in everything)
    course = sum(lines_of(f) for f in on_path)
    out = [
        "# The reading path",
        "",
        "Per lesson, the library files that implement what it teaches, in the order to read",
        "them, with their size in lines. The path is read off the notebooks by",
        "`tools/reading_path.py`, which writes this file (`tests/test_reading_path.py` checks",
        "that it is up to date): the modules that define what a lesson's code imports, in the",
        "order it first uses them, each followed by the modules of its own package it is built",
        "from. A file is listed under the lesson its docstring names, the other lessons that",
        "use it point there.",
        "",
        f"**The course is {course:,} lines in {len(on_path)} files**, {course / total:.0%} of",
        f"the library's {total:,} lines in {len(everything)} files. The rest is scaffolding,",
        "summed up at the end: the zoo's procedural characters and the file formats (used by",
        "the lessons, not taught), what the notebooks draw with, the exercise checks, the",
        "command line, benchmarks, and what no lesson calls.",
        "",
    ]
    for lesson in lessons:
        lines = sum(lines_of(f) for f in lesson.files)
        out += [
            f"## {_heading(lesson.number)}: {lesson.title}",
            "",
            f"`{lesson.notebook}`: {len(lesson.files)} files, {lines:,} lines.",
            "",
        ]
        if lesson.files:
            out += ["| # | file | lines | what it is |", "|---:|---|---:|---|"]
            out += [
                f"| {i} | `{f}` | {lines_of(f):,} | {summary_line(f)} |"
                for i, f in enumerate(lesson.files, 1)
            ]
            out.append("")
        if lesson.earlier:
            names = ", ".join(f"`{f}` ({_heading(on_path[f]).lower()})" for f in lesson.earlier)
            out += [f"Also used, read where named: {names}.", ""]
    out += [
        "## Scaffolding",
        "",
        "The library's other files, by package.",
        "",
        "| package | files | lines | what they are |",
        "|---|---:|---:|---|",
    ]
    rest: dict[str, list[str]] = {}
    for f in everything:
        if f not in on_path:
            parts = Path(f).with_suffix("").parts
            rest.setdefault(parts[1] if len(parts) > 2 else "(top level)", []).append(f)
    for key, files in sorted(rest.items()):
        reasons, uncalled = [], []
        for f in files:
            if f.endswith("__init__.py") or only_reexports(f):
                why = "names re-exported from the modules above"
            else:
                why = scaffolding_reason(_dotted(f))
            if why is None:
                uncalled.append(f"`{Path(f).name}`")
            elif why not in reasons:
                reasons.append(why)
        if uncalled:
            reasons.append("called by no lesson: " + ", ".join(uncalled))
        if len(reasons) > 1:  # the re-exports go without saying beside the rest
            reasons = [r for r in reasons if r != "names re-exported from the modules above"]
        lines = sum(lines_of(f) for f in files)
        out.append(f"| `{key}` | {len(files)} | {lines:,} | {'; '.join(reasons)} |")
    out.append("")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    text = render(reading_path())
    if "--check" in argv:
        if not OUT.is_file() or OUT.read_text(encoding="utf-8") != text:
            print(f"{OUT.relative_to(REPO)} is out of date: run python tools/reading_path.py")
            return 1
        return 0
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUT.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
