"""Geometry of the 3D views: meshes, skeletons (joint spheres, bone tubes), the camera.

These functions put actors into a :class:`pyvista.Plotter`; the viewers of
:mod:`autoconnect_lite.viz.viewers` compose them. All sizes are relative to the scene's
extent, so a character looks the same in the normalized frame and in its own units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyvista as pv

from ..skeleton import Skeleton
from .colors import MESH_COLOR, ROOT_COLOR, level_colors, to_uint8

#: Joint sphere radius as a fraction of the scene's extent (the root's is 1.6 times larger).
JOINT_RADIUS = 0.014
#: Bone tube radius as a fraction of the scene's extent.
BONE_RADIUS = 0.006


def mesh_polydata(vertices: np.ndarray, faces: np.ndarray) -> pv.PolyData:
    """A pyvista surface from (V, 3) vertices and (F, 3) triangles."""
    return pv.PolyData.from_regular_faces(
        np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    )


def extent_of(*point_sets: np.ndarray) -> float:
    """Longest side of the axis-aligned box around all (N, 3) point sets (> 0)."""
    pts = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in point_sets])
    ext = float((pts.max(axis=0) - pts.min(axis=0)).max())
    return ext if ext > 0 else 1.0


@dataclass
class SkeletonGeometry:
    """The two surfaces that draw a skeleton: joint spheres and bone tubes.

    Both carry a ``"rgb"`` point array (uint8 colours), so one ``add_mesh`` call draws each.
    """

    joints: pv.PolyData
    bones: pv.PolyData


def skeleton_geometry(
    skeleton: Skeleton,
    joints: np.ndarray | None = None,
    size: float | None = None,
    colors: np.ndarray | None = None,
    root_color=ROOT_COLOR,
) -> SkeletonGeometry:
    """Spheres at the joints and tubes along the bones, coloured per joint.

    Parameters
    ----------
    skeleton : Skeleton
        The tree (parents, levels).
    joints : (J, 3) array of float, optional
        Positions to draw (e.g. posed joints); ``skeleton.joints`` when omitted.
    size : float, optional
        Scene extent the radii are relative to; the skeleton's own extent when omitted.
    colors : (J, 3) array of float in [0, 1], optional
        Colour of every joint (a bone takes its child's colour); by level when omitted.
    root_color : RGB or None
        The root's colour (it is also drawn larger); ``None`` keeps ``colors[root]``.

    Returns
    -------
    SkeletonGeometry
    """
    p = skeleton.joints if joints is None else np.asarray(joints, dtype=np.float64)
    size = extent_of(p) if size is None else float(size)
    rgb = level_colors(skeleton.levels) if colors is None else np.asarray(colors, float)
    rgb = rgb.copy()
    if root_color is not None:
        rgb[skeleton.root] = root_color
    r = JOINT_RADIUS * size
    sphere = pv.Sphere(radius=r, theta_resolution=12, phi_resolution=12)
    n_sphere = sphere.n_points
    blocks = []
    for j in range(skeleton.n_joints):
        s = sphere.scale(1.6 if j == skeleton.root else 1.0).translate(p[j])
        s.point_data["rgb"] = np.repeat(to_uint8(rgb[j])[None], n_sphere, axis=0)
        blocks.append(s)
    spheres = pv.merge(blocks) if len(blocks) > 1 else blocks[0]
    bones = skeleton.bones
    if len(bones):
        # every bone gets its own two points, both in the child's colour
        ends = p[bones].reshape(-1, 3)
        lines = np.column_stack([np.full(len(bones), 2), np.arange(2 * len(bones)).reshape(-1, 2)])
        poly = pv.PolyData(ends, lines=lines.ravel())
        poly.point_data["rgb"] = np.repeat(to_uint8(rgb[bones[:, 1]]), 2, axis=0)
        tubes = poly.tube(radius=BONE_RADIUS * size, n_sides=10)
    else:
        tubes = pv.PolyData()
    return SkeletonGeometry(spheres, tubes)


def add_skeleton(plotter: pv.Plotter, geometry: SkeletonGeometry, opacity: float = 1.0):
    """Draw a :class:`SkeletonGeometry`; returns the (joints, bones) actors (bones may be
    ``None`` for a single joint)."""
    a_joints = plotter.add_mesh(geometry.joints, scalars="rgb", rgb=True, opacity=opacity,
                                smooth_shading=True, name=None)
    a_bones = None
    if geometry.bones.n_points:
        a_bones = plotter.add_mesh(geometry.bones, scalars="rgb", rgb=True, opacity=opacity,
                                   smooth_shading=True)
    return a_joints, a_bones


def add_surface(
    plotter: pv.Plotter,
    surface: pv.PolyData,
    opacity: float = 0.35,
    scalars: str | None = None,
    cmap: str | None = None,
    clim=None,
    scalar_bar: str | None = None,
):
    """Draw a character's mesh, plain (semi-transparent skin colour) or as a scalar map."""
    kwargs = dict(opacity=opacity, smooth_shading=True)
    if scalars is None:
        return plotter.add_mesh(surface, color=MESH_COLOR, **kwargs)
    return plotter.add_mesh(
        surface,
        scalars=scalars,
        cmap=cmap,
        clim=clim,
        show_scalar_bar=scalar_bar is not None,
        scalar_bar_args={"title": scalar_bar or "", "vertical": True,
                         "position_x": 0.85, "position_y": 0.2, "height": 0.6, "width": 0.06},
        **kwargs,
    )


#: Direction from the scene's centre to the camera: in front (-y), a little to the side
#: (+x) and above (+z), z up (the canonical frame of DESIGN §1).
VIEW_DIRECTION = (0.55, -1.0, 0.35)
#: Share of the view's height (or width) that the framed points fill.
FILL = 0.88


def frame_camera(plotter: pv.Plotter, points: np.ndarray) -> None:
    """Point the active subplot's camera at ``points`` from :data:`VIEW_DIRECTION`, z up,
    close enough that their silhouette fills :data:`FILL` of the view.

    Parameters
    ----------
    plotter : pyvista.Plotter
    points : (N, 3) array of float
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    view = np.asarray(VIEW_DIRECTION, dtype=np.float64)
    view /= np.linalg.norm(view)
    right = np.cross(view, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, view)
    # silhouette in the camera's (right, up) plane, and its centre as the focal point
    u, v, w = pts @ right, pts @ up, pts @ view
    half_w = max((u.max() - u.min()) / 2, 1e-9)
    half_h = max((v.max() - v.min()) / 2, 1e-9)
    focal = right * (u.max() + u.min()) / 2 + up * (v.max() + v.min()) / 2 + view * w.mean()
    camera = plotter.camera
    tan_half = np.tan(np.deg2rad(camera.view_angle) / 2)
    aspect = float(plotter.renderer.GetTiledAspectRatio()) or 1.5
    half = max(half_h, half_w / aspect) / FILL
    # the nearest points are closer than the focal plane: back off by their depth
    distance = half / tan_half + (w.max() - w.mean())
    camera.focal_point = tuple(focal)
    camera.position = tuple(focal + view * distance)
    camera.up = tuple(up)
    plotter.renderer.ResetCameraClippingRange()
