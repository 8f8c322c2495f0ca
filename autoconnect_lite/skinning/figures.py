"""Pictures of lesson 05: scalar fields (distances, probabilities, errors) on a mesh.

Built on :mod:`autoconnect_lite.viz` (its off-screen plotter, surface and skeleton drawing,
and :class:`~autoconnect_lite.viz.View`), so they show as static images or interactive
viewers by the same rules as every other picture of the course.

Explained in lesson 05.
"""

from __future__ import annotations

from collections.abc import Mapping

import ipywidgets
import numpy as np

from ..skeleton import Skeleton
from ..viz import View, new_plotter, scene
from ..viz.colors import level_colors
from ..viz.widgets import _with_still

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
    _draw_fields(plotter, v, faces, items, skeleton, highlight, joints, cmap, clim, bar)
    return View(plotter)


def _draw_fields(plotter, v, faces, items, skeleton, highlight, joints, cmap, clim, bar):
    """Draw :func:`field_views`' panels into ``plotter`` (one subplot per item)."""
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


class FieldPicker(ipywidgets.VBox):
    """Two dropdowns above one field view: which per-joint field (a kind of distance), and
    to which joint.

    Every field of a joint shares one colour scale, 0 to the 95th percentile of the
    joint's largest field, so switching fields shows where they differ.

    Parameters
    ----------
    vertices : (V, 3) array of float
    faces : (F, 3) array of int
    fields : mapping of str to (V, J) array
        Field name -> value of every vertex for every joint (e.g. the distances of
        :mod:`~autoconnect_lite.skinning.geodesic`).
    skeleton : Skeleton
        J joints, drawn over the mesh, the joint shown in yellow.
    joint : int or str, optional
        The joint shown first (default: the first below the root).
    field : str, optional
        The field shown first (default: the first).
    bar : str
        Title of the colour bar.

    Attributes
    ----------
    field : ipywidgets.Dropdown
        The field's name (the first control).
    joint : ipywidgets.Dropdown
        The joint's name.
    view : View

    Explained in lesson 05 (its distance picker).
    """

    def __init__(self, vertices, faces, fields, skeleton, joint=None, field=None, bar="distance"):
        self._v = np.asarray(vertices, dtype=np.float64)
        self._faces = np.asarray(faces)
        self._fields = {str(k): np.asarray(f, dtype=np.float64) for k, f in fields.items()}
        self._skeleton = skeleton
        self._bar = bar
        shape = (len(self._v), skeleton.n_joints)
        for name, f in self._fields.items():
            if f.shape != shape:
                raise ValueError(f"field {name!r} must have shape {shape}, got {f.shape}")
        if not self._fields:
            raise ValueError("FieldPicker needs at least one field")
        if joint is None:
            joint = skeleton.bfs_order[1] if skeleton.n_joints > 1 else skeleton.root
        names = list(skeleton.names)
        self.field = ipywidgets.Dropdown(
            options=list(self._fields),
            value=field or next(iter(self._fields)),
            description="distance",
        )
        self.joint = ipywidgets.Dropdown(
            options=names,
            value=joint if isinstance(joint, str) else names[int(joint)],
            description="joint",
        )
        items, clim, j = self._shown()
        self.view = field_views(
            self._v, self._faces, dict(items), skeleton=skeleton, highlight=j, clim=clim, bar=bar
        )
        self.field.observe(self._on_change, names="value")
        self.joint.observe(self._on_change, names="value")
        super().__init__([ipywidgets.HBox([self.field, self.joint]), self.view.widget])

    def _shown(self):
        j = list(self._skeleton.names).index(self.joint.value)
        top = max(float(np.percentile(f[:, j], 95)) for f in self._fields.values())
        title = f"{self.field.value} distance to {self.joint.value}"
        return [(title, self._fields[self.field.value][:, j])], (0.0, max(top, 1e-12)), j

    def still(self) -> bytes:
        """The field shown now, as PNG bytes (the picture a page without a kernel shows)."""
        return self.view.png()

    def _repr_mimebundle_(self, **kwargs):
        return _with_still(self, super()._repr_mimebundle_(**kwargs))

    def _on_change(self, change) -> None:
        self.view.update(self._redraw)

    def _redraw(self) -> None:
        items, clim, j = self._shown()
        plotter = self.view.plotter
        plotter.clear_actors()  # the lights stay (clear() would drop them)
        plotter.scalar_bars.clear()
        _draw_fields(
            plotter,
            self._v,
            self._faces,
            items,
            self._skeleton,
            j,
            None,
            "viridis",
            clim,
            self._bar,
        )
