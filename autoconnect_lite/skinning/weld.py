"""One vertex per position: glTF meshes split vertices along UV and normal seams on purpose,
and the skinning features and bone heat need one connected surface.

Explained in lesson 05.
"""

from __future__ import annotations

import numpy as np
import trimesh

#: Coordinates rounded to this many decimals decide which vertices share a position
#: (trimesh's own merge precision, ``trimesh.tol.merge = 1e-8``).
WELD_DECIMALS = 8


def weld(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, np.ndarray]:
    """One vertex per position.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles.

    Returns
    -------
    welded : trimesh.Trimesh
        U <= V vertices (the first of each position, in order of first appearance), the F
        triangles re-indexed.
    index : (V,) int64 array
        Vertex ``v`` of ``mesh`` is vertex ``index[v]`` of ``welded``.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    _, first, inverse = np.unique(
        np.round(vertices, WELD_DECIMALS), axis=0, return_index=True, return_inverse=True
    )
    order = np.argsort(first)  # unique rows in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    index = rank[inverse.reshape(-1)]
    welded = trimesh.Trimesh(vertices[first[order]], index[np.asarray(mesh.faces)], process=False)
    return welded, index


__all__ = ["WELD_DECIMALS", "weld"]
