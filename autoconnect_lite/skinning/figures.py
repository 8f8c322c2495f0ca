"""Pictures of lesson 05: scalar fields (distances, probabilities, errors) on a mesh.

Built on :mod:`autoconnect_lite.viz` (its off-screen plotter, surface and skeleton drawing,
and :class:`~autoconnect_lite.viz.View`), so they show as static images or interactive
viewers by the same rules as every other picture of the course.

Explained in lesson 05.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..skeleton import Skeleton
from ..viz import View, new_plotter, scene
from ..viz.colors import level_colors

#: Pixels of one panel.
PANEL_SIZE = (360, 420)


def field_views(
    vertices: np.ndarray,
    faces: np.ndarray,
    fields: Mapping[str, np.ndarray],
    skeleton: Skeleton | None = None,
    highlight: int | None = None,
    joints: np.ndarray | None = None,
    cmap: str = "viridis",
    clim: tuple[float, float] | None = None,
    bar: str = "",
    panel_size=PANEL_SIZE,
):
    """Side-by-side panels, one per field, each the mesh coloured by a per-vertex value.

    Parameters
    ----------
    vertices : (V, 3) array of float
        The (rest or posed) mesh vertices.
    faces : (F, 3) array of int
    fields : mapping of str to (V,) array
        Panel title -> value per vertex.
    skeleton : Skeleton, optional
        Drawn thin over every panel (its joint ``highlight`` in yellow).
    highlight : int, optional
        A joint to mark.
    joints : (J, 3) array of float, optional
        Where to draw the skeleton's joints (posed ones); its rest joints when omitted.
    cmap : str
        Matplotlib colormap name.
    clim : (lo, hi), optional
        Shared colour range (default: the range of all fields together).
    bar : str
        Title of the colour bar (shown on the last panel).
    panel_size : (width, height)

    Returns
    -------
    autoconnect_lite.viz.View
    """
    v = np.asarray(vertices, dtype=np.float64)
    items = [(str(k), np.asarray(f, dtype=np.float64)) for k, f in fields.items()]
    if not items:
        raise ValueError("field_views needs at least one field")
    for name, f in items:
        if f.shape != (len(v),):
            raise ValueError(
                f"field {name!r} must have one value per vertex ({len(v)}), got {f.shape}"
            )
    if clim is None:
        finite = np.concatenate([f[np.isfinite(f)] for _, f in items])
        clim = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0)
    plotter = new_plotter(
        shape=(1, len(items)), window_size=(panel_size[0] * len(items), panel_size[1])
    )
    if skeleton is not None:
        joints = skeleton.joints if joints is None else np.asarray(joints, dtype=np.float64)
    points = v if skeleton is None else np.concatenate([v, joints])
    for i, (name, f) in enumerate(items):
        plotter.subplot(0, i)
        surface = scene.mesh_polydata(v, np.asarray(faces))
        surface.point_data["value"] = f
        scene.add_surface(
            plotter,
            surface,
            opacity=1.0 if skeleton is None else 0.8,
            scalars="value",
            cmap=cmap,
            clim=clim,
            scalar_bar=bar if i == len(items) - 1 else None,
        )
        if skeleton is not None:
            colors = level_colors(skeleton.levels)
            if highlight is not None:
                colors[int(highlight)] = (1.0, 0.85, 0.0)
            geometry = scene.skeleton_geometry(
                skeleton, joints=joints, size=scene.extent_of(points), colors=colors
            )
            scene.add_skeleton(plotter, geometry)
        plotter.add_text(name, font_size=9, color="black")
        scene.frame_camera(plotter, points)
    return View(plotter)
