"""Viewers with controls: a joint picker over weight maps, a player over a pose sequence.

Both are ``ipywidgets.VBox`` es (a control above a view). They work in both backends: in
static mode a change re-renders a PNG into an ``ipywidgets.Image``; in interactive mode it
updates the trame viewer. Changing the control's value from Python (``picker.dropdown.value
= "spine"``, ``player.slider.value = 5``) does the same as a click.

In static mode each also carries a still picture beside its widget in the output (an
``image/png`` that JupyterLab, which draws the widget, never shows): the weight map shown,
or a frame strip of the motion (:func:`~.strip.frame_strip`). A page rendered without a
kernel (the course's site, ``make book``) shows that picture in place of the control.

Explained in lesson 00.
"""

from __future__ import annotations

import base64
import io

import ipywidgets
import matplotlib.pyplot as plt
import numpy as np

from ..character import Character
from ..lbs import MatricesFunction, linear_blend_skinning, posed_joints, skinning_matrices
from . import scene
from .backend import WINDOW_SIZE, View, new_plotter
from .strip import frame_strip
from .viewers import WeightMapScene, _check_character, draw_character


def _with_still(control, bundle: dict) -> dict:
    """A control's output with its still picture added (static mode only: an interactive
    view's picture is rendered in the kernel only when asked)."""
    if control.view.mode == "static":
        bundle = {**bundle, "image/png": base64.b64encode(control.still()).decode("ascii")}
    return bundle


class WeightPicker(ipywidgets.VBox):
    """A ``Dropdown`` of joint names above the weight map of the joint chosen.

    Parameters
    ----------
    character : Character
    joint : int or str, optional
        Joint shown first; the first joint below the root (the root when alone) by default.
    window_size : (width, height)

    Attributes
    ----------
    dropdown : ipywidgets.Dropdown
        Its options are the joint names; its value the joint shown.
    scene : WeightMapScene
    view : View
    """

    def __init__(self, character: Character, joint=None, window_size=WINDOW_SIZE):
        character = _check_character(character)
        sk = character.skeleton
        if joint is None:
            joint = sk.bfs_order[1] if sk.n_joints > 1 else sk.root
        self.scene = WeightMapScene(character, joint, window_size=window_size)
        self.view: View = self.scene.view
        self.dropdown = ipywidgets.Dropdown(
            options=list(sk.names), value=sk.names[self.scene.joint], description="joint"
        )
        self.dropdown.observe(self._on_change, names="value")
        super().__init__([self.dropdown, self.view.widget])

    def _on_change(self, change) -> None:
        self.scene.set_joint(change["new"])

    @property
    def joint(self) -> int:
        """Index of the joint shown."""
        return self.scene.joint

    def still(self) -> bytes:
        """The weight map shown now, as PNG bytes."""
        return self.view.png()

    def _repr_mimebundle_(self, **kwargs):
        return _with_still(self, super()._repr_mimebundle_(**kwargs))


def weight_picker(character: Character, joint=None, window_size=WINDOW_SIZE) -> WeightPicker:
    """A joint picker (``Dropdown`` of joint names) over the character's weight maps.

    See :class:`WeightPicker`.
    """
    return WeightPicker(character, joint, window_size)


