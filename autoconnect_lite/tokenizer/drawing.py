"""Pictures of token sequences: a strip of tokens coloured by their level id, and the
grammar's allowed-token masks along a sequence (matplotlib).

The level colours are those of :mod:`autoconnect_lite.viz` (``draw_tree``, the 3D
viewers), so a token and its joint share a colour.

Explained in lesson 01.
"""

from __future__ import annotations

import numpy as np

from ..viz.colors import level_colors
from .autoconnect import AutoConnectTokenizer


def draw_tokens(
    tokenizer: AutoConnectTokenizer, tokens, ax=None, per_row: int = 20, title: str | None = None
):
    """Draw a token sequence as rows of boxes, each coloured by the token's level id.

    Parameters
    ----------
    tokenizer : AutoConnectTokenizer
    tokens : sequence of int (T,)
        A valid sequence or a valid prefix of one.
    ax : matplotlib.axes.Axes, optional
        A new figure when omitted.
    per_row : int
        Boxes per row.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    names = tokenizer.token_strings(tokens)
    levels = np.asarray(tokenizer.level_ids(tokens))
    colors = level_colors(levels)
    rows = (len(names) + per_row - 1) // per_row
    if ax is None:
        _, ax = plt.subplots(figsize=(0.55 * per_row, 0.45 * rows + 0.6))
    for i, (name, color) in enumerate(zip(names, colors, strict=True)):
        r, c = divmod(i, per_row)
        special = name[0] not in "xyz"
        ax.add_patch(
            plt.Rectangle(
                (c, -r),
                0.92,
                0.8,
                facecolor=color if not special else "white",
                edgecolor=color,
                linewidth=2.0 if special else 0.5,
            )
        )
        text_color = "black" if special or color.mean() > 0.5 else "white"
        ax.text(
            c + 0.46,
            -r + 0.4,
            name,
            ha="center",
            va="center",
            fontsize=6.5,
            color=text_color,
            fontweight="bold" if special else "normal",
        )
    ax.set_xlim(-0.1, per_row)
    ax.set_ylim(-rows + 0.7, 0.9)
    ax.set_aspect("auto")
    ax.axis("off")
    if title is not None:
        ax.set_title(title)
    return ax


def allowed_table(
    tokenizer: AutoConnectTokenizer, tokens, **budget
) -> tuple[np.ndarray, list[str]]:
    """What the grammar allows before each token of a sequence, by kind.

    Parameters
    ----------
    tokenizer : AutoConnectTokenizer
    tokens : sequence of int (T,)
        A valid sequence (or prefix); fed one by one into a fresh grammar.
    **budget
        ``max_joints`` / ``max_length`` for the grammar.

    Returns
    -------
    table : (T, 6) array of bool
        Row ``i``: which kinds were allowed as token ``i`` (columns as ``kinds``).
    kinds : list of str
        ``["coordinate", "E1", "E2", "BOS", "EOS", "PAD"]``.
    """
    kinds = ["coordinate", "E1", "E2", "BOS", "EOS", "PAD"]
    ids = [0, tokenizer.E1, tokenizer.E2, tokenizer.BOS, tokenizer.EOS, tokenizer.PAD]
    grammar = tokenizer.grammar(**budget)
    rows = []
    for t in tokens:
        mask = grammar.allowed_mask()
        rows.append(mask[ids])
        grammar.feed(int(t))
    return np.asarray(rows, dtype=bool).reshape(-1, len(kinds)), kinds
