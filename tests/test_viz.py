"""The viewers render (off-screen), react to their controls, and pick their backend from
the environment; the tree drawing places one node per joint, levels as rows."""

from __future__ import annotations

import ipywidgets
import numpy as np
import pytest
import trimesh

from autoconnect_lite import Character, Skeleton, lbs, viz
from autoconnect_lite.viz.colors import BACKGROUND, to_uint8


@pytest.fixture
def branching_character() -> Character:
    """A 'Y': a trunk of 3 joints forking into two arms of 2 joints each (7 joints), on a
    small box-union mesh; each vertex is weighted fully to its nearest joint."""
    joints = np.array(
        [
            [0.0, 0, 0.0],
            [0, 0, 0.2],
            [0, 0, 0.4],  # trunk
            [-0.15, 0, 0.55],
            [-0.3, 0, 0.7],  # left arm
            [0.15, 0, 0.55],
            [0.3, 0, 0.7],  # right arm
        ]
    )
    parents = [-1, 0, 1, 2, 3, 2, 5]
    names = ["hips", "spine", "chest", "l_arm", "l_hand", "r_arm", "r_hand"]
    skeleton = Skeleton(joints, parents, names)
    parts = [trimesh.creation.box(extents=[0.12, 0.12, 0.45]).apply_translation([0, 0, 0.2])]
    for sign in (-1, 1):
        arm = trimesh.creation.box(extents=[0.4, 0.1, 0.1])
        arm.apply_transform(trimesh.transformations.rotation_matrix(-sign * np.pi / 4, [0, 1, 0]))
        parts.append(arm.apply_translation([sign * 0.17, 0, 0.57]))
    mesh = trimesh.util.concatenate(parts).subdivide().subdivide()
    d = np.linalg.norm(mesh.vertices[:, None] - joints[None], axis=2)
    weights = np.eye(len(joints))[d.argmin(axis=1)]
    return Character(mesh, skeleton, weights, family="y")


def drawn_fraction(image: np.ndarray) -> float:
    """Share of pixels that differ from the background colour."""
    return float((image != to_uint8(BACKGROUND)).any(axis=2).mean())


# ---------------------------------------------------------------------- backend
def test_backend_follows_the_environment(monkeypatch):
    for var in ("AUTOCONNECT_VIEWER", "PYVISTA_JUPYTER_BACKEND", "PYVISTA_OFF_SCREEN"):
        monkeypatch.delenv(var, raising=False)
    assert viz.viewer_mode() == "static"  # not inside a Jupyter kernel
    monkeypatch.setenv("AUTOCONNECT_VIEWER", "interactive")
    assert viz.viewer_mode() == "interactive"
    monkeypatch.setenv("PYVISTA_OFF_SCREEN", "true")
    assert viz.viewer_mode() == "interactive"  # the explicit setting wins
    monkeypatch.setenv("AUTOCONNECT_VIEWER", "static")
    monkeypatch.setenv("PYVISTA_OFF_SCREEN", "false")
    assert viz.viewer_mode() == "static"
    monkeypatch.setenv("AUTOCONNECT_VIEWER", "auto")
    monkeypatch.setenv("PYVISTA_JUPYTER_BACKEND", "static")
    assert viz.viewer_mode() == "static"
    monkeypatch.setenv("AUTOCONNECT_VIEWER", "fancy")
    with pytest.raises(ValueError, match="AUTOCONNECT_VIEWER='fancy'"):
        viz.viewer_mode()


