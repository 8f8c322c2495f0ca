"""How likely a RigFormer finds given token sequences: per-sequence log-probabilities.

Two users: DPO (lesson 04) compares the policy's and the reference's log-probabilities of a
preferred and a dispreferred skeleton; rigging a new mesh (lesson 06) picks, among sampled
candidates, the one the model itself finds most likely (no ground truth at inference).

A sequence ``[BOS, t_1, ..., t_n, EOS]`` scores ``sum_k log p(t_k | t_<k, shape)`` over
every generated token (EOS included, BOS and the shape condition excluded; DESIGN §6).

Explained in lessons 04 and 06.
"""

from __future__ import annotations

import numpy as np
import torch

from ..tokenizer import Tokenizer, make_tokenizer, pad_sequences, stream_level_ids


def sequence_log_probs(
    logits: torch.Tensor, targets: torch.Tensor, mask: torch.Tensor
) -> torch.Tensor:
    """Sum of the log-probabilities of the target tokens of each sequence.

    Parameters
    ----------
    logits : (B, T, V) float tensor
        Next-token logits; ``logits[:, t]`` predicts ``targets[:, t]``.
    targets : (B, T) long tensor
        The tokens whose probability is scored (the sequence shifted by one).
    mask : (B, T) bool tensor
        True on generated tokens to count (EOS included); False on padding and on
        anything that is condition rather than output.

    Returns
    -------
    (B,) float tensor
        ``sum_t mask[b, t] * log p(targets[b, t])``.
    """
    if logits.shape[:2] != targets.shape or targets.shape != mask.shape:
        raise ValueError(
            f"shapes disagree: logits {tuple(logits.shape)}, targets {tuple(targets.shape)}, "
            f"mask {tuple(mask.shape)}"
        )
    logp = torch.log_softmax(logits.float(), dim=-1)
    picked = logp.gather(-1, targets.clamp_min(0).unsqueeze(-1)).squeeze(-1)
    return (picked * mask.to(picked.dtype)).sum(dim=-1)


def sequence_batch(token_lists, tokenizer: Tokenizer) -> dict[str, torch.Tensor]:
    """Right-padded tensors of token sequences, with their level ids.

    Parameters
    ----------
    token_lists : list of K sequences of int, each starting with BOS
    tokenizer : the model's tokenizer

    Returns
    -------
    dict with ``tokens`` (K, T) long, ``attention_mask`` (K, T) bool, ``level_ids`` (K, T) long.
    """
    if len(token_lists) == 0:
        raise ValueError("no token sequences to score")
    seqs = [[int(t) for t in s] for s in token_lists]
    for k, s in enumerate(seqs):
        if len(s) < 2 or s[0] != tokenizer.BOS:
            raise ValueError(f"sequence {k} must start with BOS and hold at least one more token")
    return pad_sequences(seqs, tokenizer.PAD, [stream_level_ids(s, tokenizer) for s in seqs])


def batch_log_probs(
    model, points: torch.Tensor, batch: dict[str, torch.Tensor], density=None
) -> torch.Tensor:
    """Per-sequence log-probabilities of a padded batch (differentiable).

    Parameters
    ----------
    model : RigFormer
    points : (K, N, 6) float tensor
        The shape condition of each sequence.
    batch : dict from :func:`sequence_batch` (``tokens``, ``attention_mask``, ``level_ids``)
    density : (K,) long tensor, optional
        The joint density of each sequence (:meth:`RigFormer.density_vectors`); None: standard.

    Returns
    -------
    (K,) float tensor: sum of ``log p`` over each sequence's tokens after BOS.
    """
    tokens, mask = batch["tokens"], batch["attention_mask"]
    if points.shape[0] != tokens.shape[0]:
        raise ValueError(f"{points.shape[0]} shapes for {tokens.shape[0]} sequences")
    logits = model(points, tokens, batch["level_ids"], density)
    return sequence_log_probs(logits[:, :-1], tokens[:, 1:], mask[:, 1:])


def sequence_log_likelihoods(
    model,
    points,
    token_lists,
    per_token: bool = False,
    batch_size: int = 32,
    density: str = "standard",
) -> np.ndarray:
    """Log-likelihood of each of K token sequences under a RigFormer (no gradients).

    Parameters
    ----------
    model : RigFormer
    points : (N, 6) or (K, N, 6) array or tensor
        One shape for all sequences, or one per sequence.
    token_lists : list of K sequences of int, each starting with BOS
    per_token : bool
        Divide each sum by the number of scored tokens (the mean log-probability per token),
        so long and short skeletons are compared on one footing.
    batch_size : int
        Sequences per forward pass.
    density : str
        The joint density the sequences are scored at
        (:data:`~autoconnect_lite.model.config.DENSITIES`; only ``standard`` for a model
        without a density condition).

    Returns
    -------
    (K,) float64 array.
    """
    cfg = model.config
    tokenizer = make_tokenizer(cfg.tokenizer, cfg.bits)
    device = next(model.parameters()).device
    pts = torch.as_tensor(np.asarray(points, dtype=np.float32)).to(device)
    k = len(token_lists)
    if pts.ndim == 2:
        pts = pts.unsqueeze(0).expand(k, -1, -1)
    if pts.ndim != 3 or pts.shape[0] != k or pts.shape[-1] != 6:
        raise ValueError(f"points must have shape (N, 6) or ({k}, N, 6), got {tuple(pts.shape)}")
    was_training = model.training
    model.eval()
    out = []
    with torch.no_grad():
        for start in range(0, k, batch_size):
            chunk = token_lists[start : start + batch_size]
            batch = {k: v.to(device) for k, v in sequence_batch(chunk, tokenizer).items()}
            cond = model.density_indices(density, len(chunk))
            lp = batch_log_probs(model, pts[start : start + len(chunk)], batch, cond)
            if per_token:
                lp = lp / batch["attention_mask"][:, 1:].sum(dim=1)
            out.append(lp.double().cpu().numpy())
    model.train(was_training)
    return np.concatenate(out)
