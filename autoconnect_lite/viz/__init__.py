"""3D viewers (pyvista) and widgets (ipywidgets) of the course, plus the 2D tree drawing.

Each name below is imported from its module on first use, so drawing in 2-D needs neither
pyvista nor ipywidgets.

What there is
-------------
- :func:`show_character`: mesh + skeleton (joint spheres, bone tubes, coloured by level,
  root larger and red). :func:`show_skeleton`: a skeleton alone.
- :func:`compare_skeletons`: prediction vs ground truth, ``layout="overlay"`` (orange vs
  blue) or ``"side_by_side"`` (two linked views).
- :func:`show_weights`: the weight map of one joint; :func:`weight_picker`: the same with a
  ``Dropdown`` of joint names.
- :func:`pose_player`: a frame slider (and play button) over a (T, J, 3, 3) pose sequence,
  posed with :func:`autoconnect_lite.lbs.linear_blend_skinning`.
- :func:`gallery`: a grid of characters.
- :func:`frame_strip`: an animation's frames side by side (matplotlib), for pages that
  cannot play the pose player.
- :func:`draw_tree`: the tree in 2D with matplotlib, levels as rows, canonical child order.
- :func:`draw_skeleton_flat`: bones and joints projected on a plane (matplotlib), a
  prediction over its ground truth; :func:`side_plane` picks the plane.
- :func:`pipeline_figure`: the course's map, mesh to ``.glb``, a lesson's stages highlighted.

The 3D viewers return a :class:`View` (display it as a cell's last expression; ``.image()``
gives the pixels); the two widgets return ``ipywidgets.VBox`` subclasses.

Backend (chosen from the environment, never in the notebook)
------------------------------------------------------------
``AUTOCONNECT_VIEWER=static`` forces static images (the fallback when an interactive viewer
stays blank), ``AUTOCONNECT_VIEWER=interactive`` forces trame. Otherwise
``PYVISTA_JUPYTER_BACKEND=static`` or ``PYVISTA_OFF_SCREEN=true`` (CI, nbval) give static
images, and a Jupyter kernel gets the interactive trame viewer (mode from
``PYVISTA_JUPYTER_BACKEND``: ``trame`` by default, ``server`` or ``client``). Rendering is
always off-screen (a 600x400 window); on a headless Linux machine set
``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow`` (or run under ``xvfb-run``).

When a viewer stays blank
-------------------------
- JupyterLab on another machine (JupyterHub, a container, an ssh tunnel): the viewer's
  iframe points at the kernel's ``localhost``, which the browser cannot reach. Start
  JupyterLab with ``PYVISTA_TRAME_SERVER_PROXY_PREFIX=/proxy/`` so the page goes through
  jupyter-server-proxy (installed with the course), or use static images.
- No OpenGL in the kernel (a headless server with neither EGL nor a display): every view,
  static ones included, renders in the kernel, so start JupyterLab under ``xvfb-run``.
- Anything else: ``AUTOCONNECT_VIEWER=static jupyter lab notebooks/`` shows every view as an
  image and keeps the widgets working (they re-render the image on every change).

What a browser sees (for the end-to-end test)
---------------------------------------------
Checked in JupyterLab 4 with headless Debian chromium (playwright-core), both backends:

- Static mode, plain view: the cell output is an ``<img>`` (``image/png``, 600x400 by
  default) inside ``.jp-OutputArea-output``.
- Static mode, widgets (:func:`weight_picker`, :func:`pose_player`): an ipywidgets
  ``.widget-vbox`` holding the control (``.widget-dropdown`` with a ``<select>`` of joint
  names, or ``.widget-play`` + ``.widget-slider``) above an ipywidgets ``.widget-image``
  ``<img>`` whose PNG is replaced on every change (re-rendered in the kernel).
- Interactive mode: every view is an ``<iframe class="pyvista">`` (an anywidget) whose page
  is served by a trame server that the kernel starts on a free port
  (``http://localhost:PORT/index.html?ui=P_...``, so the browser must reach the kernel's
  localhost). Mode ``trame`` starts with server-side rendering: the picture is a rendered
  image streamed into an ``<img>`` of the remote view (the iframe also holds vtk.js
  ``<canvas>`` elements, used when its menu switches to client rendering or in mode
  ``client``, which needs WebGL; vtk.js leaves out the views' text titles and its colour bars
  can differ). A screenshot of the iframe element shows the picture. The
  widgets put their control above that iframe; a change re-renders in the kernel and pushes
  the new image, within about a second.
- Kernel environment for a headless browser test: no display is needed; on Linux without
  ``DISPLAY`` the viewers render through EGL (``VTK_DEFAULT_OPENGL_WINDOW`` is set to
  ``vtkEGLRenderWindow`` unless already set). ``AUTOCONNECT_VIEWER`` picks the backend.
- Scene edits from widget callbacks go through :meth:`View.update`, which runs them on the
  thread that owns the render window (handing them over when a callback comes from another
  thread), and they edit the drawn datasets in place, so a fast slider or the play button
  never rebuilds geometry under the trame server.
"""

import importlib

#: Where each public name lives. The package imports none of them until first used, so the
#: 2-D drawings and colours (and the tokenizer's drawing, which uses them) never load pyvista,
#: VTK or ipywidgets; the 3-D viewers and widgets load them when they are called for.
_HOMES = {
    "VIEWER_ENV": "backend",
    "WINDOW_SIZE": "backend",
    "View": "backend",
    "new_plotter": "backend",
    "viewer_mode": "backend",
    "PipelineDrawing": "pipeline",
    "pipeline_figure": "pipeline",
    "draw_skeleton_flat": "flat",
    "side_plane": "flat",
    "frame_strip": "strip",
    "TreeDrawing": "tree2d",
    "draw_tree": "tree2d",
    "tree_layout": "tree2d",
    "WeightMapScene": "viewers",
    "compare_skeletons": "viewers",
    "gallery": "viewers",
    "joint_index": "viewers",
    "show_character": "viewers",
    "show_skeleton": "viewers",
    "show_weights": "viewers",
    "PosePlayer": "widgets",
    "WeightPicker": "widgets",
    "pose_player": "widgets",
    "weight_picker": "widgets",
}


def __getattr__(name: str):
    """A public name of the package, imported from its module on first use."""
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))


__all__ = [
    "VIEWER_ENV",
    "WINDOW_SIZE",
    "PipelineDrawing",
    "PosePlayer",
    "TreeDrawing",
    "View",
    "WeightMapScene",
    "WeightPicker",
    "compare_skeletons",
    "draw_skeleton_flat",
    "draw_tree",
    "frame_strip",
    "gallery",
    "joint_index",
    "new_plotter",
    "pipeline_figure",
    "pose_player",
    "show_character",
    "show_skeleton",
    "show_weights",
    "side_plane",
    "tree_layout",
    "viewer_mode",
    "weight_picker",
]
