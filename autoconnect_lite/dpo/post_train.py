"""Stage 2: reward-guided DPO post-training of a RigFormer (§3.2, DESIGN §6).

The policy starts as a copy of the pre-trained checkpoint; the reference is that checkpoint,
frozen. Because the reference never changes (and the model has no dropout), its
log-probabilities of every preference pair are computed once before training, which is
exactly a frozen reference at the cost of one forward pass per pair. Each step draws a batch
of pairs and minimizes

    L = L_DPO(pairs) + lambda * L_SFT(ground truths of the pairs' characters)

with ``L_DPO`` the reward-weighted loss (``loss="reward_weighted"``, the paper), plain DPO
(``"plain"``, its ablation), IPO (``"ipo"``) or DPO-Positive (``"dpo_positive"``), the two
objectives that keep the preferred side's likelihood up (:mod:`autoconnect_lite.dpo.losses`),
or nothing (``"sft"``: the SFT term alone, a control that tells how much of a change is just
more supervised training); :data:`DPO_TERMS` maps each name to its term. ``L_SFT`` is the next-token loss on
the ground truths of the batch's characters, on the clouds their candidates were sampled from
(``sft_data="pairs"``, the paper), on fresh augmented examples of the checkpoint's own
pre-training characters (``"pretraining"``): with few characters in the pairs, the first
revisits the same inputs many times and overfits them; or on the pairs' preferred candidates
(``"chosen"``, as RPO, Pang et al. 2024, adds to DPO), which holds the preferred side's own
likelihood up while the margin grows. The log records the loss, both terms,
the implicit reward margins ``beta * [(log pi - log pi_ref)(y_g) - (...)(y_b)]``, the pair
accuracy (share of pairs with a positive margin) and validation rewards of greedy decoding.

Explained in lesson 04.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from ..model import lineage_from, load_checkpoint, next_token_loss, save_checkpoint
from ..model.likelihood import batch_log_probs, sequence_batch
from ..paths import shown_path
from ..pretrain.data import CharacterSet, cached_character_set, make_batch
from ..pretrain.sample import evaluate_on_zoo
from ..pretrain.training_data import checkpoint_training_data
from ..runs import RUN_LOG, RUN_SUMMARY, JsonlLog, parameter_groups, warmup_cosine, write_json
from ..tokenizer import Tokenizer, make_tokenizer
from ..zoo import VAL_SEED_START
from .losses import (
    dpo_loss,
    dpo_positive_loss,
    implicit_rewards,
    ipo_loss,
    reward_weighted_dpo_loss,
    stage2_loss,
)
from .preferences import PreferenceSet

#: The DPO term of each loss: ``(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta)``
#: -> a scalar tensor; ``"sft"`` has none (the SFT term alone).
DPO_TERMS = {
    "reward_weighted": reward_weighted_dpo_loss,
    "plain": lambda pg, pb, rg, rb, r_good, r_bad, beta: dpo_loss(pg, pb, rg, rb, beta),
    "ipo": lambda pg, pb, rg, rb, r_good, r_bad, beta: ipo_loss(pg, pb, rg, rb, beta),
    "dpo_positive": lambda pg, pb, rg, rb, r_good, r_bad, beta: dpo_positive_loss(
        pg, pb, rg, rb, beta
    ),
}
LOSSES = (*DPO_TERMS, "sft")
#: Where the SFT term's ground truths come from (:class:`DPOConfig`).
SFT_DATA = ("pairs", "pretraining", "chosen")


@dataclass(frozen=True)
class DPOConfig:
    """The post-training recipe.

    Attributes
    ----------
    loss : str
        ``"reward_weighted"`` (the paper), ``"plain"`` (standard DPO), ``"ipo"``,
        ``"dpo_positive"`` or ``"sft"`` (no DPO term).
    beta : float
        Tie to the reference (0.3 in the paper).
    sft_weight : float
        lambda, the weight of the next-token loss on the ground truth (1 in the paper).
    sft_data : str
        ``"pairs"``: the ground truths of the batch's pair characters, on their fixed clouds
        (the paper); ``"pretraining"``: as many fresh examples of the checkpoint's pre-training
        characters, augmented as in pre-training; ``"chosen"``: the batch pairs' preferred
        candidates, on their clouds.
    lr : float
        Peak learning rate (the paper divides its pre-training rate by 50 for this stage).
    weight_decay : float
        AdamW weight decay (the paper's 0.001).
    betas : tuple of float
        Adam moments (the paper's Adam defaults).
    warmup_steps : int
        Linear warm-up; then cosine decay to zero at ``steps``.
    epochs : float
        Passes over the preference pairs (5 in the paper); sets ``steps`` when that is 0.
    steps : int
        Optimizer steps (0 = from ``epochs``).
    pairs_per_step : int
        Preference pairs per batch.
    grad_clip : float
        Gradient-norm clip.
    seed : int
        Seed of the batch order.
    """

    loss: str = "reward_weighted"
    beta: float = 0.3
    sft_weight: float = 1.0
    sft_data: str = "pairs"
    lr: float = 2e-5
    weight_decay: float = 0.001
    betas: tuple[float, float] = (0.9, 0.999)
    warmup_steps: int = 20
    epochs: float = 5.0
    steps: int = 0
    pairs_per_step: int = 16
    grad_clip: float = 1.0
    seed: int = 0

    def __post_init__(self):
        if self.loss not in LOSSES:
            raise ValueError(f"loss must be one of {LOSSES}, got {self.loss!r}")
        if self.sft_data not in SFT_DATA:
            raise ValueError(f"sft_data must be one of {SFT_DATA}, got {self.sft_data!r}")
        if not (self.beta > 0 and self.lr > 0 and self.sft_weight >= 0):
            raise ValueError("beta and lr must be > 0 and sft_weight >= 0")
        if self.loss == "sft" and self.sft_weight == 0:
            raise ValueError("loss='sft' with sft_weight=0 trains nothing")
        if self.pairs_per_step < 1:
            raise ValueError(f"pairs_per_step must be >= 1, got {self.pairs_per_step}")

    def total_steps(self, n_pairs: int) -> int:
        """Optimizer steps for ``n_pairs`` preference pairs."""
        if self.steps:
            return self.steps
        return max(1, math.ceil(self.epochs * n_pairs / self.pairs_per_step))

    def learning_rate(self, step: int, total: int) -> float:
        """Linear warm-up, then cosine decay to 0 at ``total``."""
        return warmup_cosine(step, self.lr, 0.0, self.warmup_steps, total)


def pair_batch(prefs: PreferenceSet, tokenizer: Tokenizer, idx: np.ndarray, device="cpu") -> dict:
    """The tensors of preference pairs ``idx``: both sides of every pair in one batch, on
    ``device``.

    Returns
    -------
    dict with ``points`` (2P, N, 6) and ``sequences`` (a :func:`sequence_batch` of 2P rows:
    the P preferred sequences, then the P dispreferred ones), ``r_good``/``r_bad`` (P,), and
    ``chars`` (the distinct characters, for the SFT term).
    """
    c, g, b = prefs.pairs[idx].T
    points = torch.from_numpy(prefs.points[c]).to(device)
    sequences = sequence_batch(
        [prefs.candidate(ci, k) for ci, k in zip(c, g, strict=True)]
        + [prefs.candidate(ci, k) for ci, k in zip(c, b, strict=True)],
        tokenizer,
    )
    return {
        "points": torch.cat([points, points]),
        "sequences": {k: v.to(device) for k, v in sequences.items()},
        "r_good": torch.from_numpy(prefs.rewards[c, g]).float().to(device),
        "r_bad": torch.from_numpy(prefs.rewards[c, b]).float().to(device),
        "chars": np.unique(c),
    }


def pair_log_probs(model, batch: dict) -> tuple[torch.Tensor, torch.Tensor]:
    """(P,) log-probabilities of the preferred and of the dispreferred sides of a
    :func:`pair_batch`, from one forward pass."""
    lp = batch_log_probs(model, batch["points"], batch["sequences"])
    half = lp.shape[0] // 2
    return lp[:half], lp[half:]


@torch.no_grad()
def reference_log_probs(
    model, prefs: PreferenceSet, batch_size: int = 32, progress: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """(P,) log-probabilities of every pair's preferred and dispreferred sequence."""
    tokenizer = make_tokenizer(model.config.tokenizer, model.config.bits)
    device = next(model.parameters()).device
    was = model.training
    model.eval()
    good, bad = [], []
    for start in tqdm(
        range(0, len(prefs), batch_size),
        desc="reference log-probs",
        disable=not progress,
        leave=False,
    ):
        idx = np.arange(start, min(start + batch_size, len(prefs)))
        g, b = pair_log_probs(model, pair_batch(prefs, tokenizer, idx, device))
        good.append(g.double().cpu().numpy())
        bad.append(b.double().cpu().numpy())
    model.train(was)
    return np.concatenate(good), np.concatenate(bad)


def _teacher_forced_loss(model, points, batch: dict) -> torch.Tensor:
    """Mean next-token loss of ``model`` on a token ``batch`` (``tokens``, ``level_ids``,
    ``attention_mask``) conditioned on (B, N, 6) ``points``, on the model's device."""
    device = next(model.parameters()).device
    batch = {k: torch.as_tensor(v).to(device) for k, v in batch.items()}
    logits = model(torch.as_tensor(points).to(device), batch["tokens"], batch["level_ids"])
    return next_token_loss(logits, batch["tokens"], batch["attention_mask"])


def sft_term(model, prefs: PreferenceSet, tokenizer: Tokenizer, chars: np.ndarray) -> torch.Tensor:
    """Mean next-token loss on the ground truths of characters ``chars`` (their own clouds)."""
    batch = sequence_batch([prefs.ground_truth(c) for c in chars], tokenizer)
    return _teacher_forced_loss(model, prefs.points[chars], batch)


def chosen_sft_term(pol_good: torch.Tensor, batch: dict) -> torch.Tensor:
    """Mean next-token loss on the preferred sides of a :func:`pair_batch`, from their (P,)
    log-probabilities ``pol_good`` (:func:`pair_log_probs`): the pass that gives the DPO term
    gives this one too."""
    targets = batch["sequences"]["attention_mask"][: len(pol_good), 1:]
    return -pol_good.sum() / targets.sum()


def pretraining_sft_term(
    model, train_set: CharacterSet, tokenizer: Tokenizer, count: int, rng: np.random.Generator
) -> torch.Tensor:
    """Mean next-token loss on ``count`` fresh examples of the pre-training characters
    ``train_set``: random characters, each with a new point cloud and the checkpoint's
    pre-training augmentations."""
    cfg = model.config
    idx = rng.choice(len(train_set), size=count, replace=False)
    batch = make_batch(train_set, idx, cfg.n_points, tokenizer, cfg.augment, rng, cfg.max_len)
    return _teacher_forced_loss(model, batch.pop("points"), batch)


def sft_source(
    config: DPOConfig, init, prefs: PreferenceSet, tokenizer: Tokenizer, progress: bool = True
) -> Callable[[torch.nn.Module, dict, torch.Tensor], torch.Tensor] | None:
    """The SFT term of :attr:`DPOConfig.sft_data` as one callable ``(policy, batch, pol_good)
    -> loss`` for the loop of :func:`post_train` (``None`` when ``sft_weight`` is 0).

    ``"pairs"``: :func:`sft_term` on the batch's characters; ``"chosen"``:
    :func:`chosen_sft_term` from the preferred sides' log-probabilities; ``"pretraining"``:
    :func:`pretraining_sft_term` on the checkpoint's pre-training characters (built once
    here; its own generator, so the pair order is the same whatever the source).
    """
    if not config.sft_weight:
        return None
    if config.sft_data == "chosen":
        return lambda policy, batch, pol_good: chosen_sft_term(pol_good, batch)
    if config.sft_data == "pretraining":
        rng, data = np.random.default_rng((config.seed, 1)), checkpoint_training_data(init)
        train_set = cached_character_set(
            data.train_count,
            data.train_seed_start,
            progress=progress,
            shape=data.zoo_shape,
            families=data.training_families,
        )
        return lambda policy, batch, pol_good: pretraining_sft_term(
            policy, train_set, tokenizer, len(batch["chars"]), rng
        )
    return lambda policy, batch, pol_good: sft_term(policy, prefs, tokenizer, batch["chars"])


class _StepLog:
    """The training rows of :func:`post_train`: per-step figures averaged over ``every`` steps."""

    def __init__(self, log: JsonlLog, every: int, t0: float):
        self.log, self.every, self.t0 = log, every, t0
        self.rows: list[dict[str, float]] = []

    def add(self, done: int, total: int, row: dict, lr: float, grad_norm: float) -> None:
        self.rows.append(row)
        if done % self.every == 0 or done == total:
            means = {k: round(float(np.mean([r[k] for r in self.rows])), 5) for k in row}
            self.log.write(
                {
                    "kind": "train",
                    "step": done,
                    **means,
                    "lr": lr,
                    "grad_norm": round(grad_norm, 4),
                    "seconds": round(time.perf_counter() - self.t0, 1),
                }
            )
            self.rows = []


def _validate(model, seed_start: int, count: int) -> dict:
    report, extra, _ = evaluate_on_zoo(model, seed_start, count, progress=False)
    means = report.summary(extra)
    return {f"val_{k}": round(means[k], 5) for k in ("total", "cd_j2j", "r_ted", "r_hjs")}


def post_train(
    init,
    prefs: PreferenceSet,
    config: DPOConfig,
    out,
    log_every: int = 10,
    val_every: int = 100,
    val_count: int = 16,
    val_seed_start: int = VAL_SEED_START,
    progress: bool = True,
    device="cpu",
    dpo_term: Callable[..., torch.Tensor] | None = None,
) -> dict:
    """Fine-tune the checkpoint ``init`` on preference pairs; write a checkpoint to ``out``.

    The paper's loop (DESIGN §6): each step a batch of pairs, the DPO term of
    :data:`DPO_TERMS` chosen by ``config.loss`` (or ``dpo_term``) plus lambda times the SFT
    term of :func:`sft_source` chosen by ``config.sft_data``; the variants are those two parts.

    Parameters
    ----------
    init : path-like
        The pre-trained (reference) checkpoint folder.
    prefs : PreferenceSet
        Pairs sampled from that checkpoint (:func:`~autoconnect_lite.dpo.preferences.cached_preference_set`).
    config : DPOConfig
    out : path-like
        Checkpoint folder (``model.safetensors``, ``config.json``, ``dpo_config.json``,
        ``train_log.jsonl``, ``summary.json``).
    log_every, val_every : int
        Steps between log rows and validations (greedy decoding of ``val_count`` characters
        from ``val_seed_start``; 0 = only before and after).
    progress : bool
    device : str or torch.device
        Where the policy trains (the saved checkpoint is device-free safetensors).
    dpo_term : callable, optional
        The DPO term in place of ``DPO_TERMS[config.loss]``, called as those are,
        ``dpo_term(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta)`` on (P,)
        tensors, returning a scalar tensor to differentiate (lesson 04 trains with the
        student's loss this way). The summary's ``dpo_term_given`` records it.

    Returns
    -------
    dict: the run summary (also ``summary.json``).
    """
    if len(prefs) == 0:
        raise ValueError("the preference set holds no pairs: nothing to train on")
    if dpo_term is not None and config.loss == "sft":
        raise ValueError("dpo_term was given, but loss 'sft' trains without a DPO term")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(config.seed)
    policy = load_checkpoint(init, device=device)
    tokenizer = make_tokenizer(policy.config.tokenizer, policy.config.bits)
    ref_good, ref_bad = reference_log_probs(policy, prefs, progress=progress)
    policy.train()
    optimizer = torch.optim.AdamW(
        parameter_groups(policy, config.weight_decay), lr=config.lr, betas=config.betas
    )
    total = config.total_steps(len(prefs))
    rng = np.random.default_rng(config.seed)
    given = dpo_term is not None
    dpo_term_of = dpo_term if given else DPO_TERMS.get(config.loss)  # None for "sft"
    sft_of = sft_source(config, init, prefs, tokenizer, progress)
    order = np.zeros(0, dtype=np.int64)
    log = JsonlLog(out / RUN_LOG)
    t0 = time.perf_counter()
    steps = _StepLog(log, log_every, t0)
    first_val = {"kind": "val", "step": 0, **_validate(policy, val_seed_start, val_count)}
    log.write(first_val)
    last_val = first_val
    for step in tqdm(range(total), desc=f"train-dpo ({config.loss})", disable=not progress):
        if len(order) < config.pairs_per_step:
            order = np.concatenate([order, rng.permutation(len(prefs))])
        idx, order = order[: config.pairs_per_step], order[config.pairs_per_step :]
        for group in optimizer.param_groups:
            group["lr"] = config.learning_rate(step, total)
        pb = pair_batch(prefs, tokenizer, idx, device)
        pol_good, pol_bad = pair_log_probs(policy, pb)
        rg = torch.from_numpy(ref_good[idx]).to(pol_good)
        rb = torch.from_numpy(ref_bad[idx]).to(pol_good)
        zero = torch.zeros((), device=pol_good.device)
        dpo = (
            zero
            if dpo_term_of is None
            else dpo_term_of(pol_good, pol_bad, rg, rb, pb["r_good"], pb["r_bad"], config.beta)
        )
        if given and not (isinstance(dpo, torch.Tensor) and dpo.numel() == 1 and dpo.requires_grad):
            raise ValueError(
                f"dpo_term returned {type(dpo).__name__} {getattr(dpo, 'shape', '')}, expected a "
                "scalar tensor that carries the policy's gradient"
            )
        sft = zero if sft_of is None else sft_of(policy, pb, pol_good)
        loss = stage2_loss(dpo, sft, config.sft_weight)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = torch.nn.utils.clip_grad_norm_(policy.parameters(), config.grad_clip)
        optimizer.step()
        good_r, bad_r = implicit_rewards(pol_good.detach(), pol_bad.detach(), rg, rb, config.beta)
        margin = good_r - bad_r
        row = {
            "loss": loss.item(),
            "dpo": dpo.item(),
            "sft": sft.item(),
            "margin": float(margin.mean()),
            "accuracy": float((margin > 0).float().mean()),
            "chosen": float(good_r.mean()),
            "rejected": float(bad_r.mean()),
        }
        done = step + 1
        steps.add(done, total, row, config.learning_rate(step, total), float(grad_norm))
        if (val_every and done % val_every == 0) or done == total:
            last_val = {
                "kind": "val",
                "step": done,
                **_validate(policy, val_seed_start, val_count),
                "seconds": round(time.perf_counter() - t0, 1),
            }
            log.write(last_val)
    log.close()
    seconds = round(time.perf_counter() - t0, 1)
    save_checkpoint(
        policy,
        out,
        extra={
            "stage": "dpo",
            "init": shown_path(init),
            "lineage": lineage_from(init),
            "steps": total,
            "train_seconds": seconds,
            "data": checkpoint_training_data(init).to_dict(),  # what the policy was pre-trained on
        },
    )
    write_json(out / "dpo_config.json", dataclasses.asdict(config))
    summary = {
        "loss": config.loss,
        "dpo_term_given": given,
        "steps": total,
        "pairs": len(prefs),
        "train_seconds": seconds,
        "preference_stats": prefs.stats(),
        "val_before": first_val,
        "val_after": last_val,
    }
    write_json(out / RUN_SUMMARY, summary)
    return summary
