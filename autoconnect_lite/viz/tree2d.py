"""The skeleton tree in 2D (matplotlib): one row per level, children in canonical order.

Reading a row from left to right gives that level's joints in the order the Auto-Connect
tokenizer writes them (breadth-first, canonical child order, DESIGN §2-§3).

Explained in lesson 00; reused in lessons 01 (token order) and 03 (tree edit distance).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..skeleton import Skeleton
from .colors import ROOT_COLOR, level_colors

#: Above this many joints, ``labels="auto"`` writes no labels (they would overlap).
AUTO_LABEL_MAX = 30


def tree_layout(skeleton: Skeleton) -> np.ndarray:
    """2D positions of the joints for drawing the tree.

    ``y = -level`` (the root on top, one row per level). The leaves, visited depth first in
    canonical child order, sit at ``x = 0, 1, 2, ...``; a parent sits midway between its
    first and last child. Siblings therefore appear left to right in canonical order and
    no edges cross.

    Parameters
    ----------
    skeleton : Skeleton

    Returns
    -------
    (J, 2) array of float
    """
    if not isinstance(skeleton, Skeleton):
        raise TypeError(f"expected an autoconnect_lite.Skeleton, got {type(skeleton).__name__}")
    x = np.zeros(skeleton.n_joints)
    next_leaf = 0
    # iterative post-order walk (a deep chain would overflow recursion)
    stack: list[tuple[int, bool]] = [(skeleton.root, False)]
    while stack:
        j, done = stack.pop()
        kids = skeleton.children[j]
        if not kids:
            x[j] = next_leaf
            next_leaf += 1
        elif done:
            x[j] = 0.5 * (x[kids[0]] + x[kids[-1]])
        else:
            stack.append((j, True))
            stack.extend((k, False) for k in reversed(kids))
    return np.stack([x, -skeleton.levels.astype(np.float64)], axis=1)


@dataclass
class TreeDrawing:
    """What :func:`draw_tree` drew.

    Attributes
    ----------
    ax : matplotlib.axes.Axes
    positions : (J, 2) array of float
        Node centres (see :func:`tree_layout`).
    nodes : matplotlib.collections.PathCollection
        One marker per joint, in joint index order.
    edges : matplotlib.collections.LineCollection
        One segment per bone, in ``skeleton.bones`` order.
    """

    ax: object
    positions: np.ndarray
    nodes: object
    edges: object

    @property
    def figure(self):
        return self.ax.figure

    def __repr__(self) -> str:
        return f"TreeDrawing(J={len(self.positions)})"


def _labels(skeleton: Skeleton, labels) -> list[str] | None:
    if labels is None:
        return None
    if isinstance(labels, str):
        if labels == "auto":
            return list(skeleton.names) if skeleton.n_joints <= AUTO_LABEL_MAX else None
        if labels == "names":
            return list(skeleton.names)
        if labels == "index":
            return [str(j) for j in range(skeleton.n_joints)]
        if labels == "bfs":
            rank = np.empty(skeleton.n_joints, dtype=np.int64)
            rank[skeleton.bfs_order] = np.arange(skeleton.n_joints)
            return [str(r) for r in rank]
        raise ValueError(
            f"labels must be 'auto', 'names', 'index', 'bfs', None or one string per joint, "
            f"got {labels!r}"
        )
    labels = [str(s) for s in labels]
    if len(labels) != skeleton.n_joints:
        raise ValueError(f"got {len(labels)} labels for {skeleton.n_joints} joints")
    return labels


def draw_tree(
    skeleton: Skeleton,
    ax=None,
    labels: str | Sequence[str] | None = "auto",
    node_colors=None,
    node_size: float = 120.0,
    title: str | None = None,
) -> TreeDrawing:
    """Draw the skeleton's tree: levels as rows, canonical child order left to right.

    Nodes are coloured by level like the 3D viewers (the root outlined in red).

    Parameters
    ----------
    skeleton : Skeleton
    ax : matplotlib.axes.Axes, optional
        Drawn into a new figure when omitted.
    labels : {"auto", "names", "index", "bfs"}, sequence of str, or None
        Text beside each node: joint names, joint indices, the position in breadth-first
        (token) order, your own strings, or nothing. ``"auto"`` writes names for trees of
        at most 30 joints.
    node_colors : (J, 3) or (J, 4) array, optional
        Colours overriding the level colours (e.g. matched / unmatched joints).
    node_size : float
        Marker area in points².
    title : str, optional

    Returns
    -------
    TreeDrawing
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    pos = tree_layout(skeleton)
    text = _labels(skeleton, labels)
    colors = level_colors(skeleton.levels) if node_colors is None else np.asarray(node_colors)
    if len(colors) != skeleton.n_joints:
        raise ValueError(f"got {len(colors)} node colours for {skeleton.n_joints} joints")
    new_figure = ax is None
    if new_figure:
        width = min(max(5.0, 0.85 * (pos[:, 0].max() + 1) + 1.5), 16.0)
        height = min(max(2.5, 0.7 * skeleton.n_levels), 10.0)
        _, ax = plt.subplots(figsize=(width, height))
    b = skeleton.bones
    edges = LineCollection(
        np.stack([pos[b[:, 0]], pos[b[:, 1]]], axis=1) if len(b) else [],
        colors="0.55",
        linewidths=1.2,
        zorder=1,
    )
    ax.add_collection(edges)
    edgecolors = np.tile([0.2, 0.2, 0.2, 1.0], (skeleton.n_joints, 1))
    edgecolors[skeleton.root, :3] = ROOT_COLOR
    linewidths = np.full(skeleton.n_joints, 0.6)
    linewidths[skeleton.root] = 2.5
    nodes = ax.scatter(
        pos[:, 0],
        pos[:, 1],
        s=node_size,
        c=colors,
        edgecolors=edgecolors,
        linewidths=linewidths,
        zorder=2,
    )
    if text is not None:
        for j, s in enumerate(text):
            ax.annotate(
                s,
                pos[j],
                xytext=(0, -9),
                textcoords="offset points",
                ha="center",
                va="top",
                fontsize=7,
                rotation=30 if skeleton.n_joints > 12 else 0,
            )
    ax.set_yticks(-np.arange(skeleton.n_levels))
    ax.set_yticklabels([f"level {k}" for k in range(skeleton.n_levels)])
    ax.set_xticks([])
    for side in ("top", "right", "bottom"):
        ax.spines[side].set_visible(False)
    ax.set_xlim(pos[:, 0].min() - 0.8, pos[:, 0].max() + 0.8)
    ax.set_ylim(-skeleton.n_levels + 0.4, 0.6)
    if title is not None:
        ax.set_title(title)
    if new_figure:
        ax.figure.tight_layout()
    return TreeDrawing(ax=ax, positions=pos, nodes=nodes, edges=edges)
