"""Per-(vertex, joint) features of the skinning networks, and their on-disk cache.

For every vertex ``v`` and joint ``j`` (whose handle is the bones ``j -> child``, DESIGN §7)
the networks see (appendix A.1 of the paper)

- the vertex position ``p_v`` and normal ``n_v``,
- the handle's start and end joints ``p_s = p_j`` and ``p_e`` (the child of the handle
  segment nearest to ``v``; ``p_j`` itself for a leaf),
- four distances to the handle: Euclidean on the raw mesh, Euclidean from the mesh
  smoothed 5 and 10 times, and the volumetric geodesic (:mod:`autoconnect_lite.skinning.geodesic`),
- the same four distances minus the vertex's smallest distance of that kind over all
  joints (0 for the nearest joint), so a per-pair network can tell "nearest" from "far".

That is ``N_PAIR_FEATURES = 20`` numbers per pair, the bone probability module's input
(:func:`pair_features`). Distances of unreachable voxels (a part of the solid the handle
cannot reach) are capped at ``DISTANCE_CAP``.

The weight predictor also sees where the vertex lies along the handle segment, which decides
how the weight falls off between a joint and its neighbour and which a network would
otherwise have to work out from absolute positions (:func:`weight_features`, ``N_WEIGHT_FEATURES
= 27``): the segment parameter ``t`` of the vertex's closest point ``c = p_s + t (p_e - p_s)``,
``t`` in [0, 1] (0 for a leaf, whose handle is its point), the vertex relative to the handle's
start ``p_v - p_s``, and its offset from the segment ``p_v - c``.

A model with a bone-heat prior (``SkinningConfig.heat_prior``) also reads every vertex's
bone-heat weights (:func:`~.bone_heat.bone_heat_weights`, Blender's Automatic Weights),
computed on the whole mesh with the other features (``compute_features(..., heat=True)``)
and kept in :attr:`SkinFeatures.heat`.

Explained in lesson 05.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ..character import Character
from ..skeleton import Skeleton, handle_segments, nearest_handle_segment
from ..zoo import make_character
from ..zoo.knobs import knob_suffix
from . import geodesic
from .bone_heat import bone_heat_weights

#: Distance kinds, in the order of the last axis of :attr:`SkinFeatures.distances`.
DISTANCE_KINDS = ("euclidean", "smoothed_5", "smoothed_10", "volumetric")
#: Distances above this (normalized units) are clipped; unreachable voxels read it too.
DISTANCE_CAP = 2.0
#: Numbers per (vertex, joint) pair fed to the networks.
N_PAIR_FEATURES = 3 + 3 + 3 + 3 + 2 * len(DISTANCE_KINDS)
#: Numbers per (vertex, joint) pair fed to the weight predictor: the above, then t,
#: p_v - p_s and p_v - c (:func:`weight_features`).
N_WEIGHT_FEATURES = N_PAIR_FEATURES + 1 + 3 + 3
#: Bumped whenever the cached arrays change meaning.
FEATURE_VERSION = 1
#: What becomes of a zoo character's end joints (:meth:`Character.without_end_joints`):
#: ``keep`` the zoo's tips, or ``drop`` them as artists' exported rigs do.
END_JOINTS = ("keep", "drop")


def check_end_joints(end_joints: str) -> str:
    """``end_joints`` itself when it is one of :data:`END_JOINTS`; ``ValueError`` naming it."""
    if end_joints not in END_JOINTS:
        raise ValueError(f"end_joints must be one of {END_JOINTS}, got {end_joints!r}")
    return end_joints


def with_end_joints(character: Character, end_joints: str) -> Character:
    """The character as :data:`END_JOINTS` says: unchanged (``keep``), or without its end
    joints (``drop``, :meth:`Character.without_end_joints`)."""
    if check_end_joints(end_joints) == "drop":
        return character.without_end_joints()
    return character


def end_joints_suffix(end_joints: str) -> str:
    """What names a character skinned without its end joints: ``_noends``, else ``""``."""
    return "_noends" if end_joints == "drop" else ""


@dataclass
class SkinFeatures:
    """Geometry of one character as the skinning networks see it.

    Attributes
    ----------
    positions : (V, 3) float32
        Vertex positions (normalized frame).
    normals : (V, 3) float32
        Unit vertex normals.
    joints : (J, 3) float32
        Joint positions.
    parents : (J,) int64
        The skeleton's parent of every joint (-1 for the root).
    end_joint : (V, J) int16
        For each pair, the joint at the far end of the handle segment nearest to the vertex.
    distances : (V, J, 4) float32
        The distances of :data:`DISTANCE_KINDS`, clipped to :data:`DISTANCE_CAP`.
    heat : (V, J) float32 or None
        Bone-heat weights of the vertices (rows summing to 1), computed on the whole mesh;
        None when not computed (only a model with a heat prior reads them).
    """

    positions: np.ndarray
    normals: np.ndarray
    joints: np.ndarray
    parents: np.ndarray
    end_joint: np.ndarray
    distances: np.ndarray
    heat: np.ndarray | None = None

    @property
    def n_vertices(self) -> int:
        return len(self.positions)

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def subset(self, vertices: np.ndarray) -> SkinFeatures:
        """The features of the given vertex indices only."""
        return SkinFeatures(
            self.positions[vertices],
            self.normals[vertices],
            self.joints,
            self.parents,
            self.end_joint[vertices],
            self.distances[vertices],
            None if self.heat is None else self.heat[vertices],
        )

    def skeleton(self) -> Skeleton:
        """The skeleton (float32 joint positions)."""
        return Skeleton(self.joints.astype(np.float64), self.parents)

    def euclidean(self) -> np.ndarray:
        """(V, J) Euclidean vertex-to-handle distances."""
        return self.distances[..., 0]

    def save(self, path: Path, **extra: np.ndarray) -> None:
        """Write an ``.npz`` of plain arrays (read back without pickle), plus ``extra`` ones
        (and :attr:`heat` when computed)."""
        if self.heat is not None:
            extra = {"heat": self.heat, **extra}
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(
            tmp,
            version=np.int64(FEATURE_VERSION),
            positions=self.positions,
            normals=self.normals,
            joints=self.joints,
            parents=self.parents,
            end_joint=self.end_joint,
            distances=self.distances,
            allow_pickle=False,
            **extra,
        )
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> SkinFeatures:
        """Read an ``.npz`` written by :meth:`save`; ``ValueError`` for a stale or foreign file."""
        with np.load(Path(path), allow_pickle=False) as z:
            if "version" not in z or int(z["version"]) != FEATURE_VERSION:
                raise ValueError(
                    f"{path} is not a skinning feature cache of version {FEATURE_VERSION}"
                )
            return cls(
                z["positions"],
                z["normals"],
                z["joints"],
                z["parents"],
                z["end_joint"],
                z["distances"],
                z.get("heat"),
            )


def compute_features(
    character: Character,
    resolution: int = geodesic.DEFAULT_RESOLUTION,
    heat: bool = False,
    path_lengths: Callable[[np.ndarray, float, np.ndarray], np.ndarray] | None = None,
) -> SkinFeatures:
    """All distances and geometric inputs of one character.

    Parameters
    ----------
    character : Character
        A character in the normalized frame, V vertices, J joints, watertight mesh.
    resolution : int
        Voxel resolution of the volumetric distance.
    heat : bool
        Also compute the bone-heat weights (:attr:`SkinFeatures.heat`).
    path_lengths : callable, optional
        The volumetric distance's shortest paths inside the solid, in place of
        :func:`~.geodesic.solid_distances` (:func:`~.geodesic.volumetric_distances`).

    Returns
    -------
    SkinFeatures
    """
    mesh, sk = character.mesh, character.skeleton
    vertices = character.vertices
    euclid, end_pts = nearest_handle_segment(vertices, sk)
    # map end points back to joint indices: they are exact copies of segment ends, so each
    # segment's end is matched once (the first joint at that position, as an argmin over
    # all joints would give) and written where a pair's end point is that segment's end
    _, ends, owner = handle_segments(sk)
    seg_end = np.argmin(np.linalg.norm(ends[:, None] - sk.joints[None], axis=2), axis=1)  # (S,)
    end_joint = np.zeros(euclid.shape, dtype=np.int64)
    for s, j in enumerate(owner):
        end_joint[(end_pts[:, j] == ends[s]).all(axis=1), j] = seg_end[s]
    d = np.stack(
        [
            euclid,
            geodesic.smoothed_distances(mesh, sk, geodesic.SMOOTHING_ITERATIONS[0]),
            geodesic.smoothed_distances(mesh, sk, geodesic.SMOOTHING_ITERATIONS[1]),
            geodesic.volumetric_distances(mesh, sk, resolution, path_lengths=path_lengths),
        ],
        axis=2,
    )
    d = np.minimum(np.nan_to_num(d, posinf=DISTANCE_CAP), DISTANCE_CAP)
    normals = np.asarray(mesh.vertex_normals, dtype=np.float32)
    return SkinFeatures(
        vertices.astype(np.float32),
        normals,
        sk.joints.astype(np.float32),
        np.asarray(sk.parents, dtype=np.int64),
        end_joint.astype(np.int16),
        d.astype(np.float32),
        bone_heat_weights(mesh, sk).astype(np.float32) if heat else None,
    )


def pair_features(f: SkinFeatures, joints: np.ndarray | torch.Tensor | None = None) -> torch.Tensor:
    """The network input of (vertex, joint) pairs.

    Parameters
    ----------
    f : SkinFeatures
        V vertices, J joints.
    joints : (V, K) int array, optional
        Which joints to build pairs for, per vertex; all J joints when omitted.

    Returns
    -------
    (V, K, N_PAIR_FEATURES) float32 tensor (K = J when ``joints`` is omitted)
    """
    dist = torch.from_numpy(np.asarray(f.distances, dtype=np.float32))  # (V, J, 4)
    rel = dist - dist.min(dim=1, keepdim=True).values
    ends = torch.from_numpy(np.asarray(f.end_joint, dtype=np.int64))
    jpos = torch.from_numpy(np.asarray(f.joints, dtype=np.float32))
    n_v, n_j = dist.shape[:2]
    if joints is None:
        sel = torch.arange(n_j).expand(n_v, n_j)
    else:
        sel = torch.as_tensor(np.asarray(joints), dtype=torch.int64)
    k = sel.shape[1]

    def gather(t: torch.Tensor) -> torch.Tensor:  # (V, J, C) -> (V, K, C) at the selected joints
        return torch.gather(t, 1, sel[..., None].expand(n_v, k, t.shape[2]))

    pos = torch.from_numpy(np.asarray(f.positions, dtype=np.float32))[:, None].expand(n_v, k, 3)
    nrm = torch.from_numpy(np.asarray(f.normals, dtype=np.float32))[:, None].expand(n_v, k, 3)
    start = jpos[sel]
    end = jpos[torch.gather(ends, 1, sel)]
    return torch.cat([pos, nrm, start, end, gather(dist), gather(rel)], dim=2)


def weight_features(f: SkinFeatures, joints: np.ndarray | torch.Tensor) -> torch.Tensor:
    """The weight predictor's input: :func:`pair_features` and the vertex's place on the
    handle segment (the module docstring).

    Parameters
    ----------
    f : SkinFeatures
        V vertices, J joints.
    joints : (V, K) int array
        The selected joints of every vertex.

    Returns
    -------
    (V, K, N_WEIGHT_FEATURES) float32 tensor
    """
    pairs = pair_features(f, joints)
    pos, start, end = pairs[..., 0:3], pairs[..., 6:9], pairs[..., 9:12]
    seg = end - start
    length2 = (seg * seg).sum(dim=2, keepdim=True)
    bone = length2 > 1e-12  # False for a leaf: its handle is the point p_s = p_e
    t = ((pos - start) * seg).sum(dim=2, keepdim=True) / length2.clamp_min(1e-12)
    t = torch.where(bone, t.clamp(0.0, 1.0), torch.zeros_like(t))
    return torch.cat([pairs, t, pos - start, pos - (start + t * seg)], dim=2)


def character_digest(character: Character) -> str:
    """A short hash of a character's mesh, skeleton and weights (the cache's validity key:
    when the zoo changes a character, its cached features are not reused)."""
    h = hashlib.sha256()
    for raw in (
        character.vertices,
        np.asarray(character.mesh.faces),
        character.skeleton.joints,
        character.skeleton.parents,
        character.weights,
    ):
        a = np.ascontiguousarray(raw)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def cached_zoo_features(
    family: str,
    seed: int,
    resolution: int,
    cache_dir: Path | None,
    max_vertices: int | None = None,
    pose: str = "rest",
    detail: str = "base",
    shape: str = "base",
    end_joints: str = "keep",
    heat: bool = False,
) -> tuple[SkinFeatures, np.ndarray]:
    """Features and ground-truth weights of a zoo character, from the cache when present.

    The character is regenerated (cheap) and its :func:`character_digest` names the cache
    file ``<family>_<seed><knobs>[_noends]_<digest>_r<resolution>_v<version>[_m<max>].npz``
    (``knobs`` is :func:`~autoconnect_lite.zoo.knobs.knob_suffix`: empty for the defaults),
    so a changed zoo never serves stale features.

    Parameters
    ----------
    family, seed : str, int
        The zoo character (``autoconnect_lite.zoo.make_character``).
    resolution : int
        Voxel resolution of the volumetric distance.
    cache_dir : Path or None
        The cache folder; no caching when None.
    max_vertices : int, optional
        Keep at most this many vertices (a fixed random subset per character, seeded by
        family and seed, and the knobs off the defaults), to keep the training cache small.
    pose, detail, shape : str
        ``make_character(family, seed, pose, detail, shape)``.
    end_joints : str
        One of :data:`END_JOINTS`: ``drop`` skins the character without its end joints
        (:meth:`~autoconnect_lite.character.Character.without_end_joints`).
    heat : bool
        Also the bone-heat weights (:attr:`SkinFeatures.heat`, of the whole mesh, then
        subset like the rest); added to a cache file that lacks them.

    Returns
    -------
    features : SkinFeatures
    weights : (V, J) float32 ground-truth weights of the kept vertices
    """
    ch = with_end_joints(make_character(family, seed, pose, detail, shape), end_joints)
    knobs = knob_suffix(pose, detail, shape) + end_joints_suffix(end_joints)
    path = None
    if cache_dir is not None:
        tag = "" if max_vertices is None else f"_m{max_vertices}"
        name = (
            f"{family}_{seed}{knobs}_{character_digest(ch)}_r{resolution}_v{FEATURE_VERSION}"
            f"{tag}.npz"
        )
        path = Path(cache_dir) / name
        if path.is_file():
            f = SkinFeatures.load(path)
            with np.load(path, allow_pickle=False) as z:
                w = z["weights"]
            if not heat or f.heat is not None:
                return f, w
            f.heat = bone_heat_weights(ch.mesh, ch.skeleton).astype(np.float32)
            f.heat = f.heat[_kept(family, seed, knobs, len(f.heat), max_vertices)]
            f.save(path, weights=w)
            return f, w
    f = compute_features(ch, resolution, heat)
    w = ch.weights.astype(np.float32)
    keep = _kept(family, seed, knobs, f.n_vertices, max_vertices)
    f, w = f.subset(keep), w[keep]
    if path is not None:
        f.save(path, weights=w)
    return f, w


def _kept(
    family: str, seed: int, knobs: str, n_vertices: int, max_vertices: int | None
) -> np.ndarray:
    """The vertices :func:`cached_zoo_features` keeps of a character: all of them, or a
    fixed random subset of ``max_vertices`` seeded by the character's name."""
    if max_vertices is None or n_vertices <= max_vertices:
        return np.arange(n_vertices)
    key = f"{family}/{seed}" + knobs.replace("_", "/")
    digest = int(hashlib.sha256(key.encode()).hexdigest()[:8], 16)
    return np.sort(np.random.default_rng(digest).choice(n_vertices, max_vertices, replace=False))
