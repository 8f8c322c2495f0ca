"""Statistics of the zoo: what a character looks like in numbers, per family and overall.

:func:`describe_character` turns one character into a row; :func:`compute_statistics`
generates many and summarizes them per family; the result is saved as JSON by
``autoconnect-lite zoo-stats`` (the shipped file is ``data_samples/zoo_statistics.json``)
and read back with :func:`load_statistics` and :func:`family_summary`.

JSON layout (``format = "autoconnect-lite zoo statistics"``, ``version = 1``)::

    {
      "format": "autoconnect-lite zoo statistics",
      "version": 1,
      "command": "autoconnect-lite zoo-stats --count 1000 --out ...",
      "knobs": {"pose": "rest", "detail": "base", "shape": "varied"},  # absent: defaults
      "count": 1000,                   # characters described
      "seed_start": 0,                 # family f uses seeds seed_start, seed_start + 1, ...
      "families": ["biped", ...],      # in FAMILIES order
      "columns": ["family", "seed", "n_joints", ...],   # the keys of each row, in order
      "characters": [                  # one row per character
        {"family": "biped", "seed": 0, "n_joints": 26, "n_levels": 9,
         "max_branching": 3, "n_limbs": 5, "n_vertices": 3306,
         "near_contact_share": 0.112}, ...
      ],
      "summary": [                     # one row per family, then one for "all"
        {"family": "biped", "count": 125,
         "n_joints_mean": 29.1, "n_joints_min": 24, "n_joints_max": 35,
         "n_levels_mean": ..., "n_levels_min": ..., "n_levels_max": ...,
         "max_branching_mean": ..., "max_branching_min": ..., "max_branching_max": ...,
         "n_limbs_mean": ..., "n_limbs_min": ..., "n_limbs_max": ...,
         "n_vertices_mean": ..., "n_vertices_min": ..., "n_vertices_max": ...,
         "near_contact_share_mean": ..., "near_contact_share_min": ...,
         "near_contact_share_max": ...,
         "with_near_contact": 0.93},   # share of characters with any near-contact vertex
        ...
      ]
    }

Column meanings: ``n_levels`` is the skeleton's depth + 1 (DESIGN §3's L);
``max_branching`` the largest number of children of one joint; ``n_limbs`` the number of
chain ends (leaf joints: a biped's head, hands and feet, ...); ``near_contact_share`` the
fraction of vertices of :func:`~autoconnect_lite.zoo.contact.near_contact_mask`.

Explained in lesson 00.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from tqdm.auto import tqdm

from ..character import Character
from ..paths import DATA_SAMPLES
from ..runs import read_json, write_json
from .contact import near_contact_share
from .generate import FAMILIES, check_knobs, family_index, make_character
from .knobs import is_default

#: The statistics file shipped with the course.
STATISTICS_FILE = DATA_SAMPLES / "zoo_statistics.json"
FORMAT = "autoconnect-lite zoo statistics"
VERSION = 1
#: The keys of a character row, in order.
COLUMNS = (
    "family",
    "seed",
    "n_joints",
    "n_levels",
    "max_branching",
    "n_limbs",
    "n_vertices",
    "near_contact_share",
)
#: The numeric columns that the summary aggregates.
NUMERIC = COLUMNS[2:]


def describe_character(character: Character, seed: int | None = None) -> dict:
    """One row of statistics about a character (the keys of :data:`COLUMNS`).

    Parameters
    ----------
    character : Character
    seed : int, optional
        Its zoo seed, recorded in the row (``None`` when unknown).

    Returns
    -------
    dict
        ``family, seed, n_joints, n_levels, max_branching, n_limbs, n_vertices,
        near_contact_share``.
    """
    sk = character.skeleton
    return {
        "family": character.family,
        "seed": seed,
        "n_joints": sk.n_joints,
        "n_levels": sk.n_levels,
        "max_branching": max(len(c) for c in sk.children),
        "n_limbs": len(sk.leaves),
        "n_vertices": character.n_vertices,
        "near_contact_share": round(near_contact_share(character), 6),
    }


def seeds_per_family(count: int, families: Iterable[str] = FAMILIES) -> dict[str, int]:
    """Split ``count`` characters over the families as evenly as possible (the first
    families get one more when it does not divide)."""
    fams = list(families)
    base, extra = divmod(int(count), len(fams))
    return {f: base + (i < extra) for i, f in enumerate(fams)}


def summary_rows(rows: list[dict]) -> list[dict]:
    """Per-family summary rows (then one for ``"all"``) of character rows.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`describe_character`.

    Returns
    -------
    list of dict
        ``family, count``, then ``{column}_mean/_min/_max`` for each numeric column, then
        ``with_near_contact`` (share of characters with any near-contact vertex).
    """
    fams = [f for f in FAMILIES if any(r["family"] == f for r in rows)]
    fams += sorted({r["family"] for r in rows} - set(fams), key=str)
    out = []
    for name, group in [(f, [r for r in rows if r["family"] == f]) for f in fams] + [("all", rows)]:
        if not group:
            continue
        row = {"family": name, "count": len(group)}
        for col in NUMERIC:
            values = [r[col] for r in group]
            row[f"{col}_mean"] = round(sum(values) / len(values), 4)
            row[f"{col}_min"] = min(values)
            row[f"{col}_max"] = max(values)
        row["with_near_contact"] = round(
            sum(r["near_contact_share"] > 0 for r in group) / len(group), 4
        )
        out.append(row)
    return out


def compute_statistics(
    count: int = 1000,
    seed_start: int = 0,
    families=None,
    progress: bool = True,
    command: str | None = None,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
) -> dict:
    """Generate ``count`` characters over the families and describe them.

    Parameters
    ----------
    count : int
        Characters in all, split evenly over the families (:func:`seeds_per_family`).
    seed_start : int
        Family ``f`` uses seeds ``seed_start … seed_start + n_f - 1``.
    families : sequence of str, optional
        Defaults to all of :data:`~autoconnect_lite.zoo.FAMILIES`.
    progress : bool
        Show a progress bar.
    command : str, optional
        The command line recorded in the result.
    pose, detail, shape : str
        The zoo's knobs (:func:`~autoconnect_lite.zoo.make_character`); recorded under
        ``knobs`` when not the defaults.

    Returns
    -------
    dict
        The JSON layout of this module's docstring.
    """
    if count < 1:
        raise ValueError(f"--count must be at least 1, got {count}")
    check_knobs(pose, detail, shape)
    fams = list(FAMILIES if families is None else families)
    for f in fams:
        family_index(f)
    plan = [(f, seed_start + i) for f, n in seeds_per_family(count, fams).items() for i in range(n)]
    rows = [
        describe_character(make_character(f, s, pose, detail, shape), s)
        for f, s in tqdm(plan, desc="zoo statistics", disable=not progress)
    ]
    knobs = {"pose": pose, "detail": detail, "shape": shape}
    return {
        "format": FORMAT,
        "version": VERSION,
        "command": command,
        **({} if is_default(pose, detail, shape) else {"knobs": knobs}),
        "count": len(rows),
        "seed_start": int(seed_start),
        "families": fams,
        "columns": list(COLUMNS),
        "characters": rows,
        "summary": summary_rows(rows),
    }


def save_statistics(stats: dict, path) -> Path:
    """Write statistics as JSON (indented, keys in a fixed order); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_json(path, stats, indent=1)


