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
    ``n_points`` surface points with normals (:func:`autoconnect_lite.pretrain.sample.shape_points`).
``candidates``
    With ``facing="search"`` first the quarter turn about z whose greedy skeleton is most
    likely (:mod:`.facing`); the mesh and its points are rigged in that turn and every
    skeleton is turned back at the end. Then N skeletons by grammar-constrained decoding (:func:`autoconnect_lite.pretrain.sample.generate`):
    candidate 0 is the greedy one, the others are sampled at ``temperature`` with nucleus
    ``top_p``. Constrained decoding makes every finished sequence a connected tree.
``choose``
    No ground truth exists at inference, so the model judges its own candidates
    (:func:`autoconnect_lite.pretrain.sample.choose_candidate`). With ``chooser="likelihood"``
    each gets its mean log-probability per token
    (:func:`autoconnect_lite.model.likelihood.sequence_log_likelihoods` with ``per_token=True``)
    and the highest wins. The mean, not the sum, because a sum of log-probabilities falls
    with every token written and would always prefer the skeleton with the fewest joints.
    With ``chooser="implicit_reward"`` a DPO-trained model ranks them by DPO's implicit
    reward, ``log pi(y) - log pi_ref(y)`` against the checkpoint it was post-trained from.
    With ``chooser="medial"`` the mesh judges them: the candidate whose bones follow the
    middle of the body most closely wins (:mod:`autoconnect_lite.scoring.medial`: midpoints
    of inward rays from the surface, and the mean distance both ways between them and the
    bones).
``refine``
    Joint placement that respects the surface (:func:`autoconnect_lite.pretrain.refine.refine_skeleton`):
    with ``refine="center"`` each joint of the chosen skeleton first moves across its bone
    to the middle of the limb's cross-section (repeated until no joint moves), then, as
    with ``refine="snap"``, each joint that lies outside the mesh or near its surface moves
    to the deepest point inside within 4.5 % of the character's size; ``"learned"`` (the
    default) adds, after the centring, the offset a small network reads from the surface
    points around each joint (the refiner trained on this RigFormer's errors,
    :func:`autoconnect_lite.pretrain.joint_refiner.refiner_for`), then snaps again. The
    tree is kept. ``"none"`` keeps the model's joints.
``skinning``
    Geodesic-aware skin weights from a skinning checkpoint
    (:func:`autoconnect_lite.skinning.predict_weights`), in the normalized frame.
``output``
    The joints mapped back with the inverse similarity; the mesh keeps its own prepared
    vertices, so the character is in the input's frame and units.

Explained in lesson 06.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
import trimesh

from ..character import Character, CharacterError, Similarity, normalize
from ..model import dpo_reference
from ..model import load_checkpoint as load_rigformer
from ..model.config import STANDARD_DENSITY, density_index
from ..paths import checkpoint_dir
from ..pretrain.joint_refiner import refiner_for
from ..pretrain.refine import REFINEMENTS, refine_skeleton
from ..pretrain.sample import (
    CHOOSERS,
    SamplingOptions,
    choose_candidate,
    decode_prediction,
    generate,
    shape_points,
)
from ..runs.devices import resolve_device
from ..scoring.medial import medial_points
from ..skeleton import Skeleton
from ..skinning import load_skinning_model as load_skinning
from ..skinning import predict_weights
from ..skinning.features import check_end_joints
from ..tokenizer import make_tokenizer
from .facing import check_facing, most_likely_turn, turn_mesh, turn_points, turn_skeleton
from .mesh import MAX_VERTICES, RigInputError, load_mesh, prepare_mesh
from .stages import seconds_line, timed_stages

if TYPE_CHECKING:
    from .naming import Naming

