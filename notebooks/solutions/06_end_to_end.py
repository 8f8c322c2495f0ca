"""Solutions of lesson 06's exercises (06_end_to_end.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_solid_distances solutions/06_end_to_end.py``.
"""

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph


def my_solid_distances(solid, pitch, start):
    """Shortest paths through the 26-neighbour graph of the solid voxels, from each field's
    start voxels (a virtual source per field, joined to them by edges of their start lengths)."""
    cells = np.argwhere(solid)  # (N, 3), the order of start's columns
    number = np.full(solid.shape, -1)
    number[tuple(cells.T)] = np.arange(len(cells))
    rows, cols, lengths = [], [], []
    for step in np.argwhere(np.ones((3, 3, 3))) - 1:  # the 27 offsets, (0, 0, 0) among them
        if not step.any():
            continue
        other = cells + step
        inside = ((other >= 0) & (other < solid.shape)).all(axis=1)
        neighbour = np.full(len(cells), -1)
        neighbour[inside] = number[tuple(other[inside].T)]
        ok = neighbour >= 0  # a solid neighbour: an edge as long as the step between centres
        rows.append(np.flatnonzero(ok))
        cols.append(neighbour[ok])
        lengths.append(np.full(ok.sum(), pitch * np.linalg.norm(step)))
    n, k = len(cells), len(start)
    field, cell = np.nonzero(np.isfinite(start))  # virtual node n + k -> its start voxels
    rows.append(n + field)
    cols.append(cell)
    lengths.append(np.maximum(start[field, cell], 1e-12))  # csgraph ignores explicit zeros
    graph = sparse.csr_matrix(
        (np.concatenate(lengths), (np.concatenate(rows), np.concatenate(cols))), shape=(n + k, n + k)
    )
    return csgraph.dijkstra(graph, indices=np.arange(n, n + k))[:, :n]


def my_to_input_frame(points, vertices):
    """Invert x' = s (x - c): x = x' / s + c, c the centre of the vertices' box, s = 1 / its
    longest side."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    center, scale = (lo + hi) / 2, 1.0 / (hi - lo).max()
    return points / scale + center


def my_lbs_vertex(x, w, matrices):
    """x' = sum_j w_j M_j x, in homogeneous coordinates."""
    blended = np.einsum("j,jab->ab", w, matrices)  # (4, 4): the weighted sum of the M_j
    return blended[:3, :3] @ x + blended[:3, 3]