def load_statistics(path=None) -> dict:
    """Read a statistics JSON file (default: the shipped :data:`STATISTICS_FILE`).

    Raises
    ------
    FileNotFoundError
        When the file is missing.
    ValueError
        When it is not a zoo statistics file of this version, naming the file.
    """
    path = Path(STATISTICS_FILE if path is None else path)
    if not path.is_file():
        raise FileNotFoundError(
            f"no zoo statistics file at {path} (make it with "
            "`autoconnect-lite zoo-stats --out PATH`)"
        )
    stats = read_json(path, "zoo statistics file")
    if not isinstance(stats, dict) or stats.get("format") != FORMAT:
        raise ValueError(f"{path} is not a zoo statistics file (format {FORMAT!r})")
    if stats.get("version") != VERSION:
        raise ValueError(
            f"{path} has zoo statistics version {stats.get('version')!r}, "
            f"this library reads version {VERSION}"
        )
    return stats


def family_summary(stats: dict | None = None) -> list[dict]:
    """The per-family summary rows (list of dicts; the last is ``"all"``) of a statistics
    dict, by default of the shipped file."""
    return (load_statistics() if stats is None else stats)["summary"]


def format_table(summary: list[dict]) -> str:
    """A Markdown table of summary rows: mean [min-max] of joints, levels, branching,
    limbs and vertices, mean near-contact share, and the share of characters with any."""
    head = (
        "| family | n | joints | levels | max branching | limbs | vertices | "
        "near contact (mean) | with near contact |"
    )
    lines = [head, "|" + "---|" * 9]
    for r in summary:

        def rng(col, fmt="{:.1f}", r=r):
            return f"{fmt.format(r[col + '_mean'])} [{r[col + '_min']}-{r[col + '_max']}]"

        lines.append(
            f"| {r['family']} | {r['count']} | {rng('n_joints')} | {rng('n_levels')} | "
            f"{rng('max_branching')} | {rng('n_limbs')} | {rng('n_vertices', '{:.0f}')} | "
            f"{100 * r['near_contact_share_mean']:.1f} % | "
            f"{100 * r['with_near_contact']:.0f} % |"
        )
    return "\n".join(lines)


