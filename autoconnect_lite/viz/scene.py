"""Geometry of the 3D views: meshes, skeletons (joint spheres, bone tubes), the camera.

These functions put actors into a :class:`pyvista.Plotter`; the viewers of
:mod:`autoconnect_lite.viz.viewers` compose them. All sizes are relative to the scene's
extent, so a character looks the same in the normalized frame and in its own units.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pyvista as pv

from ..skeleton import Skeleton
from .colors import MESH_COLOR, ROOT_COLOR, level_colors, to_uint8

#: Joint sphere radius as a fraction of the scene's extent (the root's is 1.6 times larger).
JOINT_RADIUS = 0.014
#: Bone tube radius as a fraction of the scene's extent.
BONE_RADIUS = 0.006


def mesh_polydata(vertices: np.ndarray, faces: np.ndarray) -> pv.PolyData:
    """A pyvista surface from (V, 3) vertices and (F, 3) triangles, with point normals.

    The vertices are copied, so moving the surface never changes the caller's array.
    """
    surface = pv.PolyData.from_regular_faces(
        np.array(vertices, dtype=np.float64), np.array(faces, dtype=np.int64)
    )
    surface.point_data["Normals"] = vertex_normals(surface)
    return surface


def vertex_normals(surface: pv.PolyData) -> np.ndarray:
    """(V, 3) area-weighted unit vertex normals of a triangle surface (for smooth shading)."""
    pts = np.asarray(surface.points, dtype=np.float64)
    tri = np.asarray(surface.regular_faces)
    face_n = np.cross(pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]])
    normals = np.zeros_like(pts)
    for k in range(3):
        np.add.at(normals, tri[:, k], face_n)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def move_surface(surface: pv.PolyData, vertices: np.ndarray) -> None:
    """Move a drawn surface's points in place (same topology) and update its normals."""
    surface.points[:] = np.asarray(vertices, dtype=np.float64)
    surface.point_data["Normals"][:] = vertex_normals(surface)
    surface.Modified()


def extent_of(*point_sets: np.ndarray) -> float:
    """Longest side of the axis-aligned box around all (N, 3) point sets (> 0)."""
    pts = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in point_sets])
    ext = float((pts.max(axis=0) - pts.min(axis=0)).max())
    return ext if ext > 0 else 1.0


@dataclass
class SkeletonMeshes:
    """The two surfaces that draw a skeleton: joint spheres and bone tubes.

    Both carry ``"rgb"`` (uint8 colours) and ``"Normals"`` point arrays, so one
    ``add_mesh`` call draws each. The topology depends only on the tree, so a new pose or
    new colours can be copied into drawn geometry with :func:`update_skeleton`.
    """

    joints: pv.PolyData
    bones: pv.PolyData


#: Resolution of a joint sphere (points around, points from pole to pole).
SPHERE_RESOLUTION = 12
#: Sides of a bone tube.
TUBE_SIDES = 10


@lru_cache(maxsize=1)
def _unit_sphere() -> tuple[np.ndarray, np.ndarray]:
    sphere = pv.Sphere(
        radius=1.0, theta_resolution=SPHERE_RESOLUTION, phi_resolution=SPHERE_RESOLUTION
    )
    pts = np.asarray(sphere.points, dtype=np.float64)
    return pts / np.linalg.norm(pts, axis=1, keepdims=True), np.asarray(sphere.regular_faces)


def _spheres(centers: np.ndarray, radii: np.ndarray, rgb: np.ndarray) -> pv.PolyData:
    unit, tri = _unit_sphere()
    n = len(unit)
    pts = (unit[None] * radii[:, None, None] + centers[:, None, :]).reshape(-1, 3)
    faces = (tri[None] + n * np.arange(len(centers))[:, None, None]).reshape(-1, 3)
    out = pv.PolyData.from_regular_faces(pts, faces)
    out.point_data["Normals"] = np.tile(unit, (len(centers), 1))
    out.point_data["rgb"] = np.repeat(to_uint8(rgb), n, axis=0)
    return out


