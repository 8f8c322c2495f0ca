"""The ``load`` and ``prepare`` stages of rigging: any mesh file in, a clean triangle mesh
in the canonical z-up frame out (DESIGN §1), decimated when it is too large.

Explained in lesson 06.
"""

from __future__ import annotations

from pathlib import Path

import fast_simplification
import numpy as np
import trimesh

from ..io.frame import gltf_to_z_up

#: File suffixes :func:`load_mesh` reads (through trimesh).
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
#: Meshes with more vertices than this are decimated before rigging (the skinning features
#: cost time and memory in proportion to vertices x joints).
MAX_VERTICES = 20_000


class RigInputError(ValueError):
    """A mesh that cannot be rigged: the message names the input and what is wrong."""


def check_mesh_path(path) -> tuple[Path, str]:
    """``(path, lower-case suffix)`` of a mesh file that exists and has a format
    :data:`MESH_SUFFIXES` lists; otherwise :class:`RigInputError` saying which is wrong."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise RigInputError(
            f"{path}: unsupported mesh format {suffix or '(no suffix)'!r}: "
            f"use one of {', '.join(MESH_SUFFIXES)}"
        )
    if not path.exists():
        raise RigInputError(f"{path}: no such file")
    if not path.is_file():
        raise RigInputError(f"{path}: not a file")
    return path, suffix


def load_mesh(path) -> trimesh.Trimesh:
    """Read a mesh file as one triangle mesh in the canonical z-up frame.

    Parameters
    ----------
    path : str or Path
        ``.obj .ply .stl .off .glb .gltf``. Scenes are merged (node transforms applied);
        glTF is converted from y up to z up. Skins and rigs in the file are ignored.

    Returns
    -------
    trimesh.Trimesh
        Unprocessed (vertices as stored, in the file's units).

    Raises
    ------
    RigInputError
        Missing file, unsupported suffix, unreadable content, or no triangles in the file.
    """
    path, suffix = check_mesh_path(path)
    try:
        loaded = trimesh.load(path, process=False)
    except Exception as exc:  # noqa: BLE001 (trimesh raises many kinds for corrupt files)
        raise RigInputError(
            f"{path}: cannot read it as {suffix[1:].upper()} ({type(exc).__name__}: {exc})"
        ) from None
    if isinstance(loaded, trimesh.Scene):
        meshes = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh) and len(g.faces)]
        joined = trimesh.util.concatenate(meshes) if meshes else None
        mesh = joined if isinstance(joined, trimesh.Trimesh) else None
    else:
        mesh = loaded if isinstance(loaded, trimesh.Trimesh) else None
    if mesh is None or len(mesh.faces) == 0:
        raise RigInputError(
            f"{path}: the file holds no triangles (an empty file, points or lines only?)"
        )
    mesh = trimesh.Trimesh(
        np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces), process=False
    )
    if suffix in (".glb", ".gltf"):
        mesh = trimesh.Trimesh(gltf_to_z_up(mesh.vertices), mesh.faces, process=False)
    return mesh


#: A mesh thinner in its thinnest principal direction than this share of its extent in the
#: widest one is flat (a plane, a sheet): no skeleton can sit inside it. The zoo's thinnest characters,
#: snakes, measured 0.083 at the least over six seeds of every family.
FLAT_RATIO = 0.01
#: A triangle lower than this share of the mesh's extent is degenerate (dropped by
#: :func:`prepare_mesh`; a mesh with no other triangles is refused).
DEGENERATE_HEIGHT = 1e-9


def check_mesh(mesh: trimesh.Trimesh, name: str = "mesh") -> None:
    """Refuse a mesh that no skeleton can be fitted to or skinned in.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles, any frame and units; not modified.
    name : str
        How error messages name the mesh.

    Raises
    ------
    RigInputError
        No triangles, faces indexing missing vertices, non-finite coordinates, zero extent,
        zero area, or a flat mesh (thinner than :data:`FLAT_RATIO` of its size in some
        direction).
    """
    if not isinstance(mesh, trimesh.Trimesh):
        raise RigInputError(f"{name}: expected a trimesh.Trimesh, got {type(mesh).__name__}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    if len(vertices) == 0 or faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise RigInputError(
            f"{name}: the mesh has no triangles ({len(vertices)} vertices, {len(faces)} faces)"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise RigInputError(
            f"{name}: a face uses vertex {int(faces.max())} but the mesh has "
            f"{len(vertices)} vertices"
        )
    bad = np.flatnonzero(~np.isfinite(vertices).all(axis=1))
    if len(bad):
        raise RigInputError(
            f"{name}: vertex {bad[0]} has a non-finite coordinate "
            f"({vertices[bad[0]].tolist()}; {len(bad)} such vertices)"
        )
    used = vertices[np.unique(faces)]
    extent = float(np.ptp(used, axis=0).max())
    if not extent > 0:
        raise RigInputError(f"{name}: degenerate mesh: all its vertices coincide (zero extent)")
    probe = trimesh.Trimesh(vertices, faces, process=False)
    if not probe.nondegenerate_faces(height=extent * DEGENERATE_HEIGHT).any():
        raise RigInputError(f"{name}: degenerate mesh: every triangle has zero area")
    # thickness along the mesh's thinnest principal direction (a tilted sheet is flat too)
    centred = used - used.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]  # (3, 3) principal directions
    spans = np.ptp(centred @ axes.T, axis=0)  # (3,) extent along each, largest first
    if spans[-1] < FLAT_RATIO * spans[0]:
        raise RigInputError(
            f"{name}: the mesh is flat: {spans[-1]:.3g} thick in its thinnest direction against "
            f"{spans[0]:.3g} across, and a skeleton needs a body with volume to sit inside "
            "(a plane, a sheet or a curve cannot be rigged)"
        )


def prepare_mesh(
    mesh: trimesh.Trimesh, max_vertices: int = MAX_VERTICES, name: str = "mesh"
) -> tuple[trimesh.Trimesh, list[str]]:
    """Check and clean a mesh for rigging; decimate it above ``max_vertices`` vertices.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles, any frame and units.
    max_vertices : int
        Quadric decimation (:func:`decimate`) brings larger meshes to at most this.
    name : str
        How error messages name the mesh.

    Returns
    -------
    mesh : trimesh.Trimesh
        A new mesh: duplicate vertices merged, degenerate faces and unused vertices dropped.
    notes : list of str
        What changed, one line each.

    Raises
    ------
    RigInputError
        What :func:`check_mesh` refuses.
    """
    check_mesh(mesh, name)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    extent = float(np.ptp(vertices[np.unique(faces)], axis=0).max())
    n_in = len(vertices)
    out = trimesh.Trimesh(vertices, faces, process=False)
    out.merge_vertices()
    out.update_faces(out.nondegenerate_faces(height=extent * DEGENERATE_HEIGHT))
    out.remove_unreferenced_vertices()
    notes = []
    if len(out.vertices) != n_in:
        notes.append(
            f"{n_in} vertices -> {len(out.vertices)} after merging duplicates and "
            "dropping unused ones"
        )
    if len(out.vertices) > max_vertices:
        before = len(out.vertices)
        out = decimate(out, max_vertices)
        notes.append(
            f"decimated {before} -> {len(out.vertices)} vertices "
            f"(the limit is {max_vertices}; raise it with max_vertices)"
        )
    return out, notes


#: A mesh more than twice this many times over the vertex limit is first clustered
#: (:func:`cluster_vertices`) to about this many times the limit.
CLUSTER_TARGET = 5


def cluster_vertices(mesh: trimesh.Trimesh, vertices: int) -> trimesh.Trimesh:
    """Quadric vertex clustering (VTK's ``vtkQuadricClustering``) to about ``vertices``.

    The bounding box is cut into a grid of cells; the vertices of each cell merge into one,
    placed where it minimizes the summed quadric error of their faces. It is linear in the
    mesh's size (0.4 s for 627,338 vertices), where quadric edge collapse slows down on some
    meshes (below). The grid is chosen so that a surface of ``vertices`` cells is expected:
    about sqrt(vertices / 4) cells along each side of the box (a closed surface meets about
    four cells per cell of a side squared). Features thinner than a cell merge, so this is
    only a first pass far above the final size.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices.
    vertices : int
        About how many vertices to keep.

    Returns
    -------
    trimesh.Trimesh
        The clustered surface (triangles, duplicates merged).
    """
    import pyvista as pv  # slow to import, and only large meshes need it
    import vtk

    poly = pv.PolyData.from_regular_faces(
        np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces)
    )
    clustering = vtk.vtkQuadricClustering()
    clustering.SetInputData(poly)
    divisions = int(np.ceil(np.sqrt(vertices / 4)))
    clustering.SetNumberOfDivisions(divisions, divisions, divisions)
    clustering.SetAutoAdjustNumberOfDivisions(True)  # cubic cells on a long box
    clustering.Update()
    small = pv.wrap(clustering.GetOutput()).triangulate().clean()
    out = trimesh.Trimesh(
        np.asarray(small.points, dtype=np.float64), small.regular_faces, process=False
    )
    out.update_faces(out.nondegenerate_faces())
    out.remove_unreferenced_vertices()
    return out


def decimate(mesh: trimesh.Trimesh, max_vertices: int) -> trimesh.Trimesh:
    """Decimation to at most ``max_vertices`` vertices, shape kept as far as possible.

    A mesh more than ``2 * CLUSTER_TARGET`` times over the limit is first clustered to about
    :data:`CLUSTER_TARGET` times the limit (:func:`cluster_vertices`); then
    ``fast_simplification`` (pyvista's wrapper of Fast-Quadric-Mesh-Simplification) collapses
    edges down to the limit, and should it stop short, VTK's quadric decimation (through
    pyvista) finishes. Clustering first is faster and closer to the original surface on every
    mesh measured (to 20,000 vertices, on the project's 2-core machine while a training run
    shared it; mean distance from samples of the original surface to the result, as a share
    of the longest side):

    ============================================  =================  ==================
    mesh                                          clustered first    edge collapse only
    ============================================  =================  ==================
    zoo quadruped subdivided, 627,338 vertices    1.4 s, 7.3e-5      22.9 s, 9.6e-5
    icosphere, 655,362 vertices                   0.5 s, 3.5e-5      2.2 s, 3.3e-5
    zoo spider subdivided, 463,106 vertices       0.3 s, 5.0e-5      6.8 s, 2.6e-3
    ============================================  =================  ==================

    (Edge collapse alone stopped at 147k vertices on the quadruped, and VTK's pass lost the
    spider's legs.)

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V > max_vertices vertices.
    max_vertices : int

    Returns
    -------
    trimesh.Trimesh
        At most ``max_vertices`` vertices.

    Raises
    ------
    RigInputError
        When decimation cannot reach the limit.
    """
    current = mesh
    if len(mesh.vertices) > 2 * CLUSTER_TARGET * max_vertices:
        clustered = cluster_vertices(mesh, CLUSTER_TARGET * max_vertices)
        if len(clustered.faces):
            current = clustered
    for attempt in range(4):  # the vertex count after decimation is close to, not at, the target
        n_v = len(current.vertices)
        if n_v <= max_vertices:
            return current
        reduction = min(1.0 - 0.97 * max_vertices / n_v, 0.999)
        vertices = np.asarray(current.vertices, dtype=np.float64)
        if attempt == 0:
            points, faces = fast_simplification.simplify(
                vertices, np.asarray(current.faces, dtype=np.int64), target_reduction=reduction
            )
        else:
            import pyvista as pv  # slow to import, and only a first pass that fell short needs it

            poly = pv.PolyData.from_regular_faces(vertices, np.asarray(current.faces))
            small = poly.decimate(reduction, volume_preservation=True).triangulate().clean()
            points, faces = np.asarray(small.points), small.regular_faces
        if len(points) == 0 or len(faces) == 0:
            break
        current = trimesh.Trimesh(np.asarray(points, dtype=np.float64), faces, process=False)
        current.merge_vertices()
        current.update_faces(current.nondegenerate_faces())
        current.remove_unreferenced_vertices()
    if len(current.vertices) <= max_vertices:
        return current
    raise RigInputError(
        f"mesh of {len(mesh.vertices)} vertices: decimation could not bring it "
        f"under the limit of {max_vertices} vertices"
    )


__all__ = [
    "CLUSTER_TARGET",
    "MAX_VERTICES",
    "MESH_SUFFIXES",
    "RigInputError",
    "check_mesh",
    "cluster_vertices",
    "decimate",
    "load_mesh",
    "prepare_mesh",
]
