"""A rigged character (mesh + skeleton + skinning weights) and the normalized frame.

Explained in lesson 00.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from .skeleton import Skeleton, SkeletonError

#: Rows of a weight matrix must sum to 1 within this tolerance.
WEIGHT_SUM_TOL = 1e-3
#: A joint influences a vertex when its weight is at least this (DESIGN §7): the one value
#: the skinning metrics, near contact and :meth:`Character.influences` all use.
INFLUENCE_THRESHOLD = 0.05


class CharacterError(ValueError):
    """An invalid character: mesh, skeleton and weights that do not fit together."""


@dataclass(frozen=True)
class Similarity:
    """The map ``x -> scale * (x - center)`` from an input's frame to the normalized one.

    Attributes
    ----------
    center : (3,) array of float
        Centre of the mesh's axis-aligned bounding box in the input frame.
    scale : float
        ``1 / longest side`` of that box.
    """

    center: np.ndarray
    scale: float

    def apply(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) input-frame points -> normalized frame."""
        return (np.asarray(points, dtype=np.float64) - self.center) * self.scale

    def invert(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) normalized-frame points -> the input's own frame."""
        return np.asarray(points, dtype=np.float64) / self.scale + self.center


def normalize(mesh: trimesh.Trimesh, skeleton: Skeleton | None = None):
    """Move a mesh (and its skeleton) into the canonical normalized frame (DESIGN §1).

    Translates by minus the centre of the vertices' axis-aligned bounding box and scales
    by 1 / (longest side of that box), so the mesh fits ``[-0.5, 0.5]^3`` and its longest
    side spans exactly 1. The joints get the same similarity transform.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Mesh with V vertices; it is copied, not modified.
    skeleton : Skeleton, optional
        Skeleton in the mesh's frame.

    Returns
    -------
    mesh : trimesh.Trimesh
        The normalized copy.
    skeleton : Skeleton or None
        The normalized skeleton (``None`` when none was given).
    transform : Similarity
        The map that was applied; ``transform.invert`` maps results back.

    Raises
    ------
    CharacterError
        When the mesh has no vertices, non-finite vertices, or zero extent.
    """
    vertices = _check_vertices(mesh)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    extent = float((hi - lo).max())
    if not extent > 0:
        raise CharacterError("cannot normalize a mesh whose vertices all coincide (zero extent)")
    transform = Similarity(center=(lo + hi) / 2, scale=1.0 / extent)
    out = trimesh.Trimesh(transform.apply(vertices), np.asarray(mesh.faces), process=False)
    sk = None if skeleton is None else skeleton.with_joints(transform.apply(skeleton.joints))
    return out, sk, transform


