"""The mesh and skeleton of a glTF file, to skin afresh (``autoconnect-lite skin``).

Where the skeleton comes from, the first that applies:

1. **A skinned mesh** (primitives with ``JOINTS_0``/``WEIGHTS_0``): exactly what
   :func:`~.gltf_load.load_gltf` reads, its weights set aside: the skinned primitives in
   the bind frame, the joints that carry weight and the nodes between them (every joint of
   the skin for the course's own files, whose skin ``extras`` say ``complete_skeleton``).
2. **A skin that no mesh uses**: the skin's joints and the nodes on the paths between
   them, rooted at their lowest common ancestor.
3. **A node hierarchy**: the nodes that hold no mesh or camera and have none below them
   (an armature's bones exported without a skin: the armature node above the mesh is
   left out); exactly one such tree of at least two nodes must exist.

In cases 2 and 3 the mesh is every triangle primitive of every mesh node, in node order and
then primitive order, with its node's world transform applied; joints sit at their nodes'
world positions. Coordinates are converted from glTF's y up to z up (DESIGN §1). Names
follow :func:`~.gltf_load.load_gltf` (``node_<i>`` for unnamed nodes, ``.<i>`` appended
to repeated names).

Explained in lesson 06.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..skeleton import Skeleton, SkeletonError
from .accessors import AccessorReader, load_buffers
from .errors import CharacterFileError
from .frame import gltf_to_z_up
from .gltf_load import (
    _apply,
    _depths,
    _faces,
    _kept_nodes,
    _lca,
    _node_parents,
    _skinned_parts,
    _unique_names,
    _world_matrices,
    load_gltf,
    parse_gltf_file,
)

#: Where :func:`load_gltf_skeleton` found the skeleton (:attr:`GltfSkeleton.source`).
SOURCES = ("skinned mesh", "skin", "node hierarchy")


@dataclass(frozen=True)
class GltfSkeleton:
    """A glTF file's mesh and skeleton.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        V vertices in the file's vertex order (z up), F triangles.
    skeleton : Skeleton
        J named joints (z up).
    source : str
        One of :data:`SOURCES`.
    """

    mesh: trimesh.Trimesh
    skeleton: Skeleton
    source: str


def load_gltf_skeleton(path) -> GltfSkeleton:
    """The mesh and skeleton of a ``.glb``/``.gltf`` file (see the module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    GltfSkeleton

    Raises
    ------
    CharacterFileError
        A missing, truncated or malformed file; no skeleton (no skin and no node tree apart
        from the mesh's); several node trees that could each be the skeleton; no triangles.
    """
    path = Path(path)

    def read(gltf, reader):
        if _skinned_parts(gltf, reader, path):
            character = load_gltf(path)
            return GltfSkeleton(character.mesh, character.skeleton, SOURCES[0])
        return _unskinned(gltf, reader, path)

    return _reading(path, read)


def load_gltf_mesh(path) -> trimesh.Trimesh:
    """Every triangle primitive of every mesh node of a glTF file, skinned or not: in node
    order, then primitive order, each with its node's world transform, z up.

    Raises
    ------
    CharacterFileError
        A missing, truncated or malformed file, or one without triangles.
    """
    path = Path(path)

    def read(gltf, reader):
        parents = _node_parents(gltf, path)
        depth = _depths(parents)
        return _world_mesh(gltf, reader, _world_matrices(gltf, parents, depth), depth, path)

    return _reading(path, read)


def _reading(path: Path, read):
    """``read(gltf, reader)`` of the parsed file, its errors as :class:`CharacterFileError`."""
    if not path.is_file():
        raise CharacterFileError(path, "no such file" if not path.exists() else "not a file")
    try:
        gltf = parse_gltf_file(path)
        return read(gltf, AccessorReader(gltf, load_buffers(gltf, path), path))
    except CharacterFileError:
        raise
    except OSError as exc:
        raise CharacterFileError(path, f"cannot read the file ({exc})") from None
    except (TypeError, AttributeError, KeyError, IndexError, ValueError) as exc:
        raise CharacterFileError(
            path, f"malformed glTF JSON ({type(exc).__name__}: {exc})"
        ) from None


def _unskinned(gltf, reader: AccessorReader, path: Path) -> GltfSkeleton:
    parents = _node_parents(gltf, path)
    depth = _depths(parents)
    world = _world_matrices(gltf, parents, depth)
    joint_nodes = sorted({int(j) for skin in gltf.skins or [] for j in skin.joints})
    if joint_nodes:
        kept = _kept_nodes(joint_nodes, parents, depth, gltf, path)
        root, source = _lca(joint_nodes, parents, depth), SOURCES[1]
    else:
        kept, root = _node_tree(gltf, parents, depth, path)
        source = SOURCES[2]
    mesh = _world_mesh(gltf, reader, world, depth, path)
    index = {n: i for i, n in enumerate(kept)}
    joint_parents = [-1 if n == root else index[int(parents[n])] for n in kept]
    names = _unique_names([gltf.nodes[n].name for n in kept], kept)
    joints = np.stack([world[n][:3, 3] for n in kept])
    try:
        skeleton = Skeleton(gltf_to_z_up(joints), joint_parents, names)
    except SkeletonError as exc:
        raise CharacterFileError(path, str(exc)) from exc
    return GltfSkeleton(mesh, skeleton, source)


def _node_tree(gltf, parents, depth, path: Path) -> tuple[list[int], int]:
    """The one tree of at least two nodes that hold no mesh or camera and have none below
    them: its nodes in ascending index, and its root."""
    nodes = gltf.nodes or []
    holds = np.zeros(len(nodes), dtype=bool)  # a mesh or camera at or below the node
    for n, node in enumerate(nodes):
        if node.mesh is not None or node.camera is not None:
            m = n
            while m >= 0 and not holds[m]:
                holds[m] = True
                m = int(parents[m])
    free = [n for n in range(len(nodes)) if not holds[n] and depth[n] >= 0]
    roots = [n for n in free if parents[n] < 0 or holds[parents[n]]]
    trees = {r: [] for r in roots}
    for n in free:  # a free node's ancestors up to its tree's root are free
        m = n
        while m not in trees:
            m = int(parents[m])
        trees[m].append(n)
    big = [r for r in roots if len(trees[r]) >= 2]
    if not big:
        raise CharacterFileError(
            path,
            "no skeleton: the file has no skin and no tree of joint nodes apart from the "
            "mesh nodes and their parents",
        )
    if len(big) > 1:
        named = ", ".join(f"{nodes[r].name or f'node_{r}'!r} ({len(trees[r])} nodes)" for r in big)
        raise CharacterFileError(
            path,
            f"{len(big)} node trees could each be the skeleton (rooted at {named}): keep one, "
            "or give the skeleton as a skin",
        )
    return sorted(trees[big[0]]), big[0]


def _world_mesh(gltf, reader: AccessorReader, world, depth, path: Path) -> trimesh.Trimesh:
    """Every triangle primitive of every mesh node, in world space, z up."""
    positions, faces, offset = [], [], 0
    for n, node in enumerate(gltf.nodes or []):
        if node.mesh is None or depth[n] < 0:
            continue
        if not 0 <= node.mesh < len(gltf.meshes or []):
            raise CharacterFileError(path, f"node {n} uses mesh {node.mesh}, which does not exist")
        for k, prim in enumerate(gltf.meshes[node.mesh].primitives):
            if prim.attributes.POSITION is None or prim.mode not in (None, 4, 5, 6):
                continue  # points and lines
            where = f"mesh {node.mesh} primitive {k}"
            p = reader.read(prim.attributes.POSITION)
            if p.ndim != 2 or p.shape[1] != 3:
                raise CharacterFileError(path, f"{where}: POSITION must be VEC3")
            positions.append(_apply(world[n], p))
            faces.append(_faces(prim, reader, len(p), path, where) + offset)
            offset += len(p)
    if not positions or sum(len(f) for f in faces) == 0:
        raise CharacterFileError(path, "the file holds no triangles")
    return trimesh.Trimesh(
        gltf_to_z_up(np.concatenate(positions)), np.concatenate(faces), process=False
    )