class PosePlayer(ipywidgets.VBox):
    """A frame slider (and a play button) over a character posed by linear blend skinning.

    Frame ``t`` shows ``linear_blend_skinning(vertices, skeleton, weights, poses[t],
    matrices)`` and the posed skeleton. Posed vertices are computed when a frame is first
    shown and kept.

    Parameters
    ----------
    character : Character
    poses : (T, J, 3, 3) array of float
        Local joint rotations of every frame (e.g. ``lbs.swing_animation`` or
        ``lbs.animation``).
    interval_ms : int
        Time between frames when playing.
    window_size : (width, height)
    matrices : callable
        ``matrices(skeleton, rotations) -> (J, 4, 4)``, the skinning matrices that pose
        every frame (and its still picture); :func:`~autoconnect_lite.lbs.skinning_matrices`
        by default (lesson 00 passes the student's).

    Attributes
    ----------
    slider : ipywidgets.IntSlider
        The frame shown.
    play : ipywidgets.Play
        Steps the slider.
    view : View
    matrices : callable
        The function that poses the frames.
    """

    def __init__(
        self,
        character: Character,
        poses,
        interval_ms: int = 150,
        window_size=WINDOW_SIZE,
        matrices: MatricesFunction = skinning_matrices,
    ):
        self.character = _check_character(character)
        self.matrices = matrices
        sk = character.skeleton
        poses = np.asarray(poses, dtype=np.float64)
        if poses.ndim != 4 or poses.shape[1:] != (sk.n_joints, 3, 3) or len(poses) == 0:
            raise ValueError(
                f"poses must have shape (T, J, 3, 3) = (T, {sk.n_joints}, 3, 3) with T >= 1, "
                f"got {poses.shape}"
            )
        if not np.isfinite(poses).all():
            raise ValueError("poses contain NaN or inf")
        self.poses = poses
        self._cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        plotter = new_plotter(window_size=window_size)
        self.surface, self.geometry = draw_character(plotter, character, mesh_opacity=0.6)
        self._size = scene.extent_of(character.vertices, sk.joints)
        # frame the camera on every frame's joints, so the character stays in view
        some = poses[:: max(1, len(poses) // 8)]
        reach = np.concatenate([posed_joints(sk, p, matrices) for p in some])
        scene.frame_camera(plotter, np.concatenate([character.vertices, sk.joints, reach]))
        self._title = plotter.add_text("", font_size=10, color="black")
        self.view = View(plotter)
        self.slider = ipywidgets.IntSlider(
            value=0, min=0, max=len(poses) - 1, description="frame", continuous_update=True
        )
        self.play = ipywidgets.Play(
            value=0, min=0, max=len(poses) - 1, interval=interval_ms, description="play"
        )
        ipywidgets.jslink((self.play, "value"), (self.slider, "value"))
        self.slider.observe(self._on_change, names="value")
        self._show(0)
        super().__init__([ipywidgets.HBox([self.play, self.slider]), self.view.widget])

    def frame(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """Posed (V, 3) vertices and (J, 3) joints of frame ``t``."""
        t = int(t)
        if not 0 <= t < len(self.poses):
            raise IndexError(f"frame {t} is out of range for {len(self.poses)} frames")
        if t not in self._cache:
            ch = self.character
            pose = self.poses[t]
            self._cache[t] = (
                linear_blend_skinning(ch.vertices, ch.skeleton, ch.weights, pose, self.matrices),
                posed_joints(ch.skeleton, pose, self.matrices),
            )
        return self._cache[t]

    def still(self, n_frames: int = 6) -> bytes:
        """A frame strip of the motion (``n_frames`` frames spread over it), as PNG bytes."""
        frames = np.unique(np.linspace(0, len(self.poses) - 1, n_frames).round().astype(int))
        fig = frame_strip(self.character, self.poses, frames, matrices=self.matrices)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100)
        plt.close(fig)
        return buf.getvalue()

    def _repr_mimebundle_(self, **kwargs):
        return _with_still(self, super()._repr_mimebundle_(**kwargs))

    def _show(self, t: int) -> None:
        vertices, joints = self.frame(t)
        self._title.SetText(2, f"frame {t} of {len(self.poses)}")  # 2 = upper-left corner
        scene.move_surface(self.surface, vertices)
        scene.update_skeleton(
            self.geometry,
            scene.skeleton_geometry(self.character.skeleton, joints=joints, size=self._size),
        )

    def _on_change(self, change) -> None:
        t = int(change["new"])
        self.frame(t)  # pose (and raise on a bad frame) here, draw on the view's thread
        self.view.update(lambda: self._show(t))


def pose_player(
    character: Character,
    poses,
    interval_ms: int = 150,
    window_size=WINDOW_SIZE,
    matrices: MatricesFunction = skinning_matrices,
) -> PosePlayer:
    """A pose/animation player: a slider over the frames of a (T, J, 3, 3) pose sequence,
    posed with the skinning matrices of ``matrices`` (the library's by default).

    See :class:`PosePlayer`.
    """
    return PosePlayer(character, poses, interval_ms, window_size, matrices)
