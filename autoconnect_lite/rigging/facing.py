"""Which way a mesh faces: the quarter turn about the vertical that the RigFormer reads best.

The zoo's characters stand z up and face −y, and so does a glTF file once loaded (its +z
forward becomes −y, DESIGN §1); the RigFormer never saw a character turned about the
vertical, and a mesh that faces another way (MuJoCo's animals face +x, an OBJ may face
anything) can come out with limbs missing. ``rig --facing search``
(:attr:`~.pipeline.RigOptions.facing`) tries the four quarter turns: the greedy skeleton of
each turned point cloud is scored by its mean log-probability per token, the same judge as
the candidate chooser's, and the mesh is rigged in the most likely turn and turned back.

Measured on 128 validation characters (seeds from 900,000), greedy, the model's own joints
(``python tools/facing_val.py``): each turned by a random quarter turn, CD-J2J falls from about
5 % to 2 %; in the zoo's own orientation the search costs about a tenth of a point (it keeps
another turn for a sixth of them, half of those octopuses, whose eight arms look alike from
every side). So ``given`` stays the default
(``data_samples/checkpoints/rigformer_shape/facing_val128.json``).
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..model.likelihood import sequence_log_likelihoods
from ..pretrain.sample import SamplingOptions, generate
from ..skeleton import Skeleton

#: :attr:`~.pipeline.RigOptions.facing`: the mesh as it comes, or the most likely quarter turn.
FACINGS = ("given", "search")

#: The turns tried by ``search``: k quarter turns about +z (counter-clockwise seen from above).
QUARTER_TURNS = (0, 1, 2, 3)


def check_facing(facing: str) -> str:
    """``facing`` itself when it is one of :data:`FACINGS`; ``ValueError`` naming it."""
    if facing not in FACINGS:
        raise ValueError(f"facing must be one of {FACINGS}, got {facing!r}")
    return facing


def turn_matrix(k: int) -> np.ndarray:
    """(3, 3) rotation by ``k`` quarter turns about +z (exact: its entries are 0 and ±1)."""
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][k % 4]
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64)


def turn_points(points: np.ndarray, k: int) -> np.ndarray:
    """(N, 6) surface points with normals, both turned by ``k`` quarter turns about +z."""
    r = turn_matrix(k)
    out = np.array(points, dtype=np.float64, copy=True)
    out[:, :3] = out[:, :3] @ r.T
    out[:, 3:6] = out[:, 3:6] @ r.T
    return out.astype(np.asarray(points).dtype)


def turn_skeleton(skeleton: Skeleton, k: int) -> Skeleton:
    """The skeleton turned by ``k`` quarter turns about +z (``-k`` turns it back)."""
    return skeleton.with_joints(skeleton.joints @ turn_matrix(k).T)


def turn_mesh(mesh: trimesh.Trimesh, k: int) -> trimesh.Trimesh:
    """A copy of ``mesh`` turned by ``k`` quarter turns about +z (the same faces, in order)."""
    turned = mesh.copy()
    turned.vertices = np.asarray(mesh.vertices) @ turn_matrix(k).T
    return turned


def most_likely_turn(model, points: np.ndarray, density: str = "standard"):
    """The quarter turn whose greedy skeleton the model finds most likely.

    Parameters
    ----------
    model : RigFormer
    points : (N, 6) float array
        The mesh's surface points with normals, normalized frame, as the mesh comes.
    density : str
        The joint density asked for (the condition of the decoding and the likelihood).

    Returns
    -------
    k : int
        The turn kept (of :data:`QUARTER_TURNS`).
    sequences : list of 4 token sequences
        Each turn's greedy sequence (BOS ... EOS), from ``turn_points(points, turn)``; the
        kept one is ``sequences[k]``.
    scores : (4,) float64 array
        Each turn's mean log-probability per token.
    """
    greedy = SamplingOptions(temperature=0.0, density=density)
    sequences, likelihoods = [], []
    for k in QUARTER_TURNS:
        turned = turn_points(points, k)
        (seq,) = generate(model, turned, 1, greedy)
        sequences.append(seq)
        likelihoods.append(
            sequence_log_likelihoods(model, turned, [seq], per_token=True, density=density)[0]
        )
    scores = np.asarray(likelihoods, dtype=np.float64)
    return int(np.argmax(scores)), sequences, scores


__all__ = [
    "FACINGS",
    "QUARTER_TURNS",
    "check_facing",
    "most_likely_turn",
    "turn_matrix",
    "turn_mesh",
    "turn_points",
    "turn_skeleton",
]