class Character:
    """A mesh, a skeleton and the skinning weights that bind them (DESIGN §0, §7).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        V vertices, F triangles, all coordinates finite.
    skeleton : Skeleton
        J joints in the same frame as the mesh.
    weights : (V, J) array_like of float
        Skinning weights: non-negative, each row sums to 1 (within 1e-3). Stored as float64
        and renormalized exactly.
    family : str, optional
        The zoo family the character came from, or ``None``.

    Raises
    ------
    CharacterError
        When any part is malformed or the parts disagree in size.
    """

    def __init__(self, mesh, skeleton, weights, family: str | None = None):
        if not isinstance(mesh, trimesh.Trimesh):
            raise CharacterError(f"mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
        if not isinstance(skeleton, Skeleton):
            raise CharacterError(f"skeleton must be a Skeleton, got {type(skeleton).__name__}")
        vertices = _check_vertices(mesh)
        faces = np.asarray(mesh.faces)
        if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
            raise CharacterError(f"mesh must have triangle faces (F, 3), got {faces.shape}")
        self.mesh = mesh
        self.skeleton = skeleton
        self.weights = _check_weights(weights, len(vertices), skeleton.n_joints)
        self.family = family

    @property
    def vertices(self) -> np.ndarray:
        """(V, 3) mesh vertices."""
        return np.asarray(self.mesh.vertices)

    @property
    def n_vertices(self) -> int:
        return len(self.mesh.vertices)

    def normalized(self) -> tuple[Character, Similarity]:
        """This character in the normalized frame, and the transform that was applied."""
        mesh, skeleton, transform = normalize(self.mesh, self.skeleton)
        return Character(mesh, skeleton, self.weights, self.family), transform

    def influences(self, threshold: float = INFLUENCE_THRESHOLD) -> np.ndarray:
        """(V, J) bool: joint j influences vertex v when its weight is ``>= threshold``."""
        return self.weights >= threshold

    @property
    def end_joints(self) -> list[int]:
        """The weightless leaves, the root excepted: the tip joints of the zoo's convention.

        Empty for an artist's rig as :func:`~autoconnect_lite.io.load_character` reads it (it
        keeps only joints that carry weight); every chain's end for a zoo character.
        """
        sk = self.skeleton
        weightless = np.flatnonzero(self.weights.max(axis=0) <= 0)
        return [int(j) for j in np.intersect1d(sk.leaves, weightless) if j != sk.root]

    def without_end_joints(self) -> Character:
        """This character as game rigs are usually exported: weightless leaves removed.

        A zoo skeleton ends every chain in a tip joint (the crown of the head, a fingertip)
        that owns no part and carries no weight; an artist's deforming joints usually stop
        one joint earlier, so the last joint of a chain (head, hand, foot) is a leaf whose
        handle is its own point (DESIGN §7) and which moves the whole part beyond it. Here
        every leaf with zero weight on all vertices (:attr:`end_joints`) is dropped; mesh and
        weights of the other joints are unchanged.

        Returns
        -------
        Character
            The same mesh, J' <= J joints, weights (V, J') (the dropped columns were 0).
        """
        skeleton, kept = self.skeleton.without_leaves(self.end_joints)
        return Character(self.mesh, skeleton, self.weights[:, kept], self.family)

    def __repr__(self) -> str:
        fam = f", family={self.family!r}" if self.family else ""
        return (
            f"Character(V={self.n_vertices}, F={len(self.mesh.faces)}, "
            f"J={self.skeleton.n_joints}{fam})"
        )


def _check_vertices(mesh) -> np.ndarray:
    vertices = np.asarray(getattr(mesh, "vertices", np.empty((0, 3))), dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) == 0:
        raise CharacterError(f"mesh must have vertices (V, 3) with V > 0, got {vertices.shape}")
    bad = np.flatnonzero(~np.isfinite(vertices).all(axis=1))
    if len(bad):
        raise CharacterError(
            f"mesh vertex {bad[0]} has a non-finite coordinate ({len(bad)} such vertices)"
        )
    return vertices


def _check_weights(weights, n_vertices: int, n_joints: int) -> np.ndarray:
    try:
        w = np.array(weights, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CharacterError(f"weights must be a (V, J) array of numbers: {exc}") from None
    if w.shape != (n_vertices, n_joints):
        raise CharacterError(
            f"weights must have shape (V, J) = ({n_vertices}, {n_joints}), got {w.shape}"
        )
    if not np.isfinite(w).all():
        v = int(np.flatnonzero(~np.isfinite(w).all(axis=1))[0])
        raise CharacterError(f"weights of vertex {v} are not finite")
    if (w < -1e-6).any():
        v, j = np.argwhere(w < -1e-6)[0]
        raise CharacterError(f"weight of vertex {v} on joint {j} is negative ({w[v, j]:.4g})")
    sums = w.sum(axis=1)
    off = np.flatnonzero(np.abs(sums - 1) > WEIGHT_SUM_TOL)
    if len(off):
        raise CharacterError(
            f"weights of vertex {off[0]} sum to {sums[off[0]]:.6g}, not 1 "
            f"({len(off)} vertices off by more than {WEIGHT_SUM_TOL})"
        )
    w = np.clip(w, 0.0, None)
    return w / w.sum(axis=1, keepdims=True)


__all__ = [
    "INFLUENCE_THRESHOLD",
    "Character",
    "CharacterError",
    "Similarity",
    "SkeletonError",
    "normalize",
]
