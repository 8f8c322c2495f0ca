"""How a 3D view reaches the student: a static image or an interactive trame viewer.

The choice is read from the environment every time a view is shown, never from the
notebook, in this order:

1. ``AUTOCONNECT_VIEWER=static`` or ``AUTOCONNECT_VIEWER=interactive`` decides outright
   (``auto`` or unset falls through). ``static`` is the fallback for a viewer that stays
   blank.
2. ``PYVISTA_JUPYTER_BACKEND=static`` or ``PYVISTA_OFF_SCREEN=true`` (what CI sets) gives
   static images.
3. Outside a Jupyter kernel (plain Python, pytest) views are static images.
4. Otherwise (JupyterLab) the view is interactive, through pyvista's trame backend in the
   mode ``PYVISTA_JUPYTER_BACKEND`` names (``trame``, ``server`` or ``client``), ``trame``
   by default.
"""

from __future__ import annotations

import asyncio
import io
import os
import sys
import threading
import warnings
from collections.abc import Callable

import numpy as np
import pyvista as pv

from .colors import BACKGROUND

#: Environment variable that forces the viewer backend (``static``/``interactive``/``auto``).
VIEWER_ENV = "AUTOCONNECT_VIEWER"
#: Size in pixels (width, height) of one 3D view: small, so rendering stays cheap.
WINDOW_SIZE = (600, 400)
#: Multisamples per pixel of a view (pyvista's default is 8).
MULTI_SAMPLES = 1
#: trame modes that pyvista offers for an interactive view.
TRAME_MODES = ("trame", "server", "client")

_TRUE = ("1", "true", "yes", "on")


def viewer_mode() -> str:
    """The backend a view uses now: ``"static"`` or ``"interactive"``.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        When ``AUTOCONNECT_VIEWER`` holds anything but ``static``, ``interactive``, ``auto``.
    """
    setting = os.environ.get(VIEWER_ENV, "").strip().lower()
    if setting in ("static", "interactive"):
        return setting
    if setting not in ("", "auto"):
        raise ValueError(
            f"{VIEWER_ENV}={os.environ[VIEWER_ENV]!r} is not understood: use 'static', "
            "'interactive' or 'auto' (or leave it unset)"
        )
    if os.environ.get("PYVISTA_JUPYTER_BACKEND", "").strip().lower() == "static":
        return "static"
    if os.environ.get("PYVISTA_OFF_SCREEN", "").strip().lower() in _TRUE:
        return "static"
    return "interactive" if _in_jupyter_kernel() else "static"


def trame_mode() -> str:
    """The trame mode of an interactive view (``PYVISTA_JUPYTER_BACKEND`` if it names one)."""
    mode = os.environ.get("PYVISTA_JUPYTER_BACKEND", "").strip().lower()
    return mode if mode in TRAME_MODES else "trame"


def _in_jupyter_kernel() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:  # IPython comes with jupyterlab; be safe in a bare install
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def _default_headless_gl() -> None:
    """On Linux without a display, render through EGL (VTK would otherwise try X first and
    warn); an explicit ``VTK_DEFAULT_OPENGL_WINDOW`` is left alone."""
    if (
        sys.platform.startswith("linux")
        and "VTK_DEFAULT_OPENGL_WINDOW" not in os.environ
        and not os.environ.get("DISPLAY")
        and not os.environ.get("WAYLAND_DISPLAY")
    ):
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"


def _keep_trame_offline() -> None:
    """Keep trame-vtklocal (VTK.wasm rendering) out of the kernel's trame server.

    pyvista's trame server loads trame-vtklocal when it is installed, and that module
    downloads VTK.wasm from gitlab.kitware.com as the server starts; offline this fails and
    prints a traceback into the notebook cell. The course's viewers use vtk.js (``trame``,
    ``client``) or server rendering (``server``), never VTK.wasm, so the module is marked
    unavailable unless something imported it already.
    """
    sys.modules.setdefault("trame.widgets.vtklocal", None)


def new_plotter(shape: tuple[int, int] = (1, 1), window_size=WINDOW_SIZE) -> pv.Plotter:
    """An off-screen pyvista plotter with the course's background.

    Every view renders off-screen: static images are screenshots of it, and the trame
    backend streams or exports the same render window.

    Parameters
    ----------
    shape : (rows, cols)
        Subplot grid.
    window_size : (width, height)
        Pixels of the whole window.
    """
    _default_headless_gl()
    plotter = pv.Plotter(off_screen=True, shape=shape, window_size=list(window_size), border=False)
    plotter.set_background(BACKGROUND)
    # no multisampling: software OpenGL renders 2-3x faster, and at 600x400 it barely shows
    plotter.render_window.SetMultiSamples(MULTI_SAMPLES)
    return plotter


