"""Separate surface pieces (``shape="varied"``): the shells, bands, plates and props that
real characters are modelled from.

A game character is rarely one closed surface: clothes are shells over the body, armour
plates and belts intersect it, a helmet or hair cap sits on the head, eyes are separate
balls, swords and shields are held, capes and skirts hang as open sheets. This module makes
such pieces as small triangle meshes, procedurally (:func:`cap`, :func:`tube`,
:func:`box`, :func:`torus`, :func:`sheet`), and :class:`Piece` says how each one is
skinned; :mod:`.outfits` decides which pieces a character wears.

Every generator returns ``(vertices (n, 3), faces (m, 3))`` with faces oriented outward
(counter-clockwise seen from outside) on closed pieces; an open piece (a cap short of a
full ellipsoid, a tube without end caps, a sheet) has a boundary.

Lesson 00 tours the base zoo; the varied shape is not in a lesson yet (its measures
beside the real characters are in ``data_samples/README.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .builder import X, Z, unit


@dataclass(frozen=True)
class Piece:
    """One separate surface piece of a character and how it is skinned.

    Attributes
    ----------
    kind : str
        What it is (``"helmet"``, ``"sleeve"``, ``"sword"`` ...).
    vertices : (n, 3) float64 array
        In the builder's frame (that of the body mesh before normalization).
    faces : (m, 3) int64 array
        Indices into ``vertices``.
    owner : int
        ``>= 0``: a rigid piece, moved by this joint alone (a helmet by the head, a sword
        by the hand); ``-1``: a skinned piece, whose vertices take the weights of the
        nearest body vertex (a sleeve, a cape).
    follow : tuple of int
        For a skinned piece: only body vertices moved mostly (largest weight) by one of
        these joints are candidates (a cape follows the spine, not the arms); empty: any.
    """

    kind: str
    vertices: np.ndarray
    faces: np.ndarray
    owner: int = -1
    follow: tuple[int, ...] = ()


# ---------------------------------------------------------------------- grids
def _grid_faces(n_rows: int, n_cols: int, wrap: bool, offset: int = 0) -> np.ndarray:
    """Two triangles per cell of an ``n_rows x n_cols`` vertex grid (row-major), the
    columns closing into a ring when ``wrap``; cell ``(r, c) -> (r, c+1) -> (r+1, c+1)``."""
    cols = n_cols if wrap else n_cols - 1
    r, c = np.meshgrid(np.arange(n_rows - 1), np.arange(cols), indexing="ij")
    r, c = r.ravel(), c.ravel()
    c1 = (c + 1) % n_cols
    a, b = r * n_cols + c, r * n_cols + c1
    d, e = (r + 1) * n_cols + c, (r + 1) * n_cols + c1
    return np.concatenate([np.stack([a, b, e], 1), np.stack([a, e, d], 1)]) + offset


def _fan(center: int, ring: np.ndarray, reverse: bool) -> np.ndarray:
    """Triangles joining vertex ``center`` to a closed ring of vertex indices."""
    nxt = np.roll(ring, -1)
    tri = np.stack([np.full(len(ring), center), nxt, ring], 1)
    return tri[:, [0, 2, 1]] if reverse else tri


def cap(center, radii, rotation, polar_max: float = np.pi, n_around: int = 16, n_polar: int = 8):
    """An ellipsoid's surface from its pole down to a polar angle (a helmet, a hair cap,
    an armour plate, a saddle, an eye).

    The pole is the third semi-axis, ``rotation[:, 2]``; points are
    ``center + rotation @ (radii * (sin t cos a, sin t sin a, cos t))`` for polar angles
    ``t <= polar_max``. ``polar_max = pi`` closes the surface (a full ellipsoid); anything
    less leaves it open along the rim.

    Parameters
    ----------
    center : (3,) array
    radii : (3,) array
        Semi-axes along the columns of ``rotation``.
    rotation : (3, 3) array
        Right-handed orthonormal frame.
    polar_max : float
        In ``(0, pi]``.
    n_around, n_polar : int
        Vertices per ring and rings.

    Returns
    -------
    vertices : (n, 3) array, faces : (m, 3) int array
    """
    closed = polar_max >= np.pi - 1e-9
    polar = np.linspace(0.0, polar_max, n_polar + 1)[1 : n_polar if closed else n_polar + 1]
    az = 2 * np.pi * np.arange(n_around) / n_around
    t, a = np.meshgrid(polar, az, indexing="ij")
    local = np.stack([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)], -1).reshape(-1, 3)
    local = np.concatenate([[[0.0, 0.0, 1.0]], local] + ([[[0.0, 0.0, -1.0]]] if closed else []))
    vertices = (
        np.asarray(center, float)
        + (local * np.asarray(radii, float)) @ np.asarray(rotation, float).T
    )
    rows = len(polar)
    faces = [_fan(0, 1 + np.arange(n_around), reverse=True)]
    faces.append(_grid_faces(rows, n_around, wrap=True, offset=1)[:, [0, 2, 1]])
    if closed:
        last = 1 + (rows - 1) * n_around + np.arange(n_around)
        faces.append(_fan(len(vertices) - 1, last, reverse=False))
    return vertices, np.concatenate(faces).astype(np.int64)


def ring_frames(path: np.ndarray, reference) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit tangents ``t`` and unit vectors ``u, v`` across a polyline, each (n, 3), at each
    of its points (``u`` nearest to ``reference``, ``v = t x u``)."""
    tangent = np.gradient(path, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    ref = np.asarray(reference, float)
    u = ref - (tangent @ ref)[:, None] * tangent
    bad = np.linalg.norm(u, axis=1) < 1e-6
    if bad.any():  # the reference runs along the path there: any perpendicular will do
        alt = np.where(np.abs(tangent[bad, 0:1]) < 0.9, X, Z)
        u[bad] = alt - (tangent[bad] * alt).sum(1, keepdims=True) * tangent[bad]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return tangent, u, np.cross(tangent, u)


def tube(path, radii, n_around: int = 12, reference=X, capped: bool = False):
    """A tube around a polyline (a sleeve, a trouser leg, a band, a skirt, a grip, a horn).

    Parameters
    ----------
    path : (n, 3) array
        Centre line, ``n >= 2``.
    radii : (n,) or (n, 2) array
        Radius at each point, or semi-axes along ``u`` and ``v`` (an elliptic section).
    n_around : int
        Vertices per ring.
    reference : (3,) array
        The direction the section's first semi-axis ``u`` leans to.
    capped : bool
        Close both ends with a fan (a solid rod); otherwise the tube is open.

    Returns
    -------
    vertices : (n * n_around [+ 2], 3) array, faces : (m, 3) int array
    """
    path = np.asarray(path, float)
    radii = np.asarray(radii, float)
    if radii.ndim == 1:
        radii = np.stack([radii, radii], 1)
    _, u, v = ring_frames(path, reference)
    a = 2 * np.pi * np.arange(n_around) / n_around
    ring = (
        path[:, None]
        + radii[:, None, 0:1] * np.cos(a)[None, :, None] * u[:, None]
        + radii[:, None, 1:2] * np.sin(a)[None, :, None] * v[:, None]
    )
    vertices = ring.reshape(-1, 3)
    faces = [_grid_faces(len(path), n_around, wrap=True)]
    if capped:
        n = len(vertices)
        vertices = np.concatenate([vertices, path[[0, -1]]])
        faces.append(_fan(n, np.arange(n_around), reverse=False))
        faces.append(_fan(n + 1, (len(path) - 1) * n_around + np.arange(n_around), reverse=True))
    return vertices, np.concatenate(faces).astype(np.int64)


def box(center, half, rotation):
    """A closed box (a blade, a plate, a buckle, a backpack): ``half`` extents along the
    columns of ``rotation``.

    Returns
    -------
    vertices : (8, 3) array, faces : (12, 3) int array
    """
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    vertices = (
        np.asarray(center, float)
        + (corners * np.asarray(half, float)) @ np.asarray(rotation, float).T
    )
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [(a, b, c) for a, b, c, d in quads] + [(a, c, d) for a, b, c, d in quads]
    return vertices, np.array(faces, dtype=np.int64)


def torus(center, axis, major, minor: float, n_major: int = 24, n_minor: int = 8):
    """A closed ring around ``axis`` (a belt, a collar): centre line an ellipse of
    semi-axes ``major = (a, b)`` (along ``x``-ish and the third direction), section radius
    ``minor``.

    Returns
    -------
    vertices : (n_major * n_minor, 3) array, faces : (m, 3) int array
    """
    axis = unit(axis)
    e0 = unit(X - (X @ axis) * axis) if abs(axis @ X) < 0.9 else unit(Z - (Z @ axis) * axis)
    e1 = np.cross(axis, e0)
    phi = 2 * np.pi * np.arange(n_major) / n_major
    line = (
        np.asarray(center, float)
        + major[0] * np.cos(phi)[:, None] * e0
        + major[1] * np.sin(phi)[:, None] * e1
    )
    closed = np.concatenate([line, line[:1]])
    vertices, faces = tube(closed, np.full(len(closed), minor), n_minor, reference=axis)
    # weld the last ring onto the first: one closed surface
    n = n_major * n_minor
    faces = np.where(faces >= n, faces - n, faces)
    return vertices[:n], faces


def sheet(grid):
    """An open sheet through a grid of points (a cape, a fin, a brim).

    Parameters
    ----------
    grid : (rows, cols, 3) array

    Returns
    -------
    vertices : (rows * cols, 3) array, faces : (m, 3) int array
    """
    grid = np.asarray(grid, float)
    rows, cols = grid.shape[:2]
    return grid.reshape(-1, 3), _grid_faces(rows, cols, wrap=False)


def boundary_edges(faces) -> np.ndarray:
    """(k, 2) edges used by exactly one face: the rim of an open surface (none when the
    surface is closed)."""
    f = np.asarray(faces)
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    return uniq[counts == 1]