#: The (pose, detail) settings of :func:`nearest_miss_table`, in column order.
SETTINGS = (("rest", "base"), ("rest", "dense"), ("contact", "base"), ("contact", "dense"))


def nearest_miss_table(
    per_family: int = 8,
    seed_start: int = 0,
    families=None,
    k: int = 6,
    settings=SETTINGS,
    progress: bool = False,
) -> dict:
    """Share of the ground-truth influence mass outside each vertex's ``k`` nearest handles
    (:func:`~autoconnect_lite.zoo.contact.mass_outside_nearest_share`), per family and
    setting, averaged over characters (training-split seeds only).

    Parameters
    ----------
    per_family : int
        Characters per family: seeds ``seed_start .. seed_start + per_family - 1``.
    seed_start : int
    families : sequence of str, optional
        Default: all of :data:`FAMILIES`.
    k : int
    settings : sequence of (pose, detail)
    progress : bool

    Returns
    -------
    dict
        ``{"k", "seeds", "settings": ["rest/base", ...], "rows": [{"family": f,
        "rest/base": share, ...}, ..., {"family": "mean", ...}]}``; shares are fractions
        (the mean row averages the family means).
    """
    from .contact import mass_outside_nearest_share
    from .splits import check_training_seeds

    fams = tuple(families or FAMILIES)
    seeds = check_training_seeds(range(seed_start, seed_start + per_family))
    names = [f"{p}/{d}" for p, d in settings]
    rows = []
    work = [(f, p, d) for f in fams for p, d in settings]
    values: dict = {}
    for f, p, d in tqdm(work, desc="nearest-miss", disable=not progress):
        values[(f, p, d)] = sum(
            mass_outside_nearest_share(make_character(f, s, p, d), k) for s in seeds
        ) / len(seeds)
    for f in fams:
        rows.append(
            {
                "family": f,
                **{n: values[(f, p, d)] for n, (p, d) in zip(names, settings, strict=True)},
            }
        )
    rows.append({"family": "mean", **{n: sum(r[n] for r in rows) / len(rows) for n in names}})
    return {"k": k, "seeds": [seeds[0], seeds[-1]], "settings": names, "rows": rows}


def format_nearest_miss(table: dict) -> str:
    """A plain-text table of :func:`nearest_miss_table` (percent)."""
    names = table["settings"]
    title = (
        f"mass outside the {table['k']} nearest handles (% of ground-truth weight), "
        f"seeds {table['seeds'][0]}-{table['seeds'][1]} per family"
    )
    lines = [title, f"{'family':<10}" + "".join(f"{n:>15}" for n in names)]
    for r in table["rows"]:
        lines.append(f"{r['family']:<10}" + "".join(f"{100 * r[n]:>15.2f}" for n in names))
    return "\n".join(lines)
