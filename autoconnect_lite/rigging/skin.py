"""Skin a skeleton the user already has: a mesh and a skeleton in, skin weights out.

:func:`skin_mesh` keeps the skeleton (joint names, positions, hierarchy) and the mesh
(vertices in their order, triangles) exactly as given, and predicts the weights with a
skinning checkpoint. Its stages (:data:`SKIN_STAGES`, each timed):

``models``
    Load the skinning checkpoint (default: the shipped ``skinning_heat``, as ``rig`` does).
``load``
    :func:`load_skeleton_input`: a glTF file with a skeleton
    (:func:`autoconnect_lite.io.gltf_skeleton.load_gltf_skeleton`: a skin, or a node
    hierarchy), or a mesh file with a RigNet rig_info ``.txt`` (given, or found beside the
    mesh by RigNet's naming, :func:`autoconnect_lite.io.rignet.rig_candidates`).
``check``
    The mesh as ``rig`` checks it (:func:`~.mesh.check_mesh`: triangles, finite
    coordinates, non-zero extent and area, a body with volume), but nothing is merged,
    dropped or decimated; then the skeleton must sit in the mesh: no joint farther outside
    the mesh's bounding box than :data:`OUTSIDE_TOLERANCE` of its longest side.
``normalize``
    Mesh and skeleton into the normalized frame (:func:`autoconnect_lite.character.normalize`).
``skinning``
    :func:`autoconnect_lite.skinning.predict_weights`, as ``rig`` does.
``output``
    The character in the input's frame and units (z up): the input's mesh and skeleton,
    the predicted weights.

Explained in lesson 06.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..character import INFLUENCE_THRESHOLD, Character, CharacterError, Similarity, normalize
from ..io.frame import gltf_to_z_up
from ..io.gltf_skeleton import load_gltf_mesh, load_gltf_skeleton
from ..io.obj import read_obj
from ..io.rignet import load_rignet_skeleton, rig_candidates
from ..runs.devices import resolve_device
from ..skeleton import Skeleton
from ..skinning import predict_weights
from .mesh import RigInputError, check_mesh, check_mesh_path, load_mesh
from .pipeline import skinning_model
from .stages import seconds_line, timed_stages

#: The stages of :func:`skin_mesh`, in order.
SKIN_STAGES = ("models", "load", "check", "normalize", "skinning", "output")
#: A joint may lie outside the mesh's bounding box by at most this share of the box's
#: longest side (every joint of the real rigs and of the zoo lies inside it).
OUTSIDE_TOLERANCE = 0.25
_GLTF_SUFFIXES = (".glb", ".gltf")


@dataclass(frozen=True)
class SkeletonInput:
    """A mesh and the skeleton to skin it with, as read from files.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        V vertices in the file's order, F triangles (z up, the file's units).
    skeleton : Skeleton
        J named joints in the mesh's frame.
    source : str
        Where the skeleton came from, for the summary (``"the file's skin"``,
        ``"rig_info creature_rig.txt"`` ...).
    """

    mesh: trimesh.Trimesh
    skeleton: Skeleton
    source: str


def load_skeleton_input(path, rig=None) -> SkeletonInput:
    """Read a mesh and its skeleton.

    Parameters
    ----------
    path : str or Path
        A ``.glb``/``.gltf`` with a skeleton, or a mesh of :data:`~.mesh.MESH_SUFFIXES`.
    rig : str or Path, optional
        A RigNet rig_info ``.txt`` whose joints are in the mesh file's own coordinates
        (for a glTF mesh, its y-up ones). Without it, a glTF file's own skeleton is used,
        and for other meshes the first of :func:`~autoconnect_lite.io.rignet.rig_candidates`
        that exists. ``.obj`` meshes are read with :func:`autoconnect_lite.io.obj.read_obj`
        (one vertex per ``v`` line, the order RigNet's ``skin`` lines index), glTF
        meshes with every triangle primitive in world space, others with trimesh.

    Returns
    -------
    SkeletonInput

    Raises
    ------
    RigInputError or CharacterFileError
        (both ``ValueError``) naming the file and the problem: a missing or unreadable
        file, no skeleton, a malformed or cyclic rig.
    """
    path, suffix = check_mesh_path(path)
    if rig is None and suffix in _GLTF_SUFFIXES:
        found = load_gltf_skeleton(path)
        return SkeletonInput(found.mesh, found.skeleton, f"the file's {found.source}")
    if rig is None:
        looked = rig_candidates(path)
        rig = next((c for c in looked if c.is_file()), None)
        if rig is None:
            raise RigInputError(
                f"{path}: no skeleton: the mesh file holds none; give its RigNet rig_info "
                f"with --rig FILE (looked for {', '.join(map(str, looked))})"
            )
    skeleton = load_rignet_skeleton(rig)
    if suffix == ".obj":
        mesh = trimesh.Trimesh(*read_obj(path), process=False)
    elif suffix in _GLTF_SUFFIXES:
        mesh = load_gltf_mesh(path)
        skeleton = skeleton.with_joints(gltf_to_z_up(skeleton.joints))
    else:
        mesh = load_mesh(path)
    return SkeletonInput(mesh, skeleton, f"rig_info {Path(rig).name}")


def check_skeleton_fits(mesh: trimesh.Trimesh, skeleton: Skeleton, name: str = "mesh") -> None:
    """Refuse a skeleton that lies outside its mesh (another frame or other units).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices.
    skeleton : Skeleton
        J joints, in the mesh's frame.
    name : str
        How the error names the input.

    Raises
    ------
    RigInputError
        When a joint lies outside the mesh's bounding box by more than
        :data:`OUTSIDE_TOLERANCE` of the box's longest side.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    size = float((hi - lo).max())
    joints = skeleton.joints
    outside = np.linalg.norm(np.maximum(np.maximum(lo - joints, 0.0), joints - hi), axis=1)
    worst = int(np.argmax(outside))
    if outside[worst] > OUTSIDE_TOLERANCE * size:
        raise RigInputError(
            f"{name}: the skeleton does not fit the mesh: joint {skeleton.names[worst]!r} lies "
            f"{outside[worst]:.3g} outside the mesh's bounding box, {outside[worst] / size:.0%} "
            f"of its longest side {size:.3g} (at most {OUTSIDE_TOLERANCE:.0%} is accepted; "
            "are the skeleton and the mesh in the same frame and units?)"
        )


@dataclass
class SkinMeshResult:
    """What :func:`skin_mesh` made.

    Attributes
    ----------
    character : Character
        The input mesh and skeleton, unchanged, with the predicted (V, J) weights.
    normalized : Character
        The same in the normalized frame (where the weights were predicted).
    transform : Similarity
        Input frame -> normalized frame.
    seconds : dict of str to float
        Wall-clock seconds of each stage of :data:`SKIN_STAGES`.
    source : str
        The input file, or ``"(mesh)"`` for a mesh passed in memory.
    skeleton_source : str
        Where the skeleton came from.
    """

    character: Character
    normalized: Character
    transform: Similarity
    seconds: dict
    source: str = "(mesh)"
    skeleton_source: str = "(skeleton)"

    def summary(self) -> str:
        """A few lines: mesh, skeleton and its source, influences per vertex, seconds."""
        ch, sk = self.character, self.character.skeleton
        per_vertex = (ch.weights >= INFLUENCE_THRESHOLD).sum(axis=1)
        influences = f"mean {per_vertex.mean():.2f}, max {per_vertex.max()}"
        tree = f"{sk.n_joints} joints, {sk.n_levels} levels, {len(sk.leaves)} leaves"
        return "\n".join(
            [
                f"skinned {self.source}: {ch.n_vertices} vertices, {len(ch.mesh.faces)} faces",
                f"  skeleton ({self.skeleton_source}): {tree}",
                f"  influences per vertex (weight >= {INFLUENCE_THRESHOLD}): {influences}",
                f"  {seconds_line(self.seconds)}",
            ]
        )


def skin_mesh(
    mesh_or_path,
    skeleton: Skeleton | None = None,
    *,
    rig=None,
    skinning=None,
    threads: int | None = 1,
    device: str = "cpu",
    progress: bool = True,
) -> SkinMeshResult:
    """Predict the skin weights of a mesh for a skeleton it already has.

    Parameters
    ----------
    mesh_or_path : trimesh.Trimesh or str or Path
        A mesh in memory (z up, any units; ``skeleton`` is then required), or a file for
        :func:`load_skeleton_input`.
    skeleton : Skeleton, optional
        The skeleton of a mesh passed in memory, in its frame.
    rig : str or Path, optional
        A file's RigNet rig_info (see :func:`load_skeleton_input`).
    skinning : SkinningModel or path, optional
        The skinning model, or its checkpoint folder (default: the shipped
        ``skinning_heat``, :data:`~.pipeline.DEFAULT_SKINNING`).
    threads : int or None
        torch CPU threads while skinning (restored afterwards); ``None`` keeps torch's.
    device : str
        Where a checkpoint loaded from a folder runs
        (:func:`autoconnect_lite.runs.devices.resolve_device`).
    progress : bool
        Show a tqdm bar over the stages.

    Returns
    -------
    SkinMeshResult
        ``.character`` keeps the input's vertices, faces and skeleton exactly.

    Raises
    ------
    RigInputError or CharacterFileError
        (both ``ValueError``) for an input that cannot be skinned, naming the problem.

    Explained in lesson 06.
    """
    in_memory = isinstance(mesh_or_path, trimesh.Trimesh)
    if in_memory and not isinstance(skeleton, Skeleton):
        raise RigInputError("a mesh passed in memory needs its skeleton (skeleton=...)")
    if not in_memory and not isinstance(mesh_or_path, (str, Path)):
        raise RigInputError(
            f"expected a mesh file path or a trimesh.Trimesh, got {type(mesh_or_path).__name__}"
        )
    if not in_memory and skeleton is not None:
        raise RigInputError("a skeleton passed in memory needs its mesh in memory too")
    source = "(mesh)" if in_memory else str(mesh_or_path)
    with timed_stages(SKIN_STAGES, "skin", threads, progress) as clock:
        model = skinning_model(skinning, resolve_device(device))
        clock.done("models")
        if in_memory:
            assert isinstance(skeleton, Skeleton)  # checked above
            given = SkeletonInput(mesh_or_path, skeleton, "given")
        else:
            given = load_skeleton_input(mesh_or_path, rig)
        clock.done("load")
        check_mesh(given.mesh, source)
        check_skeleton_fits(given.mesh, given.skeleton, source)
        clock.done("check")
        try:
            norm_mesh, norm_skeleton, transform = normalize(given.mesh, given.skeleton)
        except CharacterError as exc:
            raise RigInputError(f"{source}: {exc}") from None
        clock.done("normalize")
        weights = predict_weights(model, norm_mesh, norm_skeleton)
        clock.done("skinning")
        mesh = trimesh.Trimesh(
            np.array(given.mesh.vertices, dtype=np.float64),
            np.array(given.mesh.faces),
            process=False,
        )
        character = Character(mesh, given.skeleton, weights)
        normalized = Character(norm_mesh, norm_skeleton, weights)
        clock.done("output")
    return SkinMeshResult(character, normalized, transform, clock.seconds, source, given.source)


__all__ = [
    "OUTSIDE_TOLERANCE",
    "SKIN_STAGES",
    "SkeletonInput",
    "SkinMeshResult",
    "check_skeleton_fits",
    "load_skeleton_input",
    "skin_mesh",
]