#: The stages of :func:`rig_mesh`, in order.
RIG_STAGES = (
    "models",
    "load",
    "prepare",
    "normalize",
    "points",
    "candidates",
    "choose",
    "refine",
    "skinning",
    "output",
)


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
    device : str
        Where the networks run: ``auto``, ``cpu``, ``cuda``, ``cuda:N`` or ``mps``
        (:func:`autoconnect_lite.runs.devices.resolve_device`), for the checkpoints loaded from
        folders; models passed in as objects run where they already are.
    end_joints : str
        ``keep`` the chosen skeleton's end joints (the zoo's convention: each chain ends in a
        tip joint that moves nothing), or ``drop`` them before skinning
        (:meth:`~autoconnect_lite.skeleton.Skeleton.without_end_joints`), as artists' rigs
        for game engines usually end: at the head, hand and foot, each moving the part
        beyond it.
    refine : str
        The joint refinement after the choice (:data:`~autoconnect_lite.pretrain.refine.REFINEMENTS`):
        ``learned`` (the default: the centring, the offsets of the model's refiner, the snap),
        ``center``, ``snap`` or ``none``.
    chooser : str
        How one candidate is kept (:data:`~autoconnect_lite.pretrain.sample.CHOOSERS`):
        ``likelihood``, ``implicit_reward`` (a DPO checkpoint against its reference) or
        ``medial`` (the bones closest to the mesh's medial axis).
    facing : str
        ``given`` (the default): the mesh is read as it comes, which suits a character that
        stands z up and faces −y as the zoo's do (a glTF file does once loaded);
        ``search``: the four quarter turns about z are tried and the most likely kept
        (:func:`~.facing.most_likely_turn`), for a mesh of unknown orientation.
    density : str
        The joint density asked for (:data:`~autoconnect_lite.model.config.DENSITIES`):
        ``standard``, or ``coarse`` (thinned spines, necks, tails, bodies and tentacles) and
        ``digits`` (with fingers and toes) from a RigFormer with a density condition
        (:data:`DENSITY_RIGFORMER`).
    """

    candidates: int = 4
    seed: int = 0
    temperature: float = 1.0
    top_p: float = 0.95
    max_vertices: int = MAX_VERTICES
    threads: int | None = 1
    device: str = "cpu"
    end_joints: str = "keep"
    refine: str = "learned"
    chooser: str = "likelihood"
    facing: str = "given"
    density: str = "standard"

    def __post_init__(self):
        if int(self.candidates) != self.candidates or self.candidates < 1:
            raise ValueError(f"candidates must be a whole number >= 1, got {self.candidates}")
        if self.chooser not in CHOOSERS:
            raise ValueError(f"chooser must be one of {CHOOSERS}, got {self.chooser!r}")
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
        check_end_joints(self.end_joints)
        check_facing(self.facing)
        if self.refine not in REFINEMENTS:
            raise ValueError(f"refine must be one of {REFINEMENTS}, got {self.refine!r}")
        density_index(self.density)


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
        Every candidate's token sequence (BOS ... EOS), as the model wrote it: in the turn
        it was read in when ``facing="search"`` turned the mesh (a note says which).
    log_likelihoods : (N,) float64 array
        Each candidate's score under the chooser, the highest kept (``-inf`` for undecodable
        ones): its mean log-probability per token (``likelihood``), its implicit reward
        (``implicit_reward``), or minus its medial distance (``medial``).
    seconds : dict of str to float
        Wall-clock seconds of each stage of :data:`RIG_STAGES`.
    notes : list of str
        What preparation changed (merged vertices, decimation), and the turn a
        ``facing="search"`` rig was made in.
    source : str
        The input file, or ``"(mesh)"`` for a mesh passed in memory.
    chooser : str
        The chooser that kept one candidate (:attr:`RigOptions.chooser`).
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
    chooser: str = "likelihood"

    @property
    def skeleton(self) -> Skeleton:
        """The chosen skeleton in the input's frame."""
        return self.character.skeleton

    @property
    def total_seconds(self) -> float:
        return float(sum(self.seconds.values()))

    def named(self, scheme: str = "humanoid") -> Naming:
        """The rig's skeleton with joint names (:func:`~autoconnect_lite.rigging.naming.name_skeleton`
        under ``scheme``), the map chosen on the model's own joints.

        The refinement moves each joint by itself and can break the mirror symmetry of a pair
        of limbs that the naming looks for (an upper arm pulled towards its shoulder), but it
        never changes the tree; so the map is read from the chosen candidate as the model wrote
        it, and its names go to the refined joints.

        Returns
        -------
        Naming
            Its ``skeleton`` is :attr:`skeleton` (input frame, refined joints) with the names.
        """
        from .naming import Naming, name_skeleton

        own = self.candidates[self.chosen]
        if own.n_joints != self.skeleton.n_joints:  # the rig dropped its end joints
            own = own.without_end_joints()
        naming = name_skeleton(own, scheme)
        named = naming.skeleton.with_joints(self.skeleton.joints)  # the same tree, refined
        return Naming(named, naming.bone_map, naming.note)

    def summary(self) -> str:
        """A few lines: mesh, skeleton (joints, levels), the candidates, seconds per stage."""
        ch, sk = self.character, self.character.skeleton
        lines = [f"rigged {self.source}: {ch.n_vertices} vertices, {len(ch.mesh.faces)} faces"]
        lines += [f"  note: {n}" for n in self.notes]
        lines.append(
            f"  skeleton: {sk.n_joints} joints, {sk.n_levels} levels, {len(sk.leaves)} leaves"
        )
        scores = ", ".join(
            ("-" if not np.isfinite(s) else f"{s:.3f}") + ("*" if k == self.chosen else "")
            for k, s in enumerate(self.log_likelihoods)
        )
        score = {"implicit_reward": "implicit reward", "medial": "minus medial distance"}
        lines.append(
            f"  candidates: {len(self.candidates)}, "
            f"{score.get(self.chooser, 'mean log-prob per token')} "
            f"[{scores}] (* chosen, candidate {self.chosen})"
        )
        lines.append(f"  {seconds_line(self.seconds)}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------- models
def _reference(options: RigOptions, rigformer, reference, device: torch.device):
    """The DPO reference model the implicit-reward chooser needs (None for ``likelihood``)."""
    if options.chooser != "implicit_reward":
        return None
    if reference is None:
        if rigformer is not None and not isinstance(rigformer, (str, Path)):
            raise ValueError(
                "chooser implicit_reward with a RigFormer passed as a model needs reference= "
                "(the model it was DPO-trained from)"
            )
        reference = dpo_reference(rigformer or checkpoint_dir(default_rigformer(options.density)))
    return _rigformer(reference, device)


#: The shipped RigFormer that ``rig``, ``evaluate-rig`` and ``train-dpo`` use at the standard
#: density unless given another: ``rigformer``'s recipe trained on top of the pre-trained
#: shape encoder (closer joints than ``rigformer`` on the test split and on the real
#: characters, far fewer of them outside the mesh: its README).
DEFAULT_RIGFORMER = "rigformer_shape"
#: The shipped RigFormer with a density condition, which ``rig`` uses for a density other
#: than ``standard`` unless given another checkpoint: :data:`DEFAULT_RIGFORMER` warm-started
#: with the condition (its README; ``rigformer_density``, the same from ``rigformer``, was
#: the first).
DENSITY_RIGFORMER = "rigformer_shape_density"


def default_rigformer(density: str = "standard") -> str:
    """The shipped checkpoint that rigs at a joint density unless another is given:
    :data:`DEFAULT_RIGFORMER` at the standard density (better there than the density model,
    which saw fewer standard characters), :data:`DENSITY_RIGFORMER` for ``coarse`` and
    ``digits``."""
    standard = density_index(density) == STANDARD_DENSITY
    return DEFAULT_RIGFORMER if standard else DENSITY_RIGFORMER


def _rigformer(model, device: torch.device, density: str = "standard"):
    if model is None:
        return load_rigformer(checkpoint_dir(default_rigformer(density)), device=device)
    if isinstance(model, (str, Path)):
        return load_rigformer(Path(model), device=device)
    return model


#: The shipped skinning checkpoint that ``rig`` and ``skin`` use unless given another: the
#: geodesic selection with the bone-heat prior (closer to the artists' weights of the real
#: rigs than Blender's Automatic Weights, and to the zoo's than ``skinning``).
DEFAULT_SKINNING = "skinning_heat"


def skinning_model(model, device: torch.device):
    """A skinning model: ``model`` itself, or loaded from a checkpoint folder (a path), or
    the shipped :data:`DEFAULT_SKINNING` checkpoint (``None``), on ``device``."""
    if model is None:
        return load_skinning(checkpoint_dir(DEFAULT_SKINNING), device=device)
    if isinstance(model, (str, Path)):
        return load_skinning(Path(model), device=device)
    return model


# ---------------------------------------------------------------------------- stages


def rig_mesh(
    mesh_or_path,
    options: RigOptions | None = None,
    *,
    rigformer=None,
    skinning=None,
    reference=None,
    progress: bool = True,
    path_lengths=None,
    **overrides,
) -> RigResult:
    """Rig a mesh end to end: skeleton candidates, the model's choice, skin weights.

    Parameters
    ----------
    mesh_or_path : trimesh.Trimesh or str or Path
        A mesh in memory (taken as z up, any units) or a file of :data:`MESH_SUFFIXES`.
    options : RigOptions, optional
        Candidates, seed, sampling and vertex limit; keyword ``overrides`` replace fields
        (``rig_mesh(path, candidates=8)``).
    rigformer : RigFormer or path, optional
        The skeleton model, or its checkpoint folder (default: the shipped
        :data:`DEFAULT_RIGFORMER`, or :data:`DENSITY_RIGFORMER` for a density other than
        ``standard``).
    skinning : SkinningModel or path, optional
        The skinning model, or its checkpoint folder (default: the shipped
        :data:`DEFAULT_SKINNING`).
    reference : RigFormer or path, optional
        The DPO reference for ``chooser="implicit_reward"`` (default: the one the RigFormer
        checkpoint's config names, :func:`autoconnect_lite.model.dpo_reference`).
    progress : bool
        Show a tqdm bar over the stages.
    path_lengths : callable, optional
        The volumetric distance's shortest paths inside the solid for the skinning, in place
        of :func:`autoconnect_lite.skinning.geodesic.solid_distances` (lesson 06 rigs its
        creature with the student's).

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
    options = dataclasses.replace(options or RigOptions(), **overrides)
    source = "(mesh)" if isinstance(mesh_or_path, trimesh.Trimesh) else str(mesh_or_path)
    with timed_stages(RIG_STAGES, "rig", options.threads, progress) as clock:
        device = resolve_device(options.device)
        model = _rigformer(rigformer, device, options.density)
        skin_model = skinning_model(skinning, device)
        ref_model = _reference(options, rigformer, reference, device)
        clock.done("models")
        if isinstance(mesh_or_path, trimesh.Trimesh):
            raw = mesh_or_path
        elif isinstance(mesh_or_path, (str, Path)):
            raw = load_mesh(mesh_or_path)
        else:
            raise RigInputError(
                f"expected a mesh file path or a trimesh.Trimesh, got {type(mesh_or_path).__name__}"
            )
        clock.done("load")
        mesh, notes = prepare_mesh(raw, options.max_vertices, name=source)
        clock.done("prepare")
        try:
            norm_mesh, _, transform = normalize(mesh)
        except CharacterError as exc:
            raise RigInputError(f"{source}: {exc}") from None
        clock.done("normalize")
        points = shape_points(norm_mesh, model.config.n_points, options.seed)
        clock.done("points")
        turn, work_mesh = 0, norm_mesh  # the mesh as rigged: turned when the search says so
        if options.facing == "search":
            turn, firsts, _ = most_likely_turn(model, points, options.density)
            seqs = [firsts[turn]]
            if turn:
                points, work_mesh = turn_points(points, turn), turn_mesh(norm_mesh, turn)
                notes.append(f"rigged turned {90 * turn} degrees about z (--facing search)")
        else:
            seqs = generate(
                model, points, 1, SamplingOptions(temperature=0.0, density=options.density)
            )
        if options.candidates > 1:
            sampled = SamplingOptions(
                temperature=options.temperature, top_p=options.top_p, density=options.density
            )
            seqs += generate(model, points, options.candidates - 1, sampled, seed=options.seed)
        tokenizer = make_tokenizer(model.config.tokenizer, model.config.bits)
        skeletons = [decode_prediction(s, tokenizer).skeleton for s in seqs]
        clock.done("candidates")
        axis = medial_points(work_mesh) if options.chooser == "medial" else None
        chosen, scores = choose_candidate(
            model, points, seqs, skeletons, ref_model, density=options.density, medial=axis
        )
        norm_skeleton = skeletons[chosen]
        assert norm_skeleton is not None  # choose_candidate never picks an invalid one
        clock.done("choose")
        # refined with its tips, as the refiner was trained (the zoo's skeletons have them)
        refiner = refiner_for(model) if options.refine == "learned" else None
        norm_skeleton = refine_skeleton(norm_skeleton, work_mesh, options.refine, points, refiner)
        if options.end_joints == "drop":
            norm_skeleton = norm_skeleton.without_end_joints()
        clock.done("refine")
        weights = predict_weights(skin_model, work_mesh, norm_skeleton, path_lengths)
        clock.done("skinning")
        if turn:  # back into the mesh's own orientation (the weights follow their vertices)
            norm_skeleton = turn_skeleton(norm_skeleton, -turn)
            skeletons = [None if s is None else turn_skeleton(s, -turn) for s in skeletons]
        normalized = Character(norm_mesh, norm_skeleton, weights)
        skeleton = norm_skeleton.with_joints(transform.invert(norm_skeleton.joints))
        character = Character(mesh, skeleton, weights)
        clock.done("output")
    return RigResult(
        character,
        normalized,
        transform,
        chosen,
        skeletons,
        seqs,
        scores,
        clock.seconds,
        notes,
        source,
        options.chooser,
    )


__all__ = [
    "DEFAULT_SKINNING",
    "DENSITY_RIGFORMER",
    "RIG_STAGES",
    "RigOptions",
    "RigResult",
    "choose_candidate",
    "default_rigformer",
    "predict_weights",
    "rig_mesh",
    "skinning_model",
]
