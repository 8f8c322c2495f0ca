"""Training data for RigFormer: cached zoo characters and batches.

A training set is a list of zoo characters ``(FAMILIES[i % F], seed_start + i)``. Building
one samples a pool of surface points per character (positions, normals and the skinning
weights interpolated at each point) and stores everything in ONE ``.npz`` file (no pickle)
under the cache folder, so epochs never regenerate meshes. Every training example then
draws ``n_points`` of the pool and applies the paper's augmentations
(:mod:`autoconnect_lite.pretrain.augment`).

Explained in lesson 02.
"""

from __future__ import annotations

import ast
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from ..model.config import DENSITIES, STANDARD_DENSITY, Augmentation
from ..paths import REPO_ROOT
from ..runs import atomic_path
from ..scoring.surface import sample_surface
from ..skeleton import Skeleton
from ..tokenizer import Tokenizer, pad_sequences, stream_level_ids
from ..zoo import FAMILIES, character_specs, check_training_seeds, make_character
from ..zoo.generate import check_knobs
from ..zoo.knobs import knob_suffix
from .augment import augment
from .density import character_at_density

#: Bumped whenever the cache layout changes.
CACHE_FORMAT = 1
#: Influences kept per sampled point (the zoo paints at most 6; the top 4 carry the pose).
TOP_INFLUENCES = 4


def cache_dir() -> Path:
    """Where cached training sets live: ``$AUTOCONNECT_CACHE`` or ``<repo>/.cache``."""
    env = os.environ.get("AUTOCONNECT_CACHE")
    return Path(env) if env else REPO_ROOT / ".cache"


