"""The rigger on real characters: rig the bare mesh of each real rig, score the skeleton
against the artist's (``evaluate-rig --real-rigs``; lessons 06 and 07).

For every rigged glTF file: load it (:func:`autoconnect_lite.io.load_character`: the skinned
mesh and the artist's deforming joints), throw the rig away and rig the mesh with
:func:`~.pipeline.rig_mesh`, as a user would; then move the artist's joints into the same
normalized frame (the similarity ``rig_mesh`` used) and score the chosen skeleton with the
DESIGN §4–§5 metrics (:func:`~autoconnect_lite.scoring.reports.skeleton_report_row`). Each
row also holds both joint counts, since an artist's rig and the zoo's conventions differ
most in how many joints they spend (fingers, props, spine).

**Both skeletons in one convention.** A RigFormer ends every chain in a tip joint (the crown
of the head, a toe tip), as the zoo's skeletons do; the artist's skeleton, as the loader reads
it, holds only joints that carry weight, so its chains stop one joint earlier, at the head,
hand or foot (:mod:`autoconnect_lite.io.gltf_load`). Scored as written, every tip would count
as an extra joint and pull the chamfer distances towards joints the artist's file never had.
So the prediction is scored without its end joints (:meth:`Skeleton.without_end_joints`) unless
the reference keeps weightless leaves itself (a file this course wrote, whose skin declares its
complete skeleton) or the rig dropped them already (``RigOptions(end_joints="drop")``); each row
says how many tips were left out (``tip_joints``). Nothing changes in what ``rig`` writes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..character import Character
from ..io import load_character
from ..paths import RIGGED_CHARACTERS
from ..scoring.reports import Report, skeleton_report_row
from ..scoring.surface import SurfaceField, outside_rate
from ..skeleton import Skeleton
from ..skinning.features import check_end_joints
from .pipeline import RigOptions, RigResult, rig_mesh


@dataclass(frozen=True)
class RealRigResult:
    """One real character, rigged from its bare mesh.

    Attributes
    ----------
    own : Character
        The file as its artist made it (its frame and units).
    rigged : RigResult
        What :func:`~.pipeline.rig_mesh` made of the mesh alone.
    artist : Skeleton
        The artist's deforming joints in ``rigged``'s normalized frame (J_artist joints).
    scored : Skeleton
        The rig's skeleton in the artist's convention (:func:`scored_skeleton`), as it is
        scored: ``rigged``'s normalized skeleton, its tip joints left out where the artist's
        rig has none.
    """

    own: Character
    rigged: RigResult
    artist: Skeleton
    scored: Skeleton

    @property
    def joint_ratio(self) -> float:
        """Scored predicted joints over the artist's."""
        return self.scored.n_joints / self.artist.n_joints

    @property
    def tip_joints(self) -> int:
        """End joints of the rig left out of the score (0 when the convention keeps them)."""
        return self.rigged.normalized.skeleton.n_joints - self.scored.n_joints


def scored_skeleton(
    predicted: Skeleton, reference: Character, end_joints: str = "keep"
) -> Skeleton:
    """The predicted skeleton in the reference's convention, as it is scored against it.

    Parameters
    ----------
    predicted : Skeleton
        The rig's skeleton (J joints), every chain ending in a tip joint unless the rig
        dropped them (``end_joints="drop"``).
    reference : Character
        The loaded reference rig; its :attr:`~autoconnect_lite.character.Character.end_joints`
        say whether it has tips (none for an artist's rig as the loader reads it).
    end_joints : str
        What the rig did with its end joints (:attr:`~.pipeline.RigOptions.end_joints`).

    Returns
    -------
    Skeleton
        ``predicted`` itself when the reference keeps tips or the rig dropped its own,
        otherwise ``predicted.without_end_joints()`` (J' <= J joints).
    """
    if check_end_joints(end_joints) == "drop" or reference.end_joints:
        return predicted
    return predicted.without_end_joints()


def rig_real_characters(
    paths: Sequence,
    options: RigOptions | None = None,
    rigformer=None,
    progress: bool = False,
) -> tuple[Report, dict[str, RealRigResult]]:
    """Rig each real character's mesh and score the skeleton against the artist's.

    Parameters
    ----------
    paths : sequence of path-like
        Rigged glTF files (e.g. :data:`RIGGED_CHARACTERS` under ``shared/real_rigs`` or the
        ``fetch-real-rigs`` cache); a missing one is an error naming it.
    options : RigOptions, optional
        How the meshes are rigged (default: the ``rig`` command's, 4 candidates).
    rigformer : RigFormer or path, optional
        The skeleton model (default: ``rig``'s, :func:`~.pipeline.default_rigformer`).
    progress : bool
        A bar over the characters.

    Returns
    -------
    report : Report
        One row per character, id the file's stem: the rig metrics, ``valid``,
        ``artist_joints``, ``joints`` (predicted, in the artist's convention), ``joint_ratio``
        (their quotient), ``tip_joints`` (the rig's end joints left out of the score) and
        ``outside_rate`` (the share of all the rig's joints outside the mesh).
    results : dict of str to RealRigResult
        By row id.
    """
    from tqdm.auto import tqdm

    paths = [Path(p) for p in paths]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"no such real rig: {', '.join(missing)}")
    options = options or RigOptions()
    report = Report("rig_mesh vs the artist's own rig (normalized frame)")
    results = {}
    for path in tqdm(paths, desc="real rigs", disable=not progress):
        own = load_character(path)
        rigged = rig_mesh(own.mesh, options, rigformer=rigformer, progress=False)
        artist = own.skeleton.with_joints(rigged.transform.apply(own.skeleton.joints))
        predicted = rigged.normalized.skeleton
        scored = scored_skeleton(predicted, own, options.end_joints)
        result = RealRigResult(own, rigged, artist, scored)
        row = skeleton_report_row(scored, artist)
        row.update(
            artist_joints=artist.n_joints,
            joints=scored.n_joints,
            joint_ratio=result.joint_ratio,
            tip_joints=result.tip_joints,
            outside_rate=outside_rate(
                predicted.joints, SurfaceField.from_mesh(rigged.normalized.mesh)
            ),
        )
        report.add(path.stem, row)
        results[path.stem] = result
    return report, results


__all__ = [
    "RIGGED_CHARACTERS",
    "RealRigResult",
    "rig_real_characters",
    "scored_skeleton",
]
