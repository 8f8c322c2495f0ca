"""The course's map: Auto-Connect's pipeline from a mesh to a rigged ``.glb`` file, one box
per stage, the stages a lesson builds highlighted (matplotlib).

Every lesson shows it near its top (``viz.pipeline_figure(highlight=...)``), so a student
always sees where the lesson's piece sits. The stages, in the order data flows:

mesh → points → encoder → tokens → tree → reward → DPO → skinning → glb

``reward`` and ``DPO`` are used only while training (drawn dashed): at inference the tree
goes straight to skinning.

Explained in lesson 00; shown at the top of every lesson.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .colors import GT_COLOR, PRED_COLOR


@dataclass(frozen=True)
class Stage:
    """One box of the pipeline.

    Attributes
    ----------
    name : str
        What ``highlight`` calls it.
    label : str
        The text in the box.
    lessons : tuple of str
        The lessons that build or explain it (``"00"`` ... ``"07"``).
    training_only : bool
        Used only while training (drawn dashed).
    """

    name: str
    label: str
    lessons: tuple[str, ...]
    training_only: bool = False


#: The stages, in the order data flows through them.
STAGES: tuple[Stage, ...] = (
    Stage("mesh", "mesh\n(V, F)", ("00", "06")),
    Stage("points", "surface points\n+ normals", ("02",)),
    Stage("encoder", "shape\nencoder", ("02",)),
    Stage("tokens", "tokens\n<E1> <E2>", ("01", "02")),
    Stage("tree", "skeleton\ntree", ("00", "01")),
    Stage("reward", "topology\nreward", ("03",), training_only=True),
    Stage("DPO", "reward-guided\nDPO", ("04",), training_only=True),
    Stage("skinning", "skin weights\n(V, J)", ("05",)),
    Stage("glb", ".glb\nfile", ("00", "06")),
)

#: Stage names, in order.
STAGE_NAMES: tuple[str, ...] = tuple(s.name for s in STAGES)

#: Box colours: highlighted, and the rest.
HIGHLIGHT_COLOR = PRED_COLOR
OTHER_COLOR = (0.90, 0.90, 0.90)


@dataclass
class PipelineDrawing:
    """What :func:`pipeline_figure` drew.

    Attributes
    ----------
    ax : matplotlib.axes.Axes
    boxes : dict of str to matplotlib.patches.FancyBboxPatch
        One box per stage name, in :data:`STAGE_NAMES` order.
    highlighted : tuple of str
        The highlighted stage names, in pipeline order.
    """

    ax: object
    boxes: dict
    highlighted: tuple[str, ...]

    @property
    def figure(self):
        return self.ax.figure


def _highlight_names(highlight) -> tuple[str, ...]:
    names = (highlight,) if isinstance(highlight, str) else tuple(highlight or ())
    unknown = [n for n in names if n not in STAGE_NAMES]
    if unknown:
        raise ValueError(f"no pipeline stage {unknown}; the stages: {', '.join(STAGE_NAMES)}")
    return tuple(n for n in STAGE_NAMES if n in names)


def pipeline_figure(
    highlight: str | Iterable[str] = (), ax=None, title: str | None = None
) -> PipelineDrawing:
    """Draw the pipeline, mesh to ``.glb``, with some stages highlighted.

    Each box names its stage and, below it, the lessons that build it; arrows follow the
    data. The two training-only stages (``reward``, ``DPO``) are dashed, and an arrow from
    ``DPO`` back to ``tokens`` marks that DPO fine-tunes the model that writes them.

    Parameters
    ----------
    highlight : str or iterable of str
        Stage names of :data:`STAGE_NAMES` to colour (a lesson's own part); none by default.
    ax : matplotlib.axes.Axes, optional
        Drawn into a new figure when omitted.
    title : str, optional
        Default: the highlighted stages, or "the pipeline".

    Returns
    -------
    PipelineDrawing

    Raises
    ------
    ValueError
        For a name that is not a stage, naming the stages.
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    names = _highlight_names(highlight)
    if ax is None:
        _, ax = plt.subplots(figsize=(13.5, 2.4))
    width, height, step = 1.15, 0.8, 1.45
    boxes = {}
    for i, stage in enumerate(STAGES):
        x = i * step
        box = FancyBboxPatch(
            (x, 0),
            width,
            height,
            boxstyle="round,pad=0.04,rounding_size=0.12",
            facecolor=HIGHLIGHT_COLOR if stage.name in names else OTHER_COLOR,
            edgecolor="0.25",
            linewidth=1.6 if stage.name in names else 0.8,
            linestyle="--" if stage.training_only else "-",
        )
        ax.add_patch(box)
        boxes[stage.name] = box
        ax.text(
            x + width / 2,
            height / 2,
            stage.label,
            ha="center",
            va="center",
            fontsize=8.5,
            fontweight="bold" if stage.name in names else "normal",
        )
        ax.text(
            x + width / 2,
            -0.18,
            "lesson " + ", ".join(stage.lessons),
            ha="center",
            va="top",
            fontsize=7,
            color="0.35",
        )
        if i:
            ax.add_patch(
                FancyArrowPatch(
                    ((i - 1) * step + width + 0.03, height / 2),
                    (x - 0.03, height / 2),
                    arrowstyle="-|>",
                    mutation_scale=10,
                    color="0.3",
                )
            )
    tokens, dpo = STAGE_NAMES.index("tokens"), STAGE_NAMES.index("DPO")
    ax.add_patch(
        FancyArrowPatch(
            (dpo * step + width / 2, height + 0.05),
            (tokens * step + width / 2, height + 0.05),
            connectionstyle="arc3,rad=0.25",
            arrowstyle="-|>",
            mutation_scale=10,
            color=GT_COLOR,
            linestyle="--",
        )
    )
    ax.text(
        (tokens + dpo) / 2 * step + width / 2,
        height + 0.62,
        "fine-tunes the model that writes the tokens (training only, dashed)",
        ha="center",
        va="bottom",
        fontsize=7.5,
        color=GT_COLOR,
    )
    ax.set_xlim(-0.15, (len(STAGES) - 1) * step + width + 0.15)
    ax.set_ylim(-0.5, height + 1.0)
    ax.set_axis_off()
    if title is None:
        title = "the pipeline" + (f": {', '.join(names)}" if names else "")
    ax.set_title(title, fontsize=10)
    return PipelineDrawing(ax=ax, boxes=boxes, highlighted=names)


__all__ = ["STAGES", "STAGE_NAMES", "PipelineDrawing", "Stage", "pipeline_figure"]