def top_influences(weights: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, J) weights -> the k largest per row: indices (n, k) and renormalized values."""
    k = min(k, weights.shape[1])
    idx = np.argsort(-weights, axis=1)[:, :k]
    val = np.take_along_axis(weights, idx, axis=1)
    val = val / np.maximum(val.sum(axis=1, keepdims=True), 1e-12)
    return idx, val


# ---------------------------------------------------------------------- the cached set
#: The zoo package, whose source :func:`zoo_fingerprint` hashes.
ZOO_SOURCE = Path(__file__).resolve().parents[1] / "zoo"


def _code_only(source: str, path: Path) -> str:
    """``source`` as code alone: parsed and written back (:func:`ast.unparse`), so comments
    and layout are gone, with the docstrings and other bare strings of modules, classes
    and functions removed (they do nothing when the code runs)."""
    tree = ast.parse(source, filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            kept = [
                s
                for s in node.body
                if not (
                    isinstance(s, ast.Expr)
                    and isinstance(s.value, ast.Constant)
                    and isinstance(s.value.value, str)
                )
            ]
            node.body = kept or [ast.Pass()]
    return ast.unparse(tree)


def zoo_fingerprint(root: Path = ZOO_SOURCE) -> str:
    """Hash of the zoo's code, so a cache built by older zoo code is never reused.

    Only what runs is hashed: comments, docstrings and layout are stripped first
    (:func:`ast.unparse` of the parsed files), so editing the zoo's documentation keeps the
    caches' names, and any change to its code gives new ones.

    Parameters
    ----------
    root : Path
        The folder whose ``*.py`` files are hashed (default: the zoo package); one without
        any is an error, since its hash would name every cache alike.
    """
    files = sorted(Path(root).rglob("*.py"))
    if not files:
        raise FileNotFoundError(f"no zoo source under {root} to fingerprint the cache with")
    h = hashlib.sha256()
    for path in files:
        h.update(path.relative_to(root).as_posix().encode())
        h.update(_code_only(path.read_text(encoding="utf-8"), path).encode())
    return h.hexdigest()[:12]


#: The module that cuts a dense character to a joint density (its rules name the density sets).
DENSITY_SOURCE = Path(__file__).with_name("density.py")


def density_fingerprint() -> str:
    """Hash of the code of :mod:`autoconnect_lite.pretrain.density` (as
    :func:`zoo_fingerprint`: comments and docstrings left out), 8 hex digits."""
    code = _code_only(DENSITY_SOURCE.read_text(encoding="utf-8"), DENSITY_SOURCE)
    return hashlib.sha256(code.encode()).hexdigest()[:8]


@dataclass
class CharacterSet:
    """Cached zoo characters: point pools and skeletons, as flat numpy arrays.

    Attributes
    ----------
    families : (C,) str array
    seeds : (C,) int64 array
    points, normals : (C, P, 3) float32 arrays
        Pools of P surface samples per character, normalized frame.
    influence_idx : (C, P, K) int16 array and influence_val : (C, P, K) float32 array
        The K largest skinning weights at each point (renormalized).
    joints : (sum J, 3) float64 array, parents : (sum J,) int64 array
        All skeletons back to back; character c owns rows ``offsets[c]:offsets[c + 1]``.
    offsets : (C + 1,) int64 array
    densities : (C,) int8 array or None
        Each character's joint density (an index into
        :data:`~autoconnect_lite.model.config.DENSITIES`), the condition a density-aware
        RigFormer is trained with; ``None``: every character at the standard density (the
        sets written before densities existed).
    """

    families: np.ndarray
    seeds: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    influence_idx: np.ndarray
    influence_val: np.ndarray
    joints: np.ndarray
    parents: np.ndarray
    offsets: np.ndarray
    densities: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.seeds)

    def density(self, i: int) -> int:
        """The joint density of character ``i`` (standard when the set has none)."""
        return STANDARD_DENSITY if self.densities is None else int(self.densities[i])

    def density_array(self) -> np.ndarray:
        """(C,) int8 densities of every character (standard where the set has none)."""
        if self.densities is None:
            return np.full(len(self), STANDARD_DENSITY, dtype=np.int8)
        return self.densities

    def skeleton(self, i: int) -> Skeleton:
        """The (normalized) ground-truth skeleton of character ``i``."""
        a, b = self.offsets[i], self.offsets[i + 1]
        return Skeleton(self.joints[a:b], self.parents[a:b])

    def point_cloud(self, i: int, n_points: int, rng: np.random.Generator) -> np.ndarray:
        """(n_points, 6) float32 points with normals of character ``i``, drawn from its pool
        (with replacement only when the pool is smaller)."""
        pool = self.points.shape[1]
        pick = rng.choice(pool, size=n_points, replace=n_points > pool)
        cloud = np.concatenate([self.points[i, pick], self.normals[i, pick]], axis=1)
        return cloud.astype(np.float32)

    def save(self, path) -> None:
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        np.savez(path, **{k: v for k, v in fields.items() if v is not None})

    @classmethod
    def concatenate(cls, sets) -> CharacterSet:
        """The characters of several sets, in order (their point pools must be equal)."""
        sets = list(sets)
        pools = {s.points.shape[1] for s in sets}
        if len(pools) != 1:
            raise ValueError(f"cannot join character sets of different pools {sorted(pools)}")
        starts = np.cumsum([0] + [len(s.joints) for s in sets[:-1]])
        offsets = [sets[0].offsets[:1]] + [
            s.offsets[1:] + a for s, a in zip(sets, starts, strict=True)
        ]
        joined = {
            k: np.concatenate([getattr(s, k) for s in sets])
            for k in cls.__dataclass_fields__
            if k not in ("offsets", "densities")
        }
        densities = None
        if any(s.densities is not None for s in sets):
            densities = np.concatenate([s.density_array() for s in sets])
        return cls(**joined, offsets=np.concatenate(offsets), densities=densities)

    @classmethod
    def load(cls, path) -> CharacterSet:
        with np.load(path, allow_pickle=False) as f:
            missing = [k for k in cls.__dataclass_fields__ if k not in f and k != "densities"]
            if missing:
                raise ValueError(f"{path} is not a cached character set (missing {missing})")
            return cls(**{k: f[k] for k in cls.__dataclass_fields__ if k in f})


def build_character_set(
    specs,
    pool: int = 4096,
    seed: int = 0,
    progress: bool = True,
    shape: str = "base",
    densities: bool = False,
) -> CharacterSet:
    """Generate zoo characters and sample their point pools.

    Parameters
    ----------
    specs : list of (family, seed)
    pool : int
        Surface points kept per character (examples draw ``n_points`` of them).
    seed : int
        Seed of the point sampling.
    progress : bool
        Show a tqdm bar.
    shape : str
        The zoo shape (``make_character(..., shape=shape)``).
    densities : bool
        Make every character at a joint density, the densities in turn by seed
        (:func:`density_of_seed`; :func:`~autoconnect_lite.pretrain.density.character_at_density`:
        the dense surface, the skeleton cut to the density) instead of the zoo's own.
    """
    fams, seeds, pts, nrm, idx, val, joints, parents, offsets = [], [], [], [], [], [], [], [], [0]
    for family, s in tqdm(specs, desc="zoo characters", disable=not progress, leave=False):
        if densities:
            ch = character_at_density(family, int(s), DENSITIES[density_of_seed(s)], shape)
        else:
            ch = make_character(family, int(s), shape=shape)
        rng = np.random.default_rng((seed, int(s)))
        p, n, w = sample_surface(ch.mesh, pool, rng, ch.weights)
        top_i, top_v = top_influences(w, TOP_INFLUENCES)
        if top_i.shape[1] < TOP_INFLUENCES:  # fewer joints than K: pad with zero weights
            pad = TOP_INFLUENCES - top_i.shape[1]
            top_i = np.pad(top_i, ((0, 0), (0, pad)))
            top_v = np.pad(top_v, ((0, 0), (0, pad)))
        fams.append(family)
        seeds.append(int(s))
        pts.append(p.astype(np.float32))
        nrm.append(n.astype(np.float32))
        idx.append(top_i.astype(np.int16))
        val.append(top_v.astype(np.float32))
        joints.append(ch.skeleton.joints)
        parents.append(ch.skeleton.parents)
        offsets.append(offsets[-1] + ch.skeleton.n_joints)
    return CharacterSet(
        families=np.asarray(fams, dtype=str),
        seeds=np.asarray(seeds, dtype=np.int64),
        points=np.stack(pts),
        normals=np.stack(nrm),
        influence_idx=np.stack(idx),
        influence_val=np.stack(val),
        joints=np.concatenate(joints).astype(np.float64),
        parents=np.concatenate(parents).astype(np.int64),
        offsets=np.asarray(offsets, dtype=np.int64),
        densities=(
            np.asarray([density_of_seed(s) for s in seeds], dtype=np.int8) if densities else None
        ),
    )


def density_of_seed(seed: int) -> int:
    """The joint density of a density set's character: the densities in turn by seed, so
    every family (which turns with the seed's index modulo 8) meets each of the three.

    Examples
    --------
    >>> [density_of_seed(s) for s in range(4)]
    [0, 1, 2, 0]
    """
    return int(seed) % len(DENSITIES)


def cached_character_set(
    count: int,
    seed_start: int,
    pool: int = 4096,
    progress: bool = True,
    directory=None,
    fingerprint: str | None = None,
    build: bool = True,
    shape: str = "base",
    families: tuple[str, ...] | None = None,
    densities: bool = False,
) -> CharacterSet:
    """The character set of :func:`character_specs`, built once and cached as ``.npz``.

    The seeds are checked by the zoo's training-seed guard: training and validation sets
    never touch the test split (seeds >= 1,000,000). The file is
    ``zoo{knobs}_{seed_start}_{count}_p{pool}_f{CACHE_FORMAT}_{fingerprint}.npz``, ``knobs``
    being :func:`~autoconnect_lite.zoo.knobs.knob_suffix` of the shape (empty for the base
    shape, whose names are unchanged; ``_varied``), so the two shapes never share a file;
    the fingerprint hashes the zoo's code (:func:`zoo_fingerprint`: its documentation left
    out), so any change to that code builds new files.

    Parameters
    ----------
    count, seed_start : int
        Which characters (see :func:`character_specs`).
    pool : int
        Surface points per character.
    progress : bool
    directory : path-like, optional
        Cache folder (default :func:`cache_dir`).
    fingerprint : str, optional
        The :func:`zoo_fingerprint` that names the cache file (default: that of the zoo code
        on disk now). DDP processes share process 0's so they read exactly its files.
    build : bool
        Build the set when no cache exists; otherwise raise ``FileNotFoundError``.
    shape : str
        The zoo shape, ``base`` or ``varied``; or ``mixed``: the first ``count // 2``
        characters base, the rest varied (two cached sets, joined).
    families : tuple of str, optional
        The families that take turns (default: all of them); a subset is named in the file
        (``_only-fish+bird``), so sets of other families never share a file.
    densities : bool
        The dense characters at the three joint densities in turn
        (:func:`build_character_set`); their files are named ``zoo_densities…`` and end in
        :func:`density_fingerprint`, so a change to the density rules builds new ones.
    """
    if shape == "mixed":
        half = count // 2
        parts = [(half, seed_start, "base"), (count - half, seed_start + half, "varied")]
        return CharacterSet.concatenate(
            cached_character_set(
                n, start, pool, progress, directory, fingerprint, build, part, families, densities
            )
            for n, start, part in parts
            if n
        )
    families = None if families is None or tuple(families) == FAMILIES else tuple(families)
    unknown = sorted(set(families or ()) - set(FAMILIES))
    if unknown or families == ():
        raise ValueError(f"families must be some of {FAMILIES}, got {families}")
    check_knobs("rest", "base", shape)
    check_training_seeds(range(seed_start, seed_start + count))
    folder = Path(directory) if directory is not None else cache_dir()
    name = (
        f"zoo{'_densities' if densities else ''}{knob_suffix('rest', 'base', shape)}"
        + ("" if families is None else "_only-" + "+".join(families))
        + f"_{seed_start}_{count}_p{pool}_f{CACHE_FORMAT}_"
        f"{fingerprint or zoo_fingerprint()}"
        + (f"_d{density_fingerprint()}" if densities else "")
        + ".npz"
    )
    path = folder / name
    if path.is_file():
        return CharacterSet.load(path)
    if not build:
        raise FileNotFoundError(f"no cached character set {path}")
    data = build_character_set(
        character_specs(count, seed_start, families),
        pool=pool,
        progress=progress,
        shape=shape,
        densities=densities,
    )
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        data.save(tmp)
    return data


# ---------------------------------------------------------------------- batches
def joint_counts(data: CharacterSet) -> np.ndarray:
    """(C,) number of joints of every character (a proxy for its sequence length)."""
    return np.diff(data.offsets)


def length_grouped_indices(
    lengths: np.ndarray, batch: int, rng: np.random.Generator, spread: int = 4
) -> np.ndarray:
    """Batch indices of characters of similar sequence length.

    Padding every sequence to the longest of its batch wastes compute; this draws a random
    window of ``spread * batch`` characters from the set sorted by length and samples the
    batch inside it, so a batch pads little. Every character is still drawn with (nearly)
    uniform probability.

    Parameters
    ----------
    lengths : (C,) array
    batch : int
    rng : numpy Generator
    spread : int
        Window size in batches (1 = strictly neighbouring lengths).

    Returns
    -------
    (batch,) int array
    """
    order = np.argsort(lengths, kind="stable")
    window = min(len(order), spread * batch)
    start = rng.integers(0, len(order) - window + 1)
    return order[start + rng.choice(window, size=batch, replace=batch > window)]


def make_example(
    data: CharacterSet,
    i: int,
    n_points: int,
    tokenizer: Tokenizer,
    aug: Augmentation,
    rng: np.random.Generator,
):
    """One training example of character ``i``.

    Returns
    -------
    points : (n_points, 6) float32 array (xyz + normal)
    tokens : list of int
    skeleton : Skeleton (after augmentation)
    """
    pool = data.points.shape[1]
    pick = rng.choice(pool, size=n_points, replace=n_points > pool)
    p, n = data.points[i, pick], data.normals[i, pick]
    sk = data.skeleton(i)
    if aug.enabled:
        p, n, sk = augment(
            p,
            n,
            sk,
            data.influence_idx[i, pick].astype(np.int64),
            data.influence_val[i, pick],
            aug,
            rng,
        )
    if getattr(tokenizer, "sibling_order", "height") == "index":  # the unsorted ablation
        sk = sk.reordered(rng.permutation(sk.n_joints))  # a fresh sibling order every time
    tokens = tokenizer.encode(sk)
    return np.concatenate([p, n], axis=1).astype(np.float32), tokens, sk


def make_batch(
    data: CharacterSet,
    indices,
    n_points: int,
    tokenizer: Tokenizer,
    aug: Augmentation,
    rng: np.random.Generator,
    max_len: int | None = None,
) -> dict[str, torch.Tensor]:
    """A padded training batch.

    Returns
    -------
    dict with ``points`` (B, n_points, 6) float32, ``tokens`` (B, T) long (PAD-padded),
    ``attention_mask`` (B, T) bool, ``level_ids`` (B, T) long and ``density`` (B,) long
    (each character's joint density, :meth:`CharacterSet.density`).

    Raises
    ------
    ValueError
        When a skeleton's sequence is longer than ``max_len``.
    """
    pts, seqs = [], []
    for i in indices:
        p, tokens, _ = make_example(data, int(i), n_points, tokenizer, aug, rng)
        if max_len is not None and len(tokens) > max_len:
            raise ValueError(
                f"character {data.families[i]}/{data.seeds[i]} needs {len(tokens)} tokens, more "
                f"than the model's max_len {max_len}"
            )
        pts.append(p)
        seqs.append(tokens)
    batch = pad_sequences(seqs, tokenizer.PAD, [stream_level_ids(s, tokenizer) for s in seqs])
    batch["points"] = torch.from_numpy(np.stack(pts))
    batch["density"] = torch.tensor([data.density(int(i)) for i in indices], dtype=torch.long)
    return batch
