"""Rig any mesh: a mesh in, a skinned character out, in the mesh's own frame and units.

The stages of :func:`rig_mesh`, each timed (:attr:`RigResult.seconds`):

``models``
    Load the two checkpoints (unless models were passed in), so a wrong checkpoint is
    reported before any work on the mesh.
``load``
    Read the file with trimesh (``.obj .ply .stl .off .glb .gltf``). A scene is merged into
    one mesh with its node transforms applied; a rig or skin already in the file is ignored.
    glTF files are y up and are turned z up (DESIGN §1), as
    :func:`autoconnect_lite.io.load_character` does, so a saved ``.glb`` lines up with its
    input ``.glb``.
``prepare``
    Check the mesh (triangles, finite coordinates, non-zero extent and area), merge duplicate
    vertices, drop degenerate faces and vertices that no face uses, and decimate a mesh of
    more than ``max_vertices`` vertices with VTK's quadric decimation (through pyvista).
``normalize``
    :func:`autoconnect_lite.character.normalize`: the box centred at 0, longest side 1.
``points``
    ``n_points`` surface points with normals (:func:`autoconnect_lite.sample.shape_points`).
``candidates``
    N skeletons by grammar-constrained decoding (:func:`autoconnect_lite.sample.generate`):
    candidate 0 is the greedy one, the others are sampled at ``temperature`` with nucleus
    ``top_p``. Constrained decoding makes every finished sequence a connected tree.
``choose``
    No ground truth exists at inference, so the model judges its own candidates: each gets
    its mean log-probability per token
    (:func:`autoconnect_lite.likelihood.sequence_log_likelihoods` with ``per_token=True``)
    and the highest wins. The mean, not the sum, because a sum of log-probabilities falls
    with every token written and would always prefer the skeleton with the fewest joints.
``skinning``
    Geodesic-aware skin weights from a skinning checkpoint
    (:func:`autoconnect_lite.skinning.compute_features` and
    :meth:`autoconnect_lite.skinning.SkinningModel.predict`), in the normalized frame.
``output``
    The joints mapped back with the inverse similarity; the mesh keeps its own prepared
    vertices, so the character is in the input's frame and units.

Explained in lesson 06.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import trimesh
from tqdm.auto import tqdm

from .character import Character, CharacterError, Similarity, normalize
from .skeleton import Skeleton

#: File suffixes :func:`load_mesh` reads (through trimesh).
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
#: Meshes with more vertices than this are decimated before rigging (the skinning features
#: cost time and memory in proportion to vertices x joints).
MAX_VERTICES = 20_000
#: The stages of :func:`rig_mesh`, in order.
STAGES = ("models", "load", "prepare", "normalize", "points", "candidates", "choose",
          "skinning", "output")


class RigInputError(ValueError):
    """A mesh that cannot be rigged: the message names the input and what is wrong."""


@dataclass(frozen=True)
class RigOptions:
    """How :func:`rig_mesh` rigs a mesh.

    Attributes
    ----------
    candidates : int
        Skeletons generated; candidate 0 is greedy, the rest are sampled.
    seed : int
        Seed of the surface points and of the sampling.
    temperature : float
        Sampling temperature of candidates 1 ... N-1 (> 0).
    top_p : float
        Nucleus of candidates 1 ... N-1, in (0, 1].
    max_vertices : int
        Decimate meshes with more vertices than this.
    threads : int or None
        torch CPU threads while rigging (restored afterwards); ``None`` keeps torch's own
        setting. The networks are small: on a busy 2-core machine one thread is fastest
        (the skinning network took 1.5 s on one thread against 3.3-4.3 s on two, for 9.7k
        vertices and 61 joints).
    """

    candidates: int = 4
    seed: int = 0
    temperature: float = 1.0
    top_p: float = 0.95
    max_vertices: int = MAX_VERTICES
    threads: int | None = 1

    def __post_init__(self):
        if int(self.candidates) != self.candidates or self.candidates < 1:
            raise ValueError(f"candidates must be a whole number >= 1, got {self.candidates}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be a whole number >= 0, got {self.seed}")
        if not (np.isfinite(self.temperature) and self.temperature > 0):
            raise ValueError(f"temperature must be > 0, got {self.temperature}")
        if not 0 < self.top_p <= 1:
            raise ValueError(f"top_p must be in (0, 1], got {self.top_p}")
        if int(self.max_vertices) != self.max_vertices or self.max_vertices < 100:
            raise ValueError(f"max_vertices must be a whole number >= 100, got {self.max_vertices}")
        if self.threads is not None and (int(self.threads) != self.threads or self.threads < 1):
            raise ValueError(f"threads must be a whole number >= 1 or None, got {self.threads}")


@dataclass
class RigResult:
    """What :func:`rig_mesh` made.

    Attributes
    ----------
    character : Character
        The rigged character in the input's own frame and units (z up; a glTF input's
        y-up coordinates are turned z up as on loading, DESIGN §1).
    normalized : Character
        The same character in the normalized frame (where metrics are computed).
    transform : Similarity
        Input frame -> normalized frame.
    chosen : int
        Index of the chosen candidate.
    candidates : list of Skeleton or None
        Every candidate's skeleton (normalized frame); ``None`` where the sequence did not
        decode (it never closed within the length limit).
    tokens : list of list of int
        Every candidate's token sequence (BOS ... EOS).
    log_likelihoods : (N,) float64 array
        Each candidate's mean log-probability per token (``-inf`` for undecodable ones).
    seconds : dict of str to float
        Wall-clock seconds of each stage of :data:`STAGES`.
    notes : list of str
        What preparation changed (merged vertices, decimation).
    source : str
        The input file, or ``"(mesh)"`` for a mesh passed in memory.
    """

    character: Character
    normalized: Character
    transform: Similarity
    chosen: int
    candidates: list
    tokens: list
    log_likelihoods: np.ndarray
    seconds: dict
    notes: list = field(default_factory=list)
    source: str = "(mesh)"

    @property
    def skeleton(self) -> Skeleton:
        """The chosen skeleton in the input's frame."""
        return self.character.skeleton

    @property
    def total_seconds(self) -> float:
        return float(sum(self.seconds.values()))

    def summary(self) -> str:
        """A few lines: mesh, skeleton (joints, levels), the candidates, seconds per stage."""
        ch, sk = self.character, self.character.skeleton
        lines = [f"rigged {self.source}: {ch.n_vertices} vertices, {len(ch.mesh.faces)} faces"]
        lines += [f"  note: {n}" for n in self.notes]
        lines.append(f"  skeleton: {sk.n_joints} joints, {sk.n_levels} levels, "
                     f"{len(sk.leaves)} leaves")
        scores = ", ".join(
            ("-" if not np.isfinite(s) else f"{s:.3f}") + ("*" if k == self.chosen else "")
            for k, s in enumerate(self.log_likelihoods))
        lines.append(f"  candidates: {len(self.candidates)}, mean log-prob per token "
                     f"[{scores}] (* chosen, candidate {self.chosen})")
        stages = ", ".join(f"{k} {v:.2f}" for k, v in self.seconds.items())
        lines.append(f"  seconds: {stages}; total {self.total_seconds:.2f}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------- load / prepare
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
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise RigInputError(f"{path}: unsupported mesh format {suffix or '(no suffix)'!r}: "
                            f"use one of {', '.join(MESH_SUFFIXES)}")
    if not path.exists():
        raise RigInputError(f"{path}: no such file")
    if not path.is_file():
        raise RigInputError(f"{path}: not a file")
    try:
        loaded = trimesh.load(path, process=False)
    except Exception as exc:  # trimesh raises many kinds for corrupt files
        raise RigInputError(f"{path}: cannot read it as {suffix[1:].upper()} "
                            f"({type(exc).__name__}: {exc})") from None
    if isinstance(loaded, trimesh.Scene):
        meshes = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh) and len(g.faces)]
        mesh = trimesh.util.concatenate(meshes) if meshes else None
    else:
        mesh = loaded if isinstance(loaded, trimesh.Trimesh) else None
    if mesh is None or len(mesh.faces) == 0:
        raise RigInputError(f"{path}: the file holds no triangles (an empty file, points or "
                            "lines only?)")
    mesh = trimesh.Trimesh(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces),
                           process=False)
    if suffix in (".glb", ".gltf"):
        from .io.frame import gltf_to_z_up

        mesh = trimesh.Trimesh(gltf_to_z_up(mesh.vertices), mesh.faces, process=False)
    return mesh


