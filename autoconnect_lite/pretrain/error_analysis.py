"""Where a RigFormer's joint error comes from: placing the joints, or choosing the tree.

Free-running greedy decoding makes two kinds of mistake at once: it may write the wrong tree
(a missing finger, an extra spine joint, legs attached one level too deep) and it may put the
joints of a right tree in the wrong place. Teacher forcing separates the two. Feed the model
the ground-truth token stream and, at every coordinate position, take its most likely bin given
the true prefix: the result is the ground-truth tree with the model's own coordinates. Its
CD-J2J to the ground truth is the **placement** error alone; what free-running decoding adds on
top of it comes from writing a different tree (and from early mistakes the model then builds on).

Explained in lesson 02's appendix (``notebooks/appendix_pretraining.ipynb``); the figures of the shipped checkpoint are in its README.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..model.likelihood import sequence_batch
from ..scoring.metrics import cd_j2j
from ..skeleton import Skeleton
from ..tokenizer import make_tokenizer
from ..zoo import character_specs, make_character
from .sample import SamplingOptions, predict_skeletons, shape_points


def teacher_forced_skeletons(model, points, skeletons) -> tuple[list[Skeleton], np.ndarray]:
    """Ground-truth trees with the joints where the model, teacher-forced, puts them.

    Parameters
    ----------
    model : RigFormer
        An Auto-Connect model. (In a Magic-hier stream half the coordinates repeat a parent
        written earlier, which teacher forcing lets the model copy from the true prefix: the
        figure would not measure placement, so such models are refused.)
    points : (K, N, 6) array or tensor
        The shape condition of each character.
    skeletons : list of K Skeleton
        Ground truths (normalized frame).

    Returns
    -------
    placed : list of K Skeleton
        Each ground truth's token stream with every coordinate token replaced by the model's
        argmax given the true prefix, decoded: the tree of ``tokenizer.decode(encode(gt))``,
        joints at the model's bins. Where the model's argmax is not a coordinate (it would
        have closed the level there), the true bin is kept.
    bin_errors : (C,) int array
        ``|argmax bin - true bin|`` of every coordinate token of the K streams (C of them),
        the true bin counted where the argmax was not a coordinate.
    """
    cfg = model.config
    if not cfg.has_grammar:
        raise ValueError(
            f"teacher-forced placement needs an Auto-Connect RigFormer, not {cfg.tokenizer!r}"
        )
    tokenizer = make_tokenizer(cfg.tokenizer, cfg.bits)
    pts = torch.as_tensor(np.asarray(points, dtype=np.float32))
    if pts.ndim != 3 or pts.shape[0] != len(skeletons) or pts.shape[-1] != 6:
        raise ValueError(f"points must have shape ({len(skeletons)}, N, 6), got {tuple(pts.shape)}")
    streams = [tokenizer.encode(sk) for sk in skeletons]
    batch = sequence_batch(streams, tokenizer)
    was_training = model.training
    model.eval()
    with torch.no_grad():
        best = model(pts, batch["tokens"], batch["level_ids"]).argmax(-1).numpy()
    model.train(was_training)
    n_bins = 2**cfg.bits
    placed, errors = [], []
    for k, stream in enumerate(streams):
        true = np.asarray(stream)
        guess = best[k, : len(stream) - 1]  # position t predicts token t + 1
        is_coord = true[1:] < n_bins
        chosen = np.where(guess < n_bins, guess, true[1:])
        new = true.copy()
        new[1:][is_coord] = chosen[is_coord]
        errors.append(np.abs(new[1:][is_coord] - true[1:][is_coord]))
        placed.append(tokenizer.decode(new.tolist()))
    return placed, np.concatenate(errors)


@dataclass
class ErrorSplit:
    """CD-J2J of free-running decoding beside that of teacher-forced placement.

    Attributes
    ----------
    ids : list of K str
        ``family/seed`` of each character.
    placement : (K,) float array
        CD-J2J of :func:`teacher_forced_skeletons` (the true tree, the model's joints).
    free : (K,) float array
        CD-J2J of greedy, grammar-constrained decoding (what ``evaluate-rig`` scores).
    bin_errors : (C,) int array
        Teacher-forced bin error of every coordinate token.
    """

    ids: list
    placement: np.ndarray
    free: np.ndarray
    bin_errors: np.ndarray

    def summary(self) -> dict[str, float]:
        """Means in normalized units and the bin-error distribution."""
        e = self.bin_errors
        return {
            "count": len(self.ids),
            "cd_j2j_free": float(self.free.mean()),
            "cd_j2j_placement": float(self.placement.mean()),
            "bin_error_mean": float(e.mean()),
            "bin_error_median": float(np.median(e)),
            "bin_error_within_1": float((e <= 1).mean()),
            "bin_error_over_8": float((e > 8).mean()),
        }


def error_split(
    model,
    seed_start: int,
    count: int,
    batch: int = 16,
    free=None,
    shape: str = "base",
    pose: str = "rest",
    families=None,
) -> ErrorSplit:
    """:class:`ErrorSplit` over zoo characters ``(FAMILIES[i % F], seed_start + i)``.

    The points are those :func:`autoconnect_lite.pretrain.sample.evaluate_on_zoo` draws, so ``free``
    matches its CD-J2J rows.

    Parameters
    ----------
    free : autoconnect_lite.scoring.reports.Report, optional
        The report of :func:`~autoconnect_lite.pretrain.sample.evaluate_on_zoo` on the same characters
        with greedy, constrained decoding: its CD-J2J rows are taken instead of decoding again.
    shape, pose : str
        The zoo knobs of the characters (``make_character(..., pose=pose, shape=shape)``).
    families : sequence of str, optional
        The families that take turns (default all), as in ``evaluate_on_zoo``.
    """
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    specs = character_specs(count, seed_start, families)
    ids = [f"{family}/{s}" for family, s in specs]
    if free is not None and free.ids != ids:
        raise ValueError("the given report is not of the same characters")
    placement, decoded, errors = [], [], []
    for start in range(0, count, batch):
        chunk = specs[start : start + batch]
        chars = [make_character(f, s, pose=pose, shape=shape) for f, s in chunk]
        pts = np.stack(
            [
                shape_points(c.mesh, model.config.n_points, s)
                for c, (_, s) in zip(chars, chunk, strict=True)
            ]
        )
        gts = [c.skeleton for c in chars]
        placed, e = teacher_forced_skeletons(model, pts, gts)
        placement += [cd_j2j(tf, gt) for tf, gt in zip(placed, gts, strict=True)]
        errors.append(e)
        if free is None:
            preds = predict_skeletons(model, pts, 1, SamplingOptions(constrained=True))
            decoded += [cd_j2j(pred.skeleton, gt) for pred, gt in zip(preds, gts, strict=True)]
    free_cd = free.column("cd_j2j") if free is not None else np.asarray(decoded)
    return ErrorSplit(ids, np.asarray(placement), free_cd, np.concatenate(errors))
