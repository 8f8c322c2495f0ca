"""Preference data for reward-guided DPO (§3.2, DESIGN §6).

For each training character (zoo seeds below the test split) a RigFormer samples a few
candidate skeletons from one fixed point cloud of its surface; the topology-aware reward
(DESIGN §5) scores each against the ground truth, and :func:`~autoconnect_lite.dpo.pairs.preference_pairs`
keeps the pairs worth learning from (not both below 3, rewards more than 0.5 apart).

:func:`build_preference_set` does it once; :func:`cached_preference_set` stores the
candidates and rewards under ``.cache/`` named by the checkpoint's weights and the sampling
recipe, so ``train-dpo`` and lesson 04 reuse them, and recipes that differ only in which pairs
they keep (:func:`pair_candidates`) share one sampling. :meth:`PreferenceSet.stats` summarizes it (pairs per character, reward
gaps, share of candidate pairs discarded).

Explained in lesson 04.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..model import load_checkpoint
from ..model.checkpoint import weights_digest
from ..pretrain.data import cache_dir, cached_character_set
from ..pretrain.sample import SamplingOptions, decode_prediction, generate
from ..runs import atomic_path
from ..scoring.reward import RewardModel
from ..tokenizer import make_tokenizer, strip_padding
from .pairs import preference_pairs

#: The pairings of :class:`PreferenceConfig`.
PAIRINGS = ("all", "beats_greedy", "over_greedy")
#: The pairings that need candidate 0 to be the greedy skeleton.
GREEDY_PAIRINGS = ("beats_greedy", "over_greedy")


@dataclass(frozen=True)
class PreferenceConfig:
    """How the preference data is made.

    Attributes
    ----------
    count : int
        Training characters (zoo seeds ``seed_start .. seed_start + count - 1``).
    seed_start : int
        First seed (must stay below the test split).
    candidates : int
        Candidates sampled per character (4 in the paper).
    temperature, top_p : float
        Sampling of the candidates (grammar-constrained, so every one is a tree).
    greedy_first : bool
        Make candidate 0 the greedy (argmax) skeleton and sample only the others (the
        default). The greedy output is what evaluation and rigging decode, so pairs that
        contain it speak directly about the model's answer; with four samples (``False``,
        the paper's wording) DPO learned only that bad samples are bad and the greedy
        answers did not improve (lesson 04).
    threshold, margin : float
        The pair rule of DESIGN §6 (3.0 and 0.5).
    pairing : str
        Which of the rule's pairs are kept: ``"all"`` (the paper), ``"beats_greedy"``
        (needs ``greedy_first``): only pairs whose preferred side has a higher reward than
        the greedy candidate's, so every pair points past what greedy decoding already
        writes (measured: with ``"all"``, the greedy candidate is the preferred side of
        most pairs); or ``"over_greedy"`` (the course's measured variant, needs
        ``greedy_first``): at most one pair per character, its best sample as the preferred
        side and the greedy candidate as the dispreferred one, when the sample beats greedy
        by more than ``margin`` and not both are below ``threshold``, so every pair pulls
        the mode (what greedy decoding writes) towards a better answer.
    seed : int
        Seed of the point clouds and of the sampling.
    """

    count: int = 1000
    seed_start: int = 0
    candidates: int = 4
    temperature: float = 1.0
    top_p: float = 0.95
    greedy_first: bool = True
    threshold: float = 3.0
    margin: float = 0.5
    pairing: str = "all"
    seed: int = 0

    def __post_init__(self):
        if self.count < 1:
            raise ValueError(f"count must be >= 1 character, got {self.count}")
        if self.candidates < 2:
            raise ValueError(f"candidates must be >= 2 to form pairs, got {self.candidates}")
        if self.temperature <= 0:
            raise ValueError(
                f"candidates are sampled: temperature must be > 0, got {self.temperature}"
            )
        if self.pairing not in PAIRINGS:
            raise ValueError(f"pairing must be one of {PAIRINGS}, got {self.pairing!r}")
        if self.pairing in GREEDY_PAIRINGS and not self.greedy_first:
            raise ValueError(f"pairing {self.pairing!r} needs the greedy candidate (greedy_first)")

    def sampling(self) -> dict:
        """The fields that decide the candidates (all but the pair rule and the pairing):
        two configs that agree on them sample the same candidates."""
        rule = ("threshold", "margin", "pairing")
        return {k: v for k, v in dataclasses.asdict(self).items() if k not in rule}


def pair_candidates(
    rewards: np.ndarray, threshold: float = 3.0, margin: float = 0.5, pairing: str = "all"
) -> np.ndarray:
    """The preference pairs of every character's candidates.

    Parameters
    ----------
    rewards : (C, K) float array
        Total rewards of K candidates for each of C characters (candidate 0 the greedy one
        for the pairings of :data:`GREEDY_PAIRINGS`).
    threshold, margin : float
        The pair rule (:func:`~autoconnect_lite.dpo.pairs.preference_pairs`).
    pairing : str
        ``"all"`` keeps every pair of the rule, ``"beats_greedy"`` only those whose preferred
        side has a higher reward than candidate 0, ``"over_greedy"`` the pair of the rule
        (if any) between the best of candidates 1 ... K-1 and candidate 0, that best as
        the preferred side.

    Returns
    -------
    (P, 3) int64 array of ``(character, better candidate, worse candidate)`` rows.

    Examples
    --------
    >>> pair_candidates(np.array([[3.5, 4.2, 3.9], [3.5, 3.8, 2.0]]), pairing="over_greedy")
    array([[0, 1, 0]])
    """
    if pairing not in PAIRINGS:
        raise ValueError(f"pairing must be one of {PAIRINGS}, got {pairing!r}")
    rows = []
    for c, r in enumerate(np.asarray(rewards, dtype=np.float64)):
        if pairing == "over_greedy":
            best = 1 + int(np.argmax(r[1:]))
            # the rule on the two alone: [(0, 1)] when the best sample wins by the margin
            if preference_pairs([r[best], r[0]], threshold, margin) == [(0, 1)]:
                rows.append((c, best, 0))
            continue
        kept = preference_pairs(r, threshold, margin)
        if pairing == "beats_greedy":
            kept = [(g, b) for g, b in kept if r[g] > r[0]]
        rows += [(c, g, b) for g, b in kept]
    return np.asarray(rows, dtype=np.int64).reshape(-1, 3)


@dataclass
class PreferenceSet:
    """Candidates, their rewards and the preference pairs, as flat arrays.

    C characters, K candidates each, P pairs, N points per cloud, T longest sequence.

    Attributes
    ----------
    families : (C,) str array
    seeds : (C,) int64 array
    points : (C, N, 6) float32 array
        The point cloud (xyz + normal, normalized frame) each character's candidates were
        sampled from; DPO scores the sequences on the same cloud.
    gt_tokens : (C, T) int64 array
        Ground-truth token sequences, PAD-padded.
    candidate_tokens : (C, K, T) int64 array
        The sampled sequences, PAD-padded.
    rewards : (C, K) float64 array
        Total topology-aware reward of each candidate.
    pairs : (P, 3) int64 array
        ``(character, better candidate, worse candidate)`` rows.
    pad : int
        The padding token id.
    config : dict
        The :class:`PreferenceConfig` and the checkpoint it came from.
    """

    families: np.ndarray
    seeds: np.ndarray
    points: np.ndarray
    gt_tokens: np.ndarray
    candidate_tokens: np.ndarray
    rewards: np.ndarray
    pairs: np.ndarray
    pad: int
    config: dict

    def __len__(self) -> int:
        return len(self.pairs)

    def repaired(self, config: PreferenceConfig) -> PreferenceSet:
        """The same candidates paired by ``config``'s rule and pairing (the sampling fields
        of ``config`` must be the ones these candidates were drawn with)."""
        wanted = config.sampling()
        if any(self.config.get(k, v) != v for k, v in wanted.items()):
            raise ValueError(f"these candidates were sampled by {self.config}, not by {wanted}")
        pairs = pair_candidates(self.rewards, config.threshold, config.margin, config.pairing)
        return dataclasses.replace(
            self, pairs=pairs, config={**self.config, **dataclasses.asdict(config)}
        )

    @classmethod
    def concatenate(cls, sets) -> PreferenceSet:
        """The characters of several sets in order, as one set: sequences re-padded to the
        longest, pairs renumbered, the config that of the first set with ``count`` the total
        (the sets must share the checkpoint, the sampling recipe but its characters, and
        follow each other: each ``seed_start`` where the previous set ends)."""
        sets = list(sets)
        if not sets:
            raise ValueError("no preference sets to join")
        first = sets[0].config
        fixed = {k: v for k, v in first.items() if k not in ("count", "seed_start")}
        end = first["seed_start"]
        for s in sets:
            other = {k: v for k, v in s.config.items() if k not in ("count", "seed_start")}
            if other != fixed or s.pad != sets[0].pad:
                raise ValueError(f"cannot join preference sets of {first} and {s.config}")
            if s.config["seed_start"] != end:
                raise ValueError(
                    f"preference sets do not follow each other: one starts at seed "
                    f"{s.config['seed_start']}, the one before ends at {end}"
                )
            end += s.config["count"]
        longest = max(s.candidate_tokens.shape[-1] for s in sets)
        pad = sets[0].pad

        def padded(a: np.ndarray) -> np.ndarray:
            widths = [(0, 0)] * (a.ndim - 1) + [(0, longest - a.shape[-1])]
            return np.pad(a, widths, constant_values=pad)

        starts = np.cumsum([0] + [len(s.rewards) for s in sets[:-1]])
        pairs = [s.pairs + np.array([a, 0, 0]) for s, a in zip(sets, starts, strict=True)]
        return cls(
            families=np.concatenate([s.families for s in sets]),
            seeds=np.concatenate([s.seeds for s in sets]),
            points=np.concatenate([s.points for s in sets]),
            gt_tokens=np.concatenate([padded(s.gt_tokens) for s in sets]),
            candidate_tokens=np.concatenate([padded(s.candidate_tokens) for s in sets]),
            rewards=np.concatenate([s.rewards for s in sets]),
            pairs=np.concatenate(pairs).reshape(-1, 3).astype(np.int64),
            pad=pad,
            config={**first, "count": end - first["seed_start"]},
        )

    def candidate(self, c: int, k: int) -> list[int]:
        """Token list of candidate ``k`` of character ``c``."""
        return strip_padding(self.candidate_tokens[c, k], self.pad)

    def ground_truth(self, c: int) -> list[int]:
        """Ground-truth token list of character ``c``."""
        return strip_padding(self.gt_tokens[c], self.pad)

    def reward_gaps(self) -> np.ndarray:
        """(P,) reward of the better minus the worse side of every pair."""
        c, g, b = self.pairs.T
        return self.rewards[c, g] - self.rewards[c, b]

    def stats(self) -> dict[str, float]:
        """Summary of the set.

        Returns
        -------
        dict
            ``characters``, ``candidates``, ``pairs``, ``pairs_per_character``,
            ``characters_without_pairs`` (share), ``discarded_share`` (of all candidate
            pairs i < j), ``discarded_both_low_share`` and ``discarded_close_share``,
            ``reward_gap_mean``/``median``/``max``, ``candidate_reward_mean``,
            ``best_candidate_reward_mean``, ``preferred_reward_mean`` and
            ``dispreferred_reward_mean``; with ``greedy_first`` also ``greedy_reward_mean``,
            the sampled candidates' mean and best (``sampled_reward_mean``,
            ``best_sampled_reward_mean``, with two candidates or more), and the pairs the
            greedy candidate wins and loses (``greedy_preferred_pairs``,
            ``greedy_dispreferred_pairs``); with ``pairing="beats_greedy"`` also
            ``discarded_not_past_greedy_share``.
        """
        cfg = self.config
        r = self.rewards
        k = r.shape[1]
        i, j = np.triu_indices(k, 1)
        both_low = (r[:, i] < cfg["threshold"]) & (r[:, j] < cfg["threshold"])
        close = ~both_low & (np.abs(r[:, i] - r[:, j]) <= cfg["margin"])
        total_pairs = both_low.size
        per_char = (
            np.bincount(self.pairs[:, 0], minlength=len(r)) if len(self.pairs) else np.zeros(len(r))
        )
        gaps = self.reward_gaps() if len(self.pairs) else np.zeros(1)
        c, g, b = self.pairs.T if len(self.pairs) else (np.zeros(0, int),) * 3
        out = {
            "characters": len(r),
            "candidates": int(k),
            "pairs": len(self.pairs),
            "pairs_per_character": float(per_char.mean()),
            "characters_without_pairs": float((per_char == 0).mean()),
            "discarded_share": float(1 - len(self.pairs) / total_pairs),
            "discarded_both_low_share": float(both_low.mean()),
            "discarded_close_share": float(close.mean()),
            "reward_gap_mean": float(gaps.mean()),
            "reward_gap_median": float(np.median(gaps)),
            "reward_gap_max": float(gaps.max()),
            "candidate_reward_mean": float(r.mean()),
            "best_candidate_reward_mean": float(r.max(axis=1).mean()),
            "preferred_reward_mean": float(r[c, g].mean()) if len(c) else float("nan"),
            "dispreferred_reward_mean": float(r[c, b].mean()) if len(c) else float("nan"),
        }
        if cfg.get("pairing") == "beats_greedy":  # pairs of the rule not past greedy's reward
            rule = int((~both_low & ~close).sum())
            out["discarded_not_past_greedy_share"] = float((rule - len(self.pairs)) / total_pairs)
        if cfg.get("greedy_first"):
            out["greedy_reward_mean"] = float(r[:, 0].mean())
            if k > 1:
                out["sampled_reward_mean"] = float(r[:, 1:].mean())
                out["best_sampled_reward_mean"] = float(r[:, 1:].max(axis=1).mean())
            out["greedy_preferred_pairs"] = int((g == 0).sum())
            out["greedy_dispreferred_pairs"] = int((b == 0).sum())
        return out

    # ------------------------------------------------------------------ storage
    _ARRAYS = ("families", "seeds", "points", "gt_tokens", "candidate_tokens", "rewards", "pairs")

    def save(self, path) -> None:
        """Write an ``.npz`` (no pickles: the config is stored as JSON text)."""
        arrays = {k: getattr(self, k) for k in self._ARRAYS}
        np.savez(path, pad=np.int64(self.pad), config=np.asarray(json.dumps(self.config)), **arrays)

    @classmethod
    def load(cls, path) -> PreferenceSet:
        """Read a set written by :meth:`save`; ValueError naming what is missing."""
        with np.load(path, allow_pickle=False) as f:
            missing = [k for k in (*cls._ARRAYS, "pad", "config") if k not in f]
            if missing:
                raise ValueError(f"{path} is not a preference set (missing {missing})")
            return cls(
                **{k: f[k] for k in cls._ARRAYS},
                pad=int(f["pad"]),
                config=json.loads(str(f["config"])),
            )


def _padded(seqs: list[list[int]], pad: int, length: int) -> np.ndarray:
    """(len(seqs), length) int64 array of the sequences, right-padded with ``pad``."""
    out = np.full((len(seqs), length), pad, dtype=np.int64)
    for i, s in enumerate(seqs):
        out[i, : len(s)] = s
    return out


def build_preference_set(
    model, config: PreferenceConfig = PreferenceConfig(), batch: int = 16, progress: bool = True
) -> PreferenceSet:
    """Sample candidates for training characters, score them, keep the preference pairs.

    Parameters
    ----------
    model : RigFormer
        An Auto-Connect RigFormer (candidates are grammar-constrained).
    config : PreferenceConfig
    batch : int
        Characters generated together.
    progress : bool

    Returns
    -------
    PreferenceSet
    """
    cfg = model.config
    if not cfg.has_grammar:
        raise ValueError(f"preference data needs an Auto-Connect RigFormer, not {cfg.tokenizer!r}")
    tokenizer = make_tokenizer(cfg.tokenizer, cfg.bits)
    data = cached_character_set(config.count, config.seed_start, progress=progress)
    options = SamplingOptions(temperature=config.temperature, top_p=config.top_p, constrained=True)
    k = config.candidates
    points, gts, cands, rewards = [], [], [], []
    with tqdm(total=len(data), desc="preference data", disable=not progress) as bar:
        for start in range(0, len(data), batch):
            idx = range(start, min(start + batch, len(data)))
            pts = np.stack(
                [
                    data.point_cloud(
                        i, cfg.n_points, np.random.default_rng((config.seed, int(data.seeds[i])))
                    )
                    for i in idx
                ]
            )
            seed = config.seed * 1_000_003 + config.seed_start + start
            if config.greedy_first:
                greedy = generate(model, pts, 1, SamplingOptions(constrained=True))
                sampled = generate(model, pts, k - 1, options, seed=seed)
                seqs = [
                    s
                    for n in range(len(idx))
                    for s in (greedy[n], *sampled[n * (k - 1) : (n + 1) * (k - 1)])
                ]
            else:
                seqs = generate(model, pts, k, options, seed=seed)
            for n, i in enumerate(idx):
                gt = data.skeleton(i)
                mine = seqs[n * k : (n + 1) * k]
                r = RewardModel(gt).totals(decode_prediction(s, tokenizer).skeleton for s in mine)
                points.append(pts[n])
                gts.append(tokenizer.encode(gt))
                cands.append(mine)
                rewards.append(r)
            bar.update(len(idx))
    flat = [s for mine in cands for s in mine]
    longest = max(len(s) for s in (*gts, *flat))
    cand_arr = _padded(flat, tokenizer.PAD, longest).reshape(len(cands), k, longest)
    reward_arr = np.stack(rewards).astype(np.float64)
    return PreferenceSet(
        families=np.asarray(data.families, dtype=str),
        seeds=np.asarray(data.seeds, dtype=np.int64),
        points=np.stack(points),
        gt_tokens=_padded(gts, tokenizer.PAD, longest),
        candidate_tokens=cand_arr,
        rewards=reward_arr,
        pairs=pair_candidates(reward_arr, config.threshold, config.margin, config.pairing),
        pad=int(tokenizer.PAD),
        config=dataclasses.asdict(config),
    )


#: Characters per cache file: a larger preference set is sampled and stored in chunks of this
#: many consecutive characters, each its own file, so a longer set reuses the files of a
#: shorter one and separate processes can sample chunks side by side.
CHUNK = 1000


def cached_preference_set(
    checkpoint,
    config: PreferenceConfig = PreferenceConfig(),
    directory=None,
    progress: bool = True,
    device="cpu",
    chunk: int = CHUNK,
) -> tuple[PreferenceSet, list[Path]]:
    """The preference set of a checkpoint folder and a recipe, sampled once and cached.

    Each cache file holds the candidates and their rewards of up to ``chunk`` consecutive
    characters; it is named by the checkpoint's weights and the sampling fields of the
    chunk's recipe (:meth:`PreferenceConfig.sampling`), so recipes that differ only in the
    pair rule or the pairing share one sampling, and the pairs are drawn from the rewards on
    every load. A set of more characters is the chunks joined in order
    (:meth:`PreferenceSet.concatenate`): 6,000 characters from seed 0 reuse the file of the
    first 1,000. ``device`` is where the candidates are sampled when a chunk is built (a
    chunk sampled on a GPU may differ in the last bits from one sampled on the CPU).

    Returns
    -------
    (PreferenceSet, the cached ``.npz`` files it was read from, one per chunk)
    """
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1 character, got {chunk}")
    folder = Path(directory) if directory is not None else cache_dir()
    digest = weights_digest(checkpoint)
    model = None  # loaded once, for the first chunk that has to be sampled
    parts, paths = [], []
    for a in range(0, config.count, chunk):
        part = dataclasses.replace(
            config, count=min(chunk, config.count - a), seed_start=config.seed_start + a
        )
        recipe = hashlib.sha256(json.dumps(part.sampling(), sort_keys=True).encode())
        path = folder / f"candidates_{digest}_{recipe.hexdigest()[:12]}.npz"
        if path.is_file():  # paired by this recipe's rule (the file may have another)
            prefs = PreferenceSet.load(path).repaired(part)
        else:
            if model is None:
                model = load_checkpoint(checkpoint, device=device)
            prefs = build_preference_set(model, part, progress=progress)
            prefs.config["checkpoint_weights"] = digest
            folder.mkdir(parents=True, exist_ok=True)
            with atomic_path(path) as tmp:
                prefs.save(tmp)
        parts.append(prefs)
        paths.append(path)
    # the pair rule is per character, so the chunks' pairs joined are the whole set's
    return (parts[0] if len(parts) == 1 else PreferenceSet.concatenate(parts)), paths
