"""The rigger on real characters: rig the bare mesh of each real rig, score the skeleton
against the artist's (``evaluate-rig --real-rigs``; lessons 06 and 07).

For every rigged glTF file: load it (:func:`autoconnect_lite.io.load_character`: the skinned
mesh and the artist's deforming joints), throw the rig away and rig the mesh with
:func:`~.pipeline.rig_mesh`, as a user would; then move the artist's joints into the same
normalized frame (the similarity ``rig_mesh`` used) and score the chosen skeleton with the
DESIGN §4–§5 metrics (:func:`~autoconnect_lite.scoring.reports.skeleton_report_row`). Each
row also holds both joint counts, since an artist's rig and the zoo's conventions differ
most in how many joints they spend (fingers, props, spine).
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
    """

    own: Character
    rigged: RigResult
    artist: Skeleton

    @property
    def joint_ratio(self) -> float:
        """Predicted joints over the artist's."""
        return self.rigged.normalized.skeleton.n_joints / self.artist.n_joints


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
        ``artist_joints``, ``joints`` (predicted), ``joint_ratio`` (their quotient) and
        ``outside_rate`` (the share of predicted joints outside the mesh).
    results : dict of str to RealRigResult
        By row id.
    """
    from tqdm.auto import tqdm

    paths = [Path(p) for p in paths]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"no such real rig: {', '.join(missing)}")
    report = Report("rig_mesh vs the artist's own rig (normalized frame)")
    results = {}
    for path in tqdm(paths, desc="real rigs", disable=not progress):
        own = load_character(path)
        rigged = rig_mesh(own.mesh, options, rigformer=rigformer, progress=False)
        artist = own.skeleton.with_joints(rigged.transform.apply(own.skeleton.joints))
        result = RealRigResult(own, rigged, artist)
        predicted = rigged.normalized.skeleton
        row = skeleton_report_row(predicted, artist)
        row.update(
            artist_joints=artist.n_joints,
            joints=predicted.n_joints,
            joint_ratio=result.joint_ratio,
            outside_rate=outside_rate(
                predicted.joints, SurfaceField.from_mesh(rigged.normalized.mesh)
            ),
        )
        report.add(path.stem, row)
        results[path.stem] = result
    return report, results


__all__ = ["RIGGED_CHARACTERS", "RealRigResult", "rig_real_characters"]