def png_bytes(image: np.ndarray) -> bytes:
    """Encode an (H, W, 3) uint8 image as PNG."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(buf, format="PNG", compress_level=3)
    return buf.getvalue()


class View:
    """A 3D scene (a pyvista plotter) and the way it shows in a notebook.

    Displaying a ``View`` (the last expression of a cell) shows a PNG image in static mode
    and a trame viewer in interactive mode (see :func:`viewer_mode`). Widgets that change
    the scene call :meth:`refresh`, which re-renders the image or pushes the change to the
    trame viewer.

    Parameters
    ----------
    plotter : pyvista.Plotter
        The scene; the view owns it (``close`` closes it).
    mode : {"static", "interactive"}, optional
        Fixed backend; read from the environment when omitted.

    Attributes
    ----------
    plotter : pyvista.Plotter
    mode : str
    """

    def __init__(self, plotter: pv.Plotter, mode: str | None = None):
        if mode is not None and mode not in ("static", "interactive"):
            raise ValueError(f"mode must be 'static' or 'interactive', got {mode!r}")
        self.plotter = plotter
        self.mode = viewer_mode() if mode is None else mode
        self._widget = None
        # the render window belongs to the thread (and event loop) that made it
        self._owner = threading.get_ident()
        try:
            self._loop = asyncio.get_running_loop()
        except RuntimeError:
            self._loop = None
        self._lock = threading.Lock()
        self._pending: Callable[[], None] | None = None

    def update(self, change: Callable[[], None]) -> None:
        """Apply ``change`` (a function that edits the scene) and :meth:`refresh`, on the
        thread that owns the render window.

        ipykernel runs widget callbacks on its main thread, the one that made the view, and
        then the change is applied at once. A callback from any other thread (a background
        task, a timer) must not touch the OpenGL context or the trame server, so its work is
        handed to the owner's event loop instead. Changes that
        arrive while one is waiting replace it (a dragged slider shows its latest frame
        rather than every frame it passed).
        """
        if threading.get_ident() == self._owner or self._loop is None or self._loop.is_closed():
            change()
            self.refresh()
            return
        with self._lock:
            scheduled = self._pending is not None
            self._pending = change
        if not scheduled:
            self._loop.call_soon_threadsafe(self._apply_pending)

    def _apply_pending(self) -> None:
        with self._lock:
            change, self._pending = self._pending, None
        if change is not None:
            change()
            self.refresh()

    def image(self) -> np.ndarray:
        """Render the scene now and return it as an (H, W, 3) uint8 image."""
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(return_img=True))[..., :3].copy()

    def png(self) -> bytes:
        """The rendered scene as PNG bytes."""
        return png_bytes(self.image())

    @property
    def widget(self):
        """The ipywidget that shows this view, made on first use.

        Static mode: an ``ipywidgets.Image`` holding the PNG. Interactive mode: the trame
        viewer widget (an ``<iframe>`` served by a trame server in the kernel); when that
        cannot start, a ``RuntimeWarning`` says why and the view falls back to the image.
        """
        if self._widget is None and self.mode == "interactive":
            try:
                self._widget = self._trame_widget()
            except Exception as exc:  # noqa: BLE001 (a broken trame must not hide the picture)
                warnings.warn(
                    f"the interactive viewer could not start ({type(exc).__name__}: {exc}); "
                    f"showing a static image instead (set {VIEWER_ENV}=static to skip trame)",
                    RuntimeWarning,
                    stacklevel=2,
                )
                self.mode = "static"
        if self._widget is None:
            import ipywidgets

            w, _ = self.plotter.window_size
            self._widget = ipywidgets.Image(value=self.png(), format="png", width=w)
        return self._widget

    def _trame_widget(self):
        _keep_trame_offline()
        from trame_pyvista.jupyter import show_trame

        self.plotter.render()
        return show_trame(self.plotter, mode=trame_mode(), collapse_menu=True)

    def refresh(self) -> None:
        """Show the scene's current state (after actors or data changed)."""
        if self._widget is None:
            self.plotter.render()
        elif self.mode == "static":
            self._widget.value = self.png()
        else:
            self.plotter.render()
            self._widget.viewer.update()

    def close(self) -> None:
        """Release the render window."""
        self.plotter.close()

    def _ipython_display_(self):
        from IPython.display import Image, display

        if self.mode == "static" and self._widget is None:
            display(Image(data=self.png(), format="png"))
        else:
            display(self.widget)

    def __repr__(self) -> str:
        return f"View(mode={self.mode!r}, window_size={tuple(self.plotter.window_size)})"
