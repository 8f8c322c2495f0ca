"""The 3D viewers of the course: a character, two skeletons compared, a weight map, a
gallery. Each returns a :class:`~autoconnect_lite.viz.backend.View`; display it (last
expression of a cell) to see it, static or interactive as the environment says.

Explained in lesson 00.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..character import Character
from ..skeleton import Skeleton
from . import scene
from .backend import WINDOW_SIZE, View, new_plotter
from .colors import GT_COLOR, PICKED_COLOR, PRED_COLOR, ROOT_COLOR, WEIGHT_CMAP, level_colors

#: Size in pixels of one cell of a gallery.
GALLERY_CELL = (300, 260)


def _check_character(character) -> Character:
    if not isinstance(character, Character):
        raise TypeError(f"expected an autoconnect_lite.Character, got {type(character).__name__}")
    return character


def _check_skeleton(skeleton, what: str = "skeleton") -> Skeleton:
    if not isinstance(skeleton, Skeleton):
        raise TypeError(
            f"{what} must be an autoconnect_lite.Skeleton, got {type(skeleton).__name__}"
        )
    return skeleton


def joint_index(skeleton: Skeleton, joint: int | str) -> int:
    """Index of ``joint`` given by index or by name, checked against the skeleton.

    Raises
    ------
    KeyError
        For an unknown name.
    IndexError
        For an index outside ``0..J-1``.
    """
    if isinstance(joint, str):
        return skeleton.index(joint)
    j = int(joint)
    if not 0 <= j < skeleton.n_joints:
        raise IndexError(f"joint index {j} is out of range for {skeleton.n_joints} joints")
    return j


def draw_character(
    plotter,
    character: Character,
    mesh_opacity: float = 0.35,
    show_skeleton: bool = True,
    joint_labels: bool = False,
):
    """Add a character (mesh and skeleton) to the active subplot of ``plotter``.

    Returns
    -------
    (surface, geometry)
        The mesh's ``pyvista.PolyData`` and the :class:`~.scene.SkeletonMeshes` as drawn
        (``None`` when ``show_skeleton`` is false), so callers can update them in place
        (:func:`~.scene.move_surface`, :func:`~.scene.update_skeleton`).
    """
    surface = scene.mesh_polydata(character.vertices, character.mesh.faces)
    size = scene.extent_of(character.vertices, character.skeleton.joints)
    surface = scene.add_surface(plotter, surface, opacity=mesh_opacity)
    geometry = None
    if show_skeleton:
        geometry = scene.add_skeleton(
            plotter, scene.skeleton_geometry(character.skeleton, size=size)
        )
        if joint_labels:
            plotter.add_point_labels(
                character.skeleton.joints,
                list(character.skeleton.names),
                font_size=9,
                point_size=1,
                shape_opacity=0.4,
                always_visible=True,
            )
    scene.frame_camera(plotter, np.concatenate([character.vertices, character.skeleton.joints]))
    return surface, geometry


def show_character(
    character: Character,
    mesh_opacity: float = 0.35,
    joint_labels: bool = False,
    title: str | None = None,
    window_size=WINDOW_SIZE,
) -> View:
    """A rigged character: its mesh (semi-transparent) and its skeleton, joints as spheres
    and bones as tubes coloured by level (viridis, level 0 dark), the root larger and red.

    Parameters
    ----------
    character : Character
    mesh_opacity : float
        Opacity of the mesh in [0, 1]; 0 hides it.
    joint_labels : bool
        Write every joint's name beside it.
    title : str, optional
        Text in the upper-left corner; the character's summary when omitted.
    window_size : (width, height)

    Returns
    -------
    View
    """
    character = _check_character(character)
    plotter = new_plotter(window_size=window_size)
    draw_character(plotter, character, mesh_opacity=mesh_opacity, joint_labels=joint_labels)
    sk = character.skeleton
    fam = f"{character.family}: " if character.family else ""
    plotter.add_text(
        title
        if title is not None
        else f"{fam}{character.n_vertices} vertices, {sk.n_joints} joints, {sk.n_levels} levels",
        font_size=10,
        color="black",
    )
    return View(plotter)


def show_skeleton(skeleton: Skeleton, title: str | None = None, window_size=WINDOW_SIZE) -> View:
    """A skeleton alone: joints as spheres, bones as tubes, coloured by level, root red."""
    skeleton = _check_skeleton(skeleton)
    plotter = new_plotter(window_size=window_size)
    scene.add_skeleton(plotter, scene.skeleton_geometry(skeleton))
    scene.frame_camera(plotter, skeleton.joints)
    plotter.add_text(
        title if title is not None else f"{skeleton.n_joints} joints, {skeleton.n_levels} levels",
        font_size=10,
        color="black",
    )
    return View(plotter)


def compare_skeletons(
    pred: Skeleton,
    gt: Skeleton,
    layout: str = "overlay",
    mesh=None,
    labels: Sequence[str] = ("prediction", "ground truth"),
    window_size=None,
) -> View:
    """Prediction against ground truth, overlaid in one view or side by side.

    Parameters
    ----------
    pred, gt : Skeleton
        Both in the same frame.
    layout : {"overlay", "side_by_side"}
        ``overlay``: one view, the prediction orange and the ground truth blue (roots
        drawn larger). ``side_by_side``: two linked views, each coloured by level.
    mesh : trimesh.Trimesh, optional
        Drawn faintly behind the skeletons.
    labels : (str, str)
        Names of the two skeletons in the legend or the view titles.
    window_size : (width, height), optional
        ``(600, 400)`` overlaid, ``(900, 400)`` side by side by default.

    Returns
    -------
    View
    """
    pred = _check_skeleton(pred, "pred")
    gt = _check_skeleton(gt, "gt")
    if layout not in ("overlay", "side_by_side"):
        raise ValueError(f"layout must be 'overlay' or 'side_by_side', got {layout!r}")
    if len(labels) != 2:
        raise ValueError(f"labels must name the two skeletons, got {labels!r}")
    pts = [pred.joints, gt.joints] + ([np.asarray(mesh.vertices)] if mesh is not None else [])
    size = scene.extent_of(*pts)
    allpts = np.concatenate(pts)
    surface = None if mesh is None else scene.mesh_polydata(mesh.vertices, mesh.faces)
    if layout == "overlay":
        plotter = new_plotter(window_size=window_size or WINDOW_SIZE)
        if surface is not None:
            scene.add_surface(plotter, surface, opacity=0.15)
        for sk, color in ((gt, GT_COLOR), (pred, PRED_COLOR)):
            colors = np.tile(color, (sk.n_joints, 1))
            scene.add_skeleton(
                plotter, scene.skeleton_geometry(sk, size=size, colors=colors, root_color=None)
            )
        height = plotter.window_size[1]
        for row, (label, color) in enumerate(((labels[0], PRED_COLOR), (labels[1], GT_COLOR))):
            plotter.add_text(label, position=(8, height - 24 - 20 * row), font_size=10, color=color)
        scene.frame_camera(plotter, allpts)
    else:
        plotter = new_plotter(shape=(1, 2), window_size=window_size or (900, 400))
        for col, (sk, label) in enumerate(zip((pred, gt), labels, strict=True)):
            plotter.subplot(0, col)
            if surface is not None:
                scene.add_surface(plotter, surface.copy(), opacity=0.15)
            scene.add_skeleton(plotter, scene.skeleton_geometry(sk, size=size))
            plotter.add_text(
                f"{label}: {sk.n_joints} joints, {sk.n_levels} levels", font_size=9, color="black"
            )
            scene.frame_camera(plotter, allpts)
        plotter.link_views()
    return View(plotter)


def show_weights(
    character: Character,
    joint: int | str,
    mesh_opacity: float = 0.85,
    window_size=WINDOW_SIZE,
) -> View:
    """The weight map of one joint: the mesh coloured by ``W[:, j]`` (white 0 to dark red 1),
    the skeleton drawn thin with the joint picked in yellow.

    Parameters
    ----------
    character : Character
    joint : int or str
        Joint index or name.
    mesh_opacity : float
    window_size : (width, height)

    Returns
    -------
    View
    """
    return WeightMapScene(character, joint, mesh_opacity, window_size).view


class WeightMapScene:
    """A weight-map view that can switch joints in place (used by the joint picker).

    Parameters
    ----------
    character : Character
    joint : int or str
        The joint shown first.
    mesh_opacity : float
    window_size : (width, height)

    Attributes
    ----------
    view : View
    joint : int
        The joint shown now.
    """

    def __init__(
        self, character: Character, joint, mesh_opacity: float = 0.85, window_size=WINDOW_SIZE
    ):
        self.character = _check_character(character)
        sk = character.skeleton
        self.joint = joint_index(sk, joint)
        self._size = scene.extent_of(character.vertices, sk.joints)
        plotter = new_plotter(window_size=window_size)
        surface = scene.mesh_polydata(character.vertices, character.mesh.faces)
        surface.point_data["weight"] = character.weights[:, self.joint]
        self.surface = scene.add_surface(
            plotter,
            surface,
            opacity=mesh_opacity,
            scalars="weight",
            cmap=WEIGHT_CMAP,
            clim=(0.0, 1.0),
            scalar_bar="weight",
        )
        self.geometry = scene.add_skeleton(plotter, self._skeleton())
        self._title = plotter.add_text(self._title_text(), font_size=10, color="black")
        scene.frame_camera(plotter, np.concatenate([character.vertices, sk.joints]))
        self.view = View(plotter)

    def _skeleton(self) -> scene.SkeletonMeshes:
        sk = self.character.skeleton
        colors = level_colors(sk.levels)
        colors[self.joint] = PICKED_COLOR
        return scene.skeleton_geometry(
            sk,
            size=self._size,
            colors=colors,
            root_color=None if self.joint == sk.root else ROOT_COLOR,
        )

    def _title_text(self) -> str:
        sk = self.character.skeleton
        w = self.character.weights[:, self.joint]
        return (
            f"weights of {sk.names[self.joint]!r} (joint {self.joint}, level "
            f"{sk.levels[self.joint]}): {(w >= 0.05).sum()} vertices >= 0.05"
        )

    def set_joint(self, joint: int | str) -> None:
        """Show the weight map of another joint (by index or name) and refresh the view."""
        j = joint_index(self.character.skeleton, joint)
        self.view.update(lambda: self._apply(j))

    def _apply(self, joint: int) -> None:
        self.joint = joint
        self.surface.point_data["weight"][:] = self.character.weights[:, joint]
        self.surface.Modified()
        scene.update_skeleton(self.geometry, self._skeleton())
        self._title.SetText(2, self._title_text())  # 2 = upper-left corner


def gallery(
    characters: Sequence[Character],
    titles: Sequence[str] | None = None,
    n_cols: int = 4,
    cell_size=GALLERY_CELL,
) -> View:
    """A grid of characters, one per cell, each with its mesh and skeleton.

    Parameters
    ----------
    characters : sequence of Character
        At least one.
    titles : sequence of str, optional
        One per character; family and joint count when omitted.
    n_cols : int
        Cells per row.
    cell_size : (width, height)
        Pixels of one cell.

    Returns
    -------
    View
    """
    characters = [_check_character(c) for c in characters]
    if not characters:
        raise ValueError("a gallery needs at least one character")
    if titles is not None and len(titles) != len(characters):
        raise ValueError(f"got {len(titles)} titles for {len(characters)} characters")
    if n_cols < 1:
        raise ValueError(f"n_cols must be at least 1, got {n_cols}")
    n_cols = min(n_cols, len(characters))
    n_rows = -(-len(characters) // n_cols)
    plotter = new_plotter(
        shape=(n_rows, n_cols), window_size=(cell_size[0] * n_cols, cell_size[1] * n_rows)
    )
    for i, ch in enumerate(characters):
        plotter.subplot(i // n_cols, i % n_cols)
        draw_character(plotter, ch, mesh_opacity=0.4)
        text = (
            titles[i]
            if titles is not None
            else (f"{ch.family or 'character'}  J={ch.skeleton.n_joints}")
        )
        plotter.add_text(text, font_size=8, color="black")
    return View(plotter)
