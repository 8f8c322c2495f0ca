"""How a character is built, measured the same way on zoo and real characters.

:func:`describe_build` measures one character (zoo or loaded from a file) in its own
frame, z up:

- ``head``: the head's height over the character's height. The head joint is the
  shallowest joint whose name contains ``head`` (else the deepest containing ``neck``, as
  in CesiumMan); the head reaches from that joint (or the lowest vertex moved mostly by it
  or a joint below it, if lower) to the highest such vertex.
- ``arms`` and ``legs``: the lengths (along the bones, so the pose does not matter) of the
  paired limbs over the height. Arms are the longest mirrored pair of branches (first
  joints on opposite sides of ``x = 0``) leaving the head's nearest branching ancestor (a
  biped's chest, a quadruped's fore legs, a bird's wings); legs the longest mirrored pair
  leaving the first branching joint between the root and there (the hips). A limb's
  length runs from the branch point to its farthest leaf.
- ``arm_angle``: the angle in degrees between ``-z`` and the arm, from its first joint to
  its farthest leaf: about 0 hanging, 45 in an A pose, 90 in a T pose.
- ``pieces``: connected pieces of the surface after welding coincident vertices (so that
  the seams of a glTF file do not split a piece); ``open``: the share of the surface area
  on pieces with a boundary (not closed).

Measures that do not apply (no head joint, no paired limbs) are ``None``.
:func:`build_table` summarizes them per family for each zoo shape beside real characters,
and :func:`format_build_table` prints it (``autoconnect-lite zoo-stats --build``).

Lesson 00 tours the base zoo; the varied shape is not in a lesson yet (its measures
beside the real characters are in ``data_samples/README.md``).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from tqdm.auto import tqdm

from ..character import Character
from ..skeleton import Skeleton
from .generate import FAMILIES, SHAPES, make_character
from .splits import check_training_seeds

#: The measures of :func:`describe_build`, in table order.
MEASURES = ("head", "arms", "legs", "arm_angle", "pieces", "open")


def head_joint(skeleton: Skeleton) -> int | None:
    """The shallowest joint named ``*head*``, else the deepest ``*neck*``, else ``None``."""
    levels = skeleton.levels
    names = [n.lower() for n in skeleton.names]
    heads = [j for j, n in enumerate(names) if "head" in n]
    if heads:
        return min(heads, key=lambda j: (levels[j], j))
    necks = [j for j, n in enumerate(names) if "neck" in n]
    return max(necks, key=lambda j: (levels[j], -j)) if necks else None


def _reach(skeleton: Skeleton, joint: int) -> tuple[float, int]:
    """(length, leaf): the longest path along the bones from ``joint`` down to a leaf."""
    best, leaf = 0.0, joint
    for c in skeleton.children[joint]:
        length, end = _reach(skeleton, c)
        length += float(np.linalg.norm(skeleton.joints[c] - skeleton.joints[joint]))
        if length > best:
            best, leaf = length, end
    return best, leaf


def _limb_pair(skeleton: Skeleton, branch: int, exclude: int | None):
    """The longest mirrored pair of child branches of ``branch`` (``exclude``: a child not
    to use): ``(mean length from branch, [(first joint, farthest leaf)] * 2)`` or ``None``."""
    x = skeleton.joints[:, 0]
    kids = [c for c in skeleton.children[branch] if c != exclude]
    reach = {c: _reach(skeleton, c) for c in kids}
    length = {
        c: reach[c][0] + float(np.linalg.norm(skeleton.joints[c] - skeleton.joints[branch]))
        for c in kids
    }
    best = None
    for i, a in enumerate(kids):
        for b in kids[i + 1 :]:
            xa, xb = x[a] - x[branch], x[b] - x[branch]
            if xa * xb >= 0 or abs(xa + xb) > 0.3 * (abs(xa) + abs(xb)):
                continue
            mean = 0.5 * (length[a] + length[b])
            if best is None or mean > best[0]:
                best = (mean, [(a, reach[a][1]), (b, reach[b][1])])
    return best


def _pieces(mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh's pieces after welding coincident vertices.

    Returns
    -------
    keep : (F,) bool array
        Faces that keep three distinct vertices once welded.
    piece : (F,) int array
        The piece of each kept face (-1 for the others), numbered from 0.
    open_piece : (P,) bool array
        Whether each piece has a boundary edge (an edge of one face only).
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    extent = float(np.ptp(v, axis=0).max()) or 1.0
    _, weld = np.unique(np.round(v / (1e-6 * extent)), axis=0, return_inverse=True)
    f = weld.reshape(-1)[np.asarray(mesh.faces)]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[keep]
    n = int(weld.max()) + 1
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    graph = coo_matrix((np.ones(len(edges), np.int8), (edges[:, 0], edges[:, 1])), (n, n))
    _, label = connected_components(graph, directed=False)
    _, kept_piece = np.unique(label[f[:, 0]], return_inverse=True)
    kept_piece = kept_piece.reshape(-1)
    _, inverse, counts = np.unique(
        np.sort(edges, axis=1), axis=0, return_inverse=True, return_counts=True
    )
    lone = counts[inverse.reshape(-1)] == 1
    open_piece = np.zeros(int(kept_piece.max()) + 1 if len(f) else 0, dtype=bool)
    open_piece[np.tile(kept_piece, 3)[lone]] = True
    piece = np.full(len(keep), -1)
    piece[keep] = kept_piece
    return keep, piece, open_piece


def _limbs(sk: Skeleton, head: int, height: float) -> dict:
    """``arms``, ``arm_angle`` and ``legs`` of a skeleton whose head joint is ``head`` (the
    keys that apply)."""
    out = {}
    branching = [j for j in sk.ancestors(head) if len(sk.children[j]) > 1]
    if not branching:
        return out
    chest = branching[0]
    toward = next(c for c in sk.children[chest] if head in sk.subtree(c))
    arms = _limb_pair(sk, chest, toward)
    if arms is not None:
        out["arms"] = arms[0] / height
        angles = []
        for first, leaf in arms[1]:
            d = sk.joints[leaf] - sk.joints[first]
            cos = -d[2] / max(float(np.linalg.norm(d)), 1e-12)
            angles.append(float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))))
        out["arm_angle"] = float(np.mean(angles))
    hips = [j for j in sk.ancestors(chest) if len(sk.children[j]) > 1]
    if hips:  # the branching joint nearest the root
        below = next(c for c in sk.children[hips[-1]] if chest in sk.subtree(c))
        legs = _limb_pair(sk, hips[-1], below)
        if legs is not None:
            out["legs"] = legs[0] / height
    return out


def describe_build(character: Character) -> dict:
    """The measures of :data:`MEASURES` (see the module docstring) of one character.

    Parameters
    ----------
    character : Character
        In any frame with z up.

    Returns
    -------
    dict
        ``head, arms, legs`` (shares of the height) and ``arm_angle`` (degrees), each
        ``None`` where it does not apply; ``pieces`` (int) and ``open`` (share of area).
    """
    sk, v = character.skeleton, character.vertices
    height = float(np.ptp(v[:, 2])) or 1.0
    out: dict = dict.fromkeys(MEASURES)
    h = head_joint(sk)
    if h is not None:
        main = character.weights.argmax(axis=1)
        z = v[np.isin(main, sk.subtree(h)), 2]
        if len(z):  # from the head joint (the top of the neck) or lower, to the top
            out["head"] = (float(z.max()) - min(float(z.min()), sk.joints[h, 2])) / height
        out.update(_limbs(sk, h, height))
    keep, piece, open_piece = _pieces(character.mesh)
    tri = v[np.asarray(character.mesh.faces)]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    out["pieces"] = len(open_piece)
    out["open"] = float(area[keep][open_piece[piece[keep]]].sum()) / (float(area.sum()) or 1.0)
    return out


def _summary(rows: list[dict]) -> dict:
    """Per measure: ``mean``, ``min``, ``max`` over the rows where it applies (``None``
    when it applies to none), and ``count``."""
    out: dict = {"count": len(rows)}
    for m in MEASURES:
        values = [r[m] for r in rows if r[m] is not None]
        out[m] = (
            {"mean": float(np.mean(values)), "min": float(min(values)), "max": float(max(values))}
            if values
            else None
        )
    return out


def build_table(
    per_family: int = 16,
    seed_start: int = 0,
    real: dict | None = None,
    families=None,
    shapes=SHAPES,
    progress: bool = False,
    pose: str = "rest",
    detail: str = "base",
) -> dict:
    """:func:`describe_build` per family and zoo shape, beside real characters.

    Parameters
    ----------
    per_family : int
        Zoo characters per family and shape (seeds ``seed_start ...``, training split).
    seed_start : int
    real : dict of str -> Character, optional
        Real characters by name, each measured as it is.
    families : sequence of str, optional
        Default: all of :data:`FAMILIES`.
    shapes : sequence of str
    progress : bool
    pose, detail : str
        The zoo's other knobs, the same for every shape.

    Returns
    -------
    dict
        ``{"seeds": [first, last], "rows": [{"name": "biped/base", **summary}, ...,
        {"name": "KayKit_Knight", **summary of one}]}``; a summary holds ``count`` and, per
        measure, ``{"mean", "min", "max"}`` or ``None``.
    """
    if per_family < 1:
        raise ValueError(f"per_family must be at least 1, got {per_family}")
    seeds = check_training_seeds(range(seed_start, seed_start + per_family))
    fams = tuple(families or FAMILIES)
    work = [(f, shape) for f in fams for shape in shapes]
    rows = []
    for f, shape in tqdm(work, desc="build measures", disable=not progress):
        described = [describe_build(make_character(f, s, pose, detail, shape)) for s in seeds]
        rows.append({"name": f"{f}/{shape}", **_summary(described)})
    for name, character in (real or {}).items():
        rows.append({"name": name, **_summary([describe_build(character)])})
    return {"seeds": [seeds[0], seeds[-1]], "rows": rows}


def format_build_table(table: dict) -> str:
    """A Markdown table of :func:`build_table`: the mean and, for zoo rows, the range of
    each measure (``-`` where none applies)."""
    head = (
        "| characters | n | head / height | arms / height | legs / height | arm angle (deg) "
        "| pieces | open surface |"
    )
    lines = [head, "|" + "---|" * 8]
    for r in table["rows"]:
        cells = []
        for m, fmt in zip(
            MEASURES, ("{:.2f}", "{:.2f}", "{:.2f}", "{:.0f}", "{:.1f}", "{:.0%}"), strict=True
        ):
            s = r[m]
            if s is None:
                cells.append("-")
            elif r["count"] == 1:
                cells.append(fmt.format(s["mean"]) if m != "pieces" else f"{s['mean']:.0f}")
            else:
                lo, hi = (
                    (f"{s['min']:.0f}", f"{s['max']:.0f}")
                    if m == "pieces"
                    else (fmt.format(s["min"]), fmt.format(s["max"]))
                )
                cells.append(f"{fmt.format(s['mean'])} [{lo}-{hi}]")
        lines.append(f"| {r['name']} | {r['count']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