def _tubes(starts: np.ndarray, ends: np.ndarray, radius: float, rgb: np.ndarray) -> pv.PolyData:
    """Open cylinders from ``starts`` (B, 3) to ``ends`` (B, 3), ``TUBE_SIDES`` sides each."""
    axis = ends - starts
    length = np.linalg.norm(axis, axis=1, keepdims=True)
    axis = np.where(length > 1e-12, axis / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    helper = np.where(np.abs(axis[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(axis, u)
    theta = 2 * np.pi * np.arange(TUBE_SIDES) / TUBE_SIDES
    ring = np.cos(theta)[None, :, None] * u[:, None] + np.sin(theta)[None, :, None] * v[:, None]
    pts = np.concatenate([starts[:, None] + radius * ring, ends[:, None] + radius * ring], axis=1)
    k = np.arange(TUBE_SIDES)
    k1 = (k + 1) % TUBE_SIDES
    quad = np.concatenate(
        [np.stack([k, k1, k + TUBE_SIDES], 1), np.stack([k1, k1 + TUBE_SIDES, k + TUBE_SIDES], 1)]
    )
    faces = (quad[None] + 2 * TUBE_SIDES * np.arange(len(starts))[:, None, None]).reshape(-1, 3)
    out = pv.PolyData.from_regular_faces(pts.reshape(-1, 3), faces)
    out.point_data["Normals"] = np.concatenate([ring, ring], axis=1).reshape(-1, 3)
    out.point_data["rgb"] = np.repeat(to_uint8(rgb), 2 * TUBE_SIDES, axis=0)
    return out


def skeleton_geometry(
    skeleton: Skeleton,
    joints: np.ndarray | None = None,
    size: float | None = None,
    colors: np.ndarray | None = None,
    root_color=ROOT_COLOR,
) -> SkeletonMeshes:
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
        The root's colour (it is also drawn 1.6 times larger); ``None`` keeps
        ``colors[root]``.

    Returns
    -------
    SkeletonMeshes
        ``joints``: J spheres; ``bones``: J - 1 tubes (an empty surface for one joint).
    """
    p = skeleton.joints if joints is None else np.asarray(joints, dtype=np.float64)
    if p.shape != (skeleton.n_joints, 3):
        raise ValueError(f"joints must have shape ({skeleton.n_joints}, 3), got {p.shape}")
    size = extent_of(p) if size is None else float(size)
    rgb = level_colors(skeleton.levels) if colors is None else np.asarray(colors, float)
    rgb = rgb[:, :3].copy()
    if root_color is not None:
        rgb[skeleton.root] = root_color
    radii = np.full(skeleton.n_joints, JOINT_RADIUS * size)
    radii[skeleton.root] *= 1.6
    spheres = _spheres(p, radii, rgb)
    b = skeleton.bones
    tubes = pv.PolyData()
    if len(b):
        tubes = _tubes(p[b[:, 0]], p[b[:, 1]], BONE_RADIUS * size, rgb[b[:, 1]])
    return SkeletonMeshes(spheres, tubes)


def update_skeleton(drawn: SkeletonMeshes, new: SkeletonMeshes) -> None:
    """Copy the points, normals and colours of ``new`` into ``drawn`` in place (same tree)."""
    for old, fresh in ((drawn.joints, new.joints), (drawn.bones, new.bones)):
        if not fresh.n_points:
            continue
        old.points[:] = fresh.points
        for name in ("Normals", "rgb"):
            old.point_data[name][:] = fresh.point_data[name]
        old.Modified()


def add_skeleton(
    plotter: pv.Plotter, geometry: SkeletonMeshes, opacity: float = 1.0
) -> SkeletonMeshes:
    """Draw a :class:`SkeletonMeshes`.

    Returns
    -------
    SkeletonMeshes
        The datasets the plotter actually draws (pyvista may copy its input): edit these,
        e.g. with :func:`update_skeleton`, to change the picture.
    """
    kwargs = {"scalars": "rgb", "rgb": True, "opacity": opacity, "smooth_shading": True}
    joints = plotter.add_mesh(geometry.joints, **kwargs).mapper.dataset
    bones = geometry.bones
    if bones.n_points:
        bones = plotter.add_mesh(bones, **kwargs).mapper.dataset
    return SkeletonMeshes(joints, bones)


def add_surface(
    plotter: pv.Plotter,
    surface: pv.PolyData,
    opacity: float = 0.35,
    scalars: str | None = None,
    cmap: str | None = None,
    clim=None,
    scalar_bar: str | None = None,
) -> pv.PolyData:
    """Draw a character's mesh, plain (semi-transparent skin colour) or as a scalar map.

    Returns
    -------
    pyvista.PolyData
        The dataset the plotter actually draws: edit it to change the picture.
    """
    kwargs = {"opacity": opacity, "smooth_shading": True}
    if scalars is None:
        actor = plotter.add_mesh(surface, color=MESH_COLOR, **kwargs)
    else:
        actor = plotter.add_mesh(
            surface,
            scalars=scalars,
            cmap=cmap,
            clim=clim,
            show_scalar_bar=scalar_bar is not None,
            scalar_bar_args={
                "title": scalar_bar or "",
                "vertical": True,
                "position_x": 0.85,
                "position_y": 0.2,
                "height": 0.6,
                "width": 0.06,
            },
            **kwargs,
        )
    return actor.mapper.dataset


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
    # a lone joint (no extent) still gets a view the size of its sphere's scene
    half = max(half_h, half_w / aspect, 0.05 * extent_of(pts)) / FILL
    # the nearest points are closer than the focal plane: back off by their depth
    distance = half / tan_half + (w.max() - w.mean())
    camera.focal_point = tuple(focal)
    camera.position = tuple(focal + view * distance)
    camera.up = tuple(up)
    plotter.renderer.ResetCameraClippingRange()