def test_interactive_mode_inside_a_kernel(monkeypatch):
    for var in ("AUTOCONNECT_VIEWER", "PYVISTA_JUPYTER_BACKEND", "PYVISTA_OFF_SCREEN"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr("autoconnect_lite.viz.backend._in_jupyter_kernel", lambda: True)
    assert viz.viewer_mode() == "interactive"
    monkeypatch.setenv("PYVISTA_OFF_SCREEN", "true")  # what CI sets
    assert viz.viewer_mode() == "static"


def test_static_view_displays_a_png(tube_character):
    view = viz.show_character(tube_character)
    try:
        assert view.mode == "static"
        png = view.png()
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert isinstance(view.widget, ipywidgets.Image) and view.widget.value == png
    finally:
        view.close()


# ---------------------------------------------------------------------- 3D viewers
@pytest.mark.parametrize(
    "which", ["character", "skeleton", "overlay", "side_by_side", "weights", "gallery"]
)
def test_every_viewer_draws_something(which, branching_character, tube_character):
    ch = branching_character
    sk = ch.skeleton
    pred = sk.with_joints(sk.joints + [0.03, 0.0, -0.02])
    make = {
        "character": lambda: viz.show_character(ch, joint_labels=True),
        "skeleton": lambda: viz.show_skeleton(sk),
        "overlay": lambda: viz.compare_skeletons(pred, sk, mesh=ch.mesh),
        "side_by_side": lambda: viz.compare_skeletons(pred, sk, layout="side_by_side"),
        "weights": lambda: viz.show_weights(ch, "chest"),
        "gallery": lambda: viz.gallery([ch, tube_character, ch], n_cols=2),
    }[which]
    view = make()
    try:
        image = view.image()
        assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
        w, h = view.plotter.window_size
        assert image.shape[:2] == (h, w)
        assert drawn_fraction(image) > 0.01
    finally:
        view.close()


def test_overlay_differs_from_ground_truth_alone(branching_character):
    sk = branching_character.skeleton
    far = sk.with_joints(sk.joints + [0.2, 0.0, 0.0])
    same, moved = viz.compare_skeletons(sk, sk), viz.compare_skeletons(far, sk)
    try:
        assert (same.image() != moved.image()).any(axis=2).mean() > 0.005
    finally:
        same.close()
        moved.close()


def test_viewers_reject_bad_input(tube_character):
    with pytest.raises(TypeError, match="Character"):
        viz.show_character(tube_character.skeleton)
    with pytest.raises(KeyError, match="no joint named 'tail'"):
        viz.show_weights(tube_character, "tail")
    with pytest.raises(IndexError, match="joint index 9 is out of range for 4"):
        viz.show_weights(tube_character, 9)
    sk = tube_character.skeleton
    with pytest.raises(ValueError, match="layout"):
        viz.compare_skeletons(sk, sk, layout="stacked")
    with pytest.raises(ValueError, match="at least one character"):
        viz.gallery([])
    with pytest.raises(ValueError, match="2 titles for 1 characters"):
        viz.gallery([tube_character], titles=["a", "b"])


# ---------------------------------------------------------------------- widgets
def test_weight_picker_follows_the_dropdown(branching_character):
    picker = viz.weight_picker(branching_character, "l_arm")
    try:
        assert list(picker.dropdown.options) == list(branching_character.skeleton.names)
        image_widget = picker.children[1]
        assert isinstance(image_widget, ipywidgets.Image)
        before_png, before = image_widget.value, picker.view.image()
        picker.dropdown.value = "r_hand"
        assert picker.joint == branching_character.skeleton.index("r_hand")
        shown = picker.scene.surface.point_data["weight"]
        np.testing.assert_array_equal(shown, branching_character.weights[:, picker.joint])
        assert image_widget.value != before_png  # the static image was re-rendered
        assert (picker.view.image() != before).any(axis=2).mean() > 0.005
    finally:
        picker.view.close()


def test_pose_player_frames_are_lbs_and_differ(branching_character):
    ch = branching_character
    poses = lbs.swing_animation(ch.skeleton, amplitude_deg=40, n_frames=8, seed=3)
    player = viz.pose_player(ch, poses)
    try:
        assert (player.slider.min, player.slider.max) == (0, 7)
        first = player.view.image()
        image_widget = player.children[1]
        before_png = image_widget.value
        player.slider.value = 3
        vertices, joints = player.frame(3)
        np.testing.assert_allclose(
            vertices, lbs.linear_blend_skinning(ch.vertices, ch.skeleton, ch.weights, poses[3])
        )
        np.testing.assert_allclose(np.asarray(player.surface.points), vertices)
        np.testing.assert_allclose(joints, lbs.posed_joints(ch.skeleton, poses[3]))
        assert image_widget.value != before_png
        assert (player.view.image() != first).any(axis=2).mean() > 0.005
        with pytest.raises(IndexError, match="frame 8 is out of range for 8 frames"):
            player.frame(8)
    finally:
        player.view.close()


def test_controls_carry_a_still_picture_for_pages_without_a_kernel(branching_character):
    """In static mode a control's output also holds a PNG (what the course's site shows):
    the weight map shown now, or a frame strip of the motion; an interactive one holds none."""
    import base64
    import io

    from PIL import Image

    ch = branching_character
    poses = lbs.swing_animation(ch.skeleton, amplitude_deg=40, n_frames=8, seed=3)
    player, picker = viz.pose_player(ch, poses), viz.weight_picker(ch, "l_arm")
    try:
        assert player.view.mode == picker.view.mode == "static"  # the tests' headless setting
        bundle = player._repr_mimebundle_()
        assert "application/vnd.jupyter.widget-view+json" in bundle  # JupyterLab draws this
        with Image.open(io.BytesIO(base64.b64decode(bundle["image/png"]))) as strip:
            assert strip.width > 3 * strip.height  # six panels side by side
        assert base64.b64decode(picker._repr_mimebundle_()["image/png"]) == picker.view.png()
        picker.view.mode = "interactive"
        assert "image/png" not in picker._repr_mimebundle_()
    finally:
        player.view.close()
        picker.view.close()


def test_pose_player_rejects_bad_poses(tube_character):
    with pytest.raises(ValueError, match=r"\(T, 4, 3, 3\)"):
        viz.pose_player(tube_character, np.tile(np.eye(3), (5, 3, 1, 1)))
    bad = np.tile(np.eye(3), (2, 4, 1, 1))
    bad[1, 2, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        viz.pose_player(tube_character, bad)


# ---------------------------------------------------------------------- 2D tree
def test_tree_drawing_has_one_node_per_joint(branching_character):
    import matplotlib.pyplot as plt

    sk = branching_character.skeleton
    drawing = viz.draw_tree(sk, labels="bfs")
    try:
        assert len(drawing.nodes.get_offsets()) == sk.n_joints
        assert len(drawing.edges.get_segments()) == sk.n_joints - 1
        texts = sorted(int(t.get_text()) for t in drawing.ax.texts)
        assert texts == list(range(sk.n_joints))
    finally:
        plt.close(drawing.figure)


def test_tree_layout_rows_are_levels_in_canonical_order(branching_character):
    sk = branching_character.skeleton
    pos = viz.tree_layout(sk)
    np.testing.assert_array_equal(pos[:, 1], -sk.levels)
    for j in range(sk.n_joints):
        kids = sk.children[j]
        xs = pos[list(kids), 0]
        assert np.all(np.diff(xs) > 0), "siblings left to right in canonical order"
        if kids:
            assert xs.min() <= pos[j, 0] <= xs.max()
    # a row read left to right is that level's breadth-first (token) order
    for members in sk.level_members:
        assert list(np.asarray(members)[np.argsort(pos[list(members), 0])]) == list(members)


def test_tree_layout_of_a_long_chain():
    n = 3000  # deeper than Python's recursion limit
    joints = np.arange(n)[:, None] * [0.0, 0.0, 1e-4]
    sk = Skeleton(joints, [-1] + list(range(n - 1)))
    pos = viz.tree_layout(sk)
    assert np.all(pos[:, 0] == 0) and pos[-1, 1] == -(n - 1)


def test_tree_labels_must_match_the_joints(tube_character):
    with pytest.raises(ValueError, match="got 2 labels for 4 joints"):
        viz.draw_tree(tube_character.skeleton, labels=["a", "b"])
    with pytest.raises(ValueError, match="labels must be"):
        viz.draw_tree(tube_character.skeleton, labels="colours")


def test_updates_from_another_thread_run_on_the_views_thread(tube_character):
    """ipykernel may call widget callbacks on another thread; the scene must still be
    edited and rendered on the thread (and event loop) that owns the render window."""
    import asyncio
    import threading

    seen = []

    async def scenario():
        view = viz.show_character(tube_character)  # made inside a running event loop
        try:
            owner = threading.get_ident()

            def from_a_worker():  # two changes before the loop runs: the latest wins
                view.update(lambda: seen.append("stale"))
                view.update(lambda: seen.append(threading.get_ident()))

            worker = threading.Thread(target=from_a_worker)
            worker.start()
            worker.join()
            for _ in range(100):  # let the loop run the handed-over change
                if seen:
                    break
                await asyncio.sleep(0.01)
            await asyncio.sleep(0.05)
            assert seen == [owner]
        finally:
            view.close()

    asyncio.run(scenario())
    view = viz.show_character(tube_character)  # no event loop: applied at once
    try:
        view.update(lambda: seen.append("direct"))
        assert seen[-1] == "direct"
    finally:
        view.close()


def test_viewers_never_change_the_character(branching_character):
    ch = branching_character
    vertices, joints, weights = ch.vertices.copy(), ch.skeleton.joints.copy(), ch.weights.copy()
    player = viz.pose_player(ch, lbs.swing_animation(ch.skeleton, 40, n_frames=4))
    picker = viz.weight_picker(ch)
    try:
        player.slider.value = 2
        picker.dropdown.value = "r_arm"
        np.testing.assert_array_equal(ch.vertices, vertices)
        np.testing.assert_array_equal(ch.skeleton.joints, joints)
        np.testing.assert_array_equal(ch.weights, weights)
    finally:
        player.view.close()
        picker.view.close()


def test_interactive_view_falls_back_to_an_image_when_trame_fails(tube_character, monkeypatch):
    def broken(self):
        raise ImportError("No module named 'trame_vtk'")

    monkeypatch.setattr(viz.View, "_trame_widget", broken)
    view = viz.View(viz.show_character(tube_character).plotter, mode="interactive")
    try:
        with pytest.warns(RuntimeWarning, match="No module named 'trame_vtk'.*AUTOCONNECT_VIEWER"):
            widget = view.widget
        assert isinstance(widget, ipywidgets.Image) and view.mode == "static"
        assert drawn_fraction(view.image()) > 0.01
    finally:
        view.close()


TRAME_SMOKE = r"""
import asyncio, sys, urllib.request
sys.path.insert(0, sys.argv[1])
from conftest import make_tube_character
from autoconnect_lite import viz

async def main():
    view = viz.View(viz.show_character(make_tube_character()).plotter, mode="interactive")
    widget = view.widget
    assert "<iframe" in widget.value and widget.src.startswith("http://localhost:"), widget.src
    def fetch():
        url = widget.src.replace("localhost", "127.0.0.1")
        with urllib.request.urlopen(url, timeout=20) as response:
            return response.status, response.read().decode()
    status, page = await asyncio.get_running_loop().run_in_executor(None, fetch)
    assert status == 200 and "trame" in page, (status, page[:200])
    assert "trame_vtklocal.module.wasm" not in sys.modules, "VTK.wasm must stay out"
    view.close()
    print("trame viewer served", widget.src)

asyncio.run(main())
"""


def test_trame_viewer_starts_and_serves_its_page_offline():
    """The interactive backend: a trame server in this process serves the viewer's page,
    without trying to download VTK.wasm (run in a subprocess: trame patches asyncio)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("AUTOCONNECT_VIEWER", "PYVISTA_OFF_SCREEN", "PYVISTA_JUPYTER_BACKEND")
    }
    done = subprocess.run(
        [sys.executable, "-c", TRAME_SMOKE, str(Path(__file__).parent)],
        capture_output=True,
        text=True,
        timeout=180,
        env=env,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "trame viewer served http://localhost:" in done.stdout
    assert "gitlab.kitware.com" not in done.stderr


def test_a_lone_joint_is_drawn():
    lone = Skeleton([[0.1, 0.2, 0.3]], [-1], ["root"])
    view = viz.show_skeleton(lone)
    try:
        assert 0.001 < drawn_fraction(view.image()) < 0.5
    finally:
        view.close()
    assert viz.tree_layout(lone).tolist() == [[0.0, 0.0]]


# ---------------------------------------------------------------------- the pipeline map
def test_pipeline_draws_every_stage_in_order_and_colours_the_highlighted():
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgba

    from autoconnect_lite.viz.pipeline import HIGHLIGHT_COLOR, OTHER_COLOR, STAGE_NAMES

    drawing = viz.pipeline_figure(highlight=["DPO", "reward"])
    try:
        assert list(drawing.boxes) == list(STAGE_NAMES)
        assert STAGE_NAMES[0] == "mesh" and STAGE_NAMES[-1] == "glb"
        assert drawing.highlighted == ("reward", "DPO")  # in pipeline order
        xs = [box.get_x() for box in drawing.boxes.values()]
        assert xs == sorted(xs), "the boxes follow the data, left to right"
        for name, box in drawing.boxes.items():
            want = HIGHLIGHT_COLOR if name in ("reward", "DPO") else OTHER_COLOR
            assert box.get_facecolor() == to_rgba(want), name
        dashed = {n for n, b in drawing.boxes.items() if b.get_linestyle() == "--"}
        assert dashed == {"reward", "DPO"}, "the training-only stages are dashed"
        texts = [t.get_text() for t in drawing.ax.texts]
        assert "lesson 03" in texts and "lesson 05" in texts, "each box names its lessons"
        assert "reward, DPO" in drawing.ax.get_title()
    finally:
        plt.close(drawing.figure)


def test_pipeline_one_stage_by_name_and_none_at_all():
    import matplotlib.pyplot as plt

    one = viz.pipeline_figure(highlight="skinning")
    plain = viz.pipeline_figure()
    try:
        assert one.highlighted == ("skinning",)
        assert plain.highlighted == () and plain.ax.get_title() == "the pipeline"
    finally:
        plt.close(one.figure)
        plt.close(plain.figure)


def test_pipeline_refuses_a_stage_it_does_not_have():
    with pytest.raises(ValueError, match=r"no pipeline stage \['skin'\]; the stages: mesh, "):
        viz.pipeline_figure(highlight=["skin"])


def test_frame_strip_draws_one_panel_per_frame_on_one_scale():
    import matplotlib.pyplot as plt

    from autoconnect_lite.viz import frame_strip
    from autoconnect_lite.zoo import make_character

    character = make_character("biped", 0)
    frames = lbs.swing_animation(character.skeleton, n_frames=6, seed=0)
    root = character.skeleton.joints[character.skeleton.root] + np.outer(np.arange(6), [0, -0.1, 0])
    fig = frame_strip(character, frames, [0, 2, 5], root_positions=root, title="swing")
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["frame 0", "frame 2", "frame 5"]
    assert len({ax.get_xlim() for ax in axes}) == 1 and len({ax.get_ylim() for ax in axes}) == 1
    # the root motion moves frame 5 half a unit forward (-y is forward, drawn left to right)
    first, last = (ax.collections[0].get_offsets()[:, 0].mean() for ax in (axes[0], axes[2]))
    assert last - first == pytest.approx(0.5, abs=0.1)
    with pytest.raises(ValueError, match=r"frames must lie in 0\.\.5"):
        frame_strip(character, frames, [6])
    plt.close(fig)


def test_frame_strip_poses_with_the_matrices_it_is_given(tube_character):
    import matplotlib.pyplot as plt

    from autoconnect_lite.viz import frame_strip

    def raised(skeleton, rotations):  # every M_j lifted 0.3 up: the whole character rises
        m = lbs.skinning_matrices(skeleton, rotations)
        m[:, 2, 3] += 0.3
        return m

    frames = lbs.swing_animation(tube_character.skeleton, n_frames=4, seed=0)
    plain = frame_strip(tube_character, frames, [1])
    lifted = frame_strip(tube_character, frames, [1], matrices=raised)
    (a,), (b,) = plain.axes, lifted.axes
    heights = [ax.collections[0].get_offsets()[:, 1].mean() for ax in (a, b)]
    assert heights[1] - heights[0] == pytest.approx(0.3)
    np.testing.assert_allclose(b.lines[0].get_ydata(), a.lines[0].get_ydata() + 0.3)
    plt.close(plain)
    plt.close(lifted)