def prepare_mesh(mesh: trimesh.Trimesh, max_vertices: int = MAX_VERTICES,
                 name: str = "mesh") -> tuple[trimesh.Trimesh, list[str]]:
    """Check and clean a mesh for rigging; decimate it above ``max_vertices`` vertices.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles, any frame and units.
    max_vertices : int
        Quadric decimation (VTK, through pyvista) brings larger meshes to at most this.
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
        No triangles, faces indexing missing vertices, non-finite coordinates, zero extent
        or zero area.
    """
    if not isinstance(mesh, trimesh.Trimesh):
        raise RigInputError(f"{name}: expected a trimesh.Trimesh, got {type(mesh).__name__}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    if len(vertices) == 0 or faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise RigInputError(f"{name}: the mesh has no triangles ({len(vertices)} vertices, "
                            f"{len(faces)} faces)")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise RigInputError(f"{name}: a face uses vertex {int(faces.max())} but the mesh has "
                            f"{len(vertices)} vertices")
    bad = np.flatnonzero(~np.isfinite(vertices).all(axis=1))
    if len(bad):
        raise RigInputError(f"{name}: vertex {bad[0]} has a non-finite coordinate "
                            f"({vertices[bad[0]].tolist()}; {len(bad)} such vertices)")
    used = vertices[np.unique(faces)]
    extent = float((used.max(axis=0) - used.min(axis=0)).max())
    if not extent > 0:
        raise RigInputError(f"{name}: degenerate mesh: all its vertices coincide (zero extent)")
    n_in = len(vertices)
    out = trimesh.Trimesh(vertices, faces, process=False)
    out.merge_vertices()
    out.update_faces(out.nondegenerate_faces(height=extent * 1e-9))
    if len(out.faces) == 0 or not out.area > 0:
        raise RigInputError(f"{name}: degenerate mesh: every triangle has zero area")
    out.remove_unreferenced_vertices()
    notes = []
    if len(out.vertices) != n_in:
        notes.append(f"{n_in} vertices -> {len(out.vertices)} after merging duplicates and "
                     "dropping unused ones")
    if len(out.vertices) > max_vertices:
        before = len(out.vertices)
        out = decimate(out, max_vertices)
        notes.append(f"decimated {before} -> {len(out.vertices)} vertices "
                     f"(the limit is {max_vertices}; raise it with max_vertices)")
    return out, notes


def decimate(mesh: trimesh.Trimesh, max_vertices: int) -> trimesh.Trimesh:
    """Quadric decimation (``vtkQuadricDecimation`` via pyvista) to at most ``max_vertices``.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V > max_vertices vertices.
    max_vertices : int

    Returns
    -------
    trimesh.Trimesh
        At most ``max_vertices`` vertices, shape and volume kept as far as possible.

    Raises
    ------
    RigInputError
        When decimation cannot reach the limit.
    """
    import pyvista as pv

    current = mesh
    for _ in range(4):  # the vertex count after decimation is close to, not at, the target
        n_v = len(current.vertices)
        if n_v <= max_vertices:
            return current
        reduction = min(1.0 - 0.97 * max_vertices / n_v, 0.999)
        poly = pv.PolyData.from_regular_faces(np.asarray(current.vertices),
                                              np.asarray(current.faces))
        small = poly.decimate(reduction, volume_preservation=True).triangulate().clean()
        if small.n_points == 0 or small.n_cells == 0:
            break
        current = trimesh.Trimesh(np.asarray(small.points, dtype=np.float64),
                                  small.regular_faces, process=False)
        current.remove_unreferenced_vertices()
    if len(current.vertices) <= max_vertices:
        return current
    raise RigInputError(f"mesh of {len(mesh.vertices)} vertices: decimation could not bring it "
                        f"under the limit of {max_vertices} vertices")


# ---------------------------------------------------------------------------- models
def _rigformer(model):
    from .model import load_checkpoint
    from .paths import checkpoint_dir

    if model is None:
        return load_checkpoint(checkpoint_dir("rigformer"))
    if isinstance(model, (str, Path)):
        return load_checkpoint(Path(model))
    return model


def _skinning(model):
    from .paths import checkpoint_dir
    from .skinning import load_checkpoint

    if model is None:
        return load_checkpoint(checkpoint_dir("skinning"))
    if isinstance(model, (str, Path)):
        return load_checkpoint(Path(model))
    return model


# ---------------------------------------------------------------------------- stages
def choose_candidate(model, points: np.ndarray, token_lists, skeletons) -> tuple[int, np.ndarray]:
    """The candidate the model itself finds most likely.

    Parameters
    ----------
    model : RigFormer
    points : (N, 6) float array
        The shape condition the candidates were generated from.
    token_lists : list of K token sequences (BOS ... EOS)
    skeletons : list of K Skeleton or None
        Their decodings; ``None`` candidates are never chosen.

    Returns
    -------
    chosen : int
        Index of the highest mean log-probability per token among decodable candidates.
    scores : (K,) float64 array
        Mean log-probability per token (``-inf`` where the skeleton is ``None``).

    Raises
    ------
    RuntimeError
        When no candidate decodes to a skeleton.

    Explained in lesson 06.
    """
    from .likelihood import sequence_log_likelihoods

    scores = np.asarray(sequence_log_likelihoods(model, points, token_lists, per_token=True),
                        dtype=np.float64)
    scores[[s is None for s in skeletons]] = -np.inf
    if not np.isfinite(scores).any():
        raise RuntimeError(f"none of the {len(skeletons)} candidates is a valid skeleton "
                           "(they never closed within the model's length limit)")
    return int(np.argmax(scores)), scores


def predict_weights(skinning_model, mesh: trimesh.Trimesh, skeleton: Skeleton) -> np.ndarray:
    """Skin weights of a normalized mesh for a normalized skeleton.

    Parameters
    ----------
    skinning_model : SkinningModel
    mesh : trimesh.Trimesh
        V vertices, normalized frame.
    skeleton : Skeleton
        J joints, normalized frame.

    Returns
    -------
    (V, J) float64 array: non-negative rows summing to 1 (DESIGN §7).

    Explained in lesson 06.
    """
    from .skinning import compute_features

    # compute_features reads only the mesh and the skeleton of a Character: the uniform
    # weights are there to make a valid Character, never to be used.
    n_j = skeleton.n_joints
    unskinned = Character(mesh, skeleton, np.full((len(mesh.vertices), n_j), 1.0 / n_j))
    features = compute_features(unskinned, skinning_model.config.resolution)
    weights, _ = skinning_model.predict(features)
    return np.asarray(weights, dtype=np.float64)


def rig_mesh(mesh_or_path, options: RigOptions | None = None, *, rigformer=None, skinning=None,
             progress: bool = True, **overrides) -> RigResult:
    """Rig a mesh end to end: skeleton candidates, the model's choice, skin weights.

    Parameters
    ----------
    mesh_or_path : trimesh.Trimesh or str or Path
        A mesh in memory (taken as z up, any units) or a file of :data:`MESH_SUFFIXES`.
    options : RigOptions, optional
        Candidates, seed, sampling and vertex limit; keyword ``overrides`` replace fields
        (``rig_mesh(path, candidates=8)``).
    rigformer : RigFormer or path, optional
        The skeleton model, or its checkpoint folder (default: the shipped ``rigformer``).
    skinning : SkinningModel or path, optional
        The skinning model, or its checkpoint folder (default: the shipped ``skinning``).
    progress : bool
        Show a tqdm bar over the stages.

    Returns
    -------
    RigResult
        ``.character`` in the input's frame and units; ``.summary()`` describes the run.

    Raises
    ------
    RigInputError
        (a ``ValueError``) for a file or mesh that cannot be rigged, naming the problem.

    Explained in lesson 06.
    """
    from .data import make_tokenizer
    from .sample import SamplingOptions, decode_prediction, generate, shape_points

    options = dataclasses.replace(options or RigOptions(), **overrides)
    source = "(mesh)" if isinstance(mesh_or_path, trimesh.Trimesh) else str(mesh_or_path)
    seconds: dict[str, float] = {}
    bar = tqdm(total=len(STAGES), desc="rig", disable=not progress, leave=False)
    clock = [time.perf_counter()]

    def done(stage: str) -> None:
        now = time.perf_counter()
        seconds[stage] = now - clock[0]
        clock[0] = now
        bar.update(1)
        if len(seconds) < len(STAGES):
            bar.set_postfix_str(STAGES[len(seconds)])

    old_threads = torch.get_num_threads()
    try:
        if options.threads is not None:
            torch.set_num_threads(int(options.threads))
        bar.set_postfix_str(STAGES[0])
        model, skin_model = _rigformer(rigformer), _skinning(skinning)
        done("models")
        if isinstance(mesh_or_path, trimesh.Trimesh):
            raw = mesh_or_path
        elif isinstance(mesh_or_path, (str, Path)):
            raw = load_mesh(mesh_or_path)
        else:
            raise RigInputError(f"expected a mesh file path or a trimesh.Trimesh, got "
                                f"{type(mesh_or_path).__name__}")
        done("load")
        mesh, notes = prepare_mesh(raw, options.max_vertices, name=source)
        done("prepare")
        try:
            norm_mesh, _, transform = normalize(mesh)
        except CharacterError as exc:
            raise RigInputError(f"{source}: {exc}") from None
        done("normalize")
        points = shape_points(norm_mesh, model.config.n_points, options.seed)
        done("points")
        seqs = generate(model, points, 1, SamplingOptions(temperature=0.0))
        if options.candidates > 1:
            sampled = SamplingOptions(temperature=options.temperature, top_p=options.top_p)
            seqs += generate(model, points, options.candidates - 1, sampled, seed=options.seed)
        tokenizer = make_tokenizer(model.config.tokenizer, model.config.bits)
        skeletons = [decode_prediction(s, tokenizer).skeleton for s in seqs]
        done("candidates")
        chosen, scores = choose_candidate(model, points, seqs, skeletons)
        norm_skeleton = skeletons[chosen]
        done("choose")
        weights = predict_weights(skin_model, norm_mesh, norm_skeleton)
        done("skinning")
        normalized = Character(norm_mesh, norm_skeleton, weights)
        skeleton = norm_skeleton.with_joints(transform.invert(norm_skeleton.joints))
        character = Character(mesh, skeleton, weights)
        done("output")
    finally:
        torch.set_num_threads(old_threads)
        bar.close()
    return RigResult(character, normalized, transform, chosen, skeletons, seqs, scores, seconds,
                     notes, source)


__all__ = [
    "MAX_VERTICES",
    "MESH_SUFFIXES",
    "STAGES",
    "RigInputError",
    "RigOptions",
    "RigResult",
    "choose_candidate",
    "decimate",
    "load_mesh",
    "predict_weights",
    "prepare_mesh",
    "rig_mesh",
]
