"""Blender's Automatic Weights on a rigged file, as rows of the course's weight matrix.

:func:`blender_automatic_weights` has Blender skin a glTF file again, as a user would
(:func:`autoconnect_lite.io.blender.automatic_weights_in_blender`: import, Merge by
Distance, Ctrl+P > With Automatic Weights on the file's own armature, only the bones
the course's loader keeps as the artist's deforming joints left deforming), and lays
Blender's vertex groups out as the ``(V, J)`` weights of the file loaded by
:func:`autoconnect_lite.io.load_character`:

* **Vertices.** Blender merged the glTF's split copies of a position into one vertex;
  every vertex of the loaded file takes the weights of the Blender vertex at its position
  (nearest neighbour, which must lie within ``MATCH_TOLERANCE`` of the mesh's size).
* **Joints.** Vertex groups are matched to joints by name.
* **Rows.** Blender's armature modifier divides a vertex's weights by their sum, so each
  row is normalized. A vertex Blender gave no weight at all (its bone heat found no
  solution) does not move in Blender; here it is bound to its nearest handle, and counted.

Explained in lesson 05.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from ..character import Character
from ..io import save_character
from ..io.blender import BlenderImportError, automatic_weights_in_blender
from ..skeleton import Skeleton
from .geodesic import euclidean_distances

#: Largest distance, as a fraction of the mesh's longest side, from a vertex of the file to
#: the Blender vertex whose weights it takes.
MATCH_TOLERANCE = 1e-4


@dataclass(frozen=True)
class BlenderWeights:
    """Blender's automatic weights for a loaded file.

    Attributes
    ----------
    weights : (V, J) float64 array
        Non-negative rows summing to 1, in the loaded character's vertex and joint order.
    unweighted : int
        Vertices Blender gave no weight (bound to their nearest handle here).
    """

    weights: np.ndarray
    unweighted: int


def blender_automatic_weights(
    path: str | Path, character: Character, timeout: float = 300.0
) -> BlenderWeights:
    """Blender's Automatic Weights for the file ``character`` was loaded from.

    Parameters
    ----------
    path : str or Path
        A skinned ``.glb``/``.gltf`` file.
    character : Character
        ``load_character(path)``, not normalized (Blender's frame): V vertices, J joints.
    timeout : float
        Seconds before giving up on Blender.

    Returns
    -------
    BlenderWeights

    Raises
    ------
    BlenderUnavailable
        When the Blender environment is missing (``make blender-env``).
    BlenderImportError
        When Blender cannot skin the file, or its vertices do not match the file's.
    """
    names = list(character.skeleton.names)
    done = automatic_weights_in_blender(path, deform=names, timeout=timeout)
    blocks, rows = [], []
    column = {name: j for j, name in enumerate(names)}
    for mesh in done["meshes"]:
        vertices = np.asarray(mesh["vertices"], dtype=np.float64).reshape(-1, 3)
        weights = np.zeros((len(vertices), len(names)))
        for group in mesh["groups"]:
            if group["name"] in column:
                weights[group["indices"], column[group["name"]]] = group["weights"]
        blocks.append(vertices)
        rows.append(weights)
    if not blocks or not sum(len(b) for b in blocks):
        raise BlenderImportError(f"Blender skinned no mesh of {path}")
    gap, match = cKDTree(np.concatenate(blocks)).query(character.vertices)
    gap = np.asarray(gap, dtype=np.float64)  # (V,) distances
    size = float(np.ptp(character.vertices, axis=0).max())
    if gap.max() > MATCH_TOLERANCE * size:
        raise BlenderImportError(
            f"{path}: vertex {int(np.argmax(gap))} of the file is {gap.max():.3g} away from "
            f"every vertex Blender skinned (mesh size {size:.3g})"
        )
    weights = np.concatenate(rows)[match]
    total = weights.sum(axis=1)
    empty = total <= 0
    if empty.any():
        nearest = np.argmin(euclidean_distances(character.vertices[empty], character.skeleton), 1)
        weights[np.flatnonzero(empty), nearest] = 1.0
        total = weights.sum(axis=1)
    return BlenderWeights(weights / total[:, None], int(empty.sum()))


def blender_weights_of_mesh(
    mesh: trimesh.Trimesh, skeleton: Skeleton, timeout: float = 300.0
) -> np.ndarray:
    """Blender's Automatic Weights for a mesh and skeleton that are no file (a zoo character).

    They are saved as a ``.glb`` in a temporary folder (``save_character``, every joint a
    bone) and skinned by :func:`blender_automatic_weights`.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices.
    skeleton : Skeleton
        J joints, in the mesh's frame.
    timeout : float

    Returns
    -------
    (V, J) float64 array: non-negative rows summing to 1, in ``mesh``'s vertex order.
    """
    n_j = skeleton.n_joints
    # save_character needs weights; Blender removes them before it skins the mesh
    unskinned = Character(mesh, skeleton, np.full((len(mesh.vertices), n_j), 1.0 / n_j))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "character.glb"
        save_character(unskinned, path, normals=False)
        return blender_automatic_weights(path, unskinned, timeout).weights


__all__ = [
    "MATCH_TOLERANCE",
    "BlenderWeights",
    "blender_automatic_weights",
    "blender_weights_of_mesh",
]
