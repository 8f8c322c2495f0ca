"""Reward-guided DPO: the losses of the paper's post-training stage (DESIGN §6).

For one input ``x`` with a preferred skeleton sequence ``y_g`` and a dispreferred ``y_b``,
the policy ``pi`` and the frozen reference ``pi_ref`` give per-sequence log-probabilities
(summed over the generated tokens, EOS included, shape condition excluded). Plain DPO is

    L_DPO = -log sigma( beta * [(log pi(y_g) - log pi_ref(y_g)) - (log pi(y_b) - log pi_ref(y_b))] )

and the reward-guided variant multiplies each pair's term by the reward gap
``r(y_g) - r(y_b)``, so pairs that differ a lot pull harder. Stage 2 adds
``lambda * L_SFT``, the next-token loss on the ground-truth sequence.

Two skeletons of one mesh share long prefixes, and on such pairs DPO can lower the preferred
side's likelihood too, as long as the dispreferred side's falls faster (likelihood
displacement). Two objectives keep it up, measured by the course as variants of the paper's:

- **IPO** (Azar et al. 2023) regresses the margin ``h`` onto a fixed target instead of
  pushing it without bound: ``L_IPO = (h - 1 / (2 beta))^2``, with ``h`` the log-ratio
  margin ``(log pi - log pi_ref)(y_g) - (log pi - log pi_ref)(y_b)``;
- **DPO-Positive** (Pal et al. 2024) subtracts a penalty whenever the preferred side falls
  below the reference: ``L_DPOP = -log sigma(beta * [h - lam * max(0, log pi_ref(y_g) -
  log pi(y_g))])``.

Explained in lesson 04.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from ..model.likelihood import sequence_log_probs
from .pairs import preference_pairs

__all__ = [
    "dpo_loss",
    "dpo_positive_loss",
    "implicit_rewards",
    "ipo_loss",
    "preference_pairs",
    "reward_weighted_dpo_loss",
    "sequence_log_probs",
    "stage2_loss",
]


def implicit_rewards(
    pol_good: torch.Tensor,
    pol_bad: torch.Tensor,
    ref_good: torch.Tensor,
    ref_bad: torch.Tensor,
    beta: float = 0.3,
) -> tuple[torch.Tensor, torch.Tensor]:
    """DPO's implicit rewards ``beta * (log pi - log pi_ref)`` of both sides, each (P,)."""
    return beta * (pol_good - ref_good), beta * (pol_bad - ref_bad)


def _check_pairs(*tensors: torch.Tensor) -> None:
    shape = tensors[0].shape
    if len(shape) != 1 or shape[0] == 0:
        raise ValueError(f"expected a non-empty (P,) tensor per argument, got {tuple(shape)}")
    for t in tensors[1:]:
        if t.shape != shape:
            raise ValueError(f"all arguments must have shape {tuple(shape)}, got {tuple(t.shape)}")


def _margin(pol_good, pol_bad, ref_good, ref_bad) -> torch.Tensor:
    """The checked (P,) log-ratio margin ``(pol_good - ref_good) - (pol_bad - ref_bad)``."""
    _check_pairs(pol_good, pol_bad, ref_good, ref_bad)
    return (pol_good - ref_good) - (pol_bad - ref_bad)


def dpo_loss(
    pol_good: torch.Tensor,
    pol_bad: torch.Tensor,
    ref_good: torch.Tensor,
    ref_bad: torch.Tensor,
    beta: float = 0.3,
) -> torch.Tensor:
    """Plain DPO loss, the mean over P pairs of ``-log sigma(beta * margin)``.

    Parameters
    ----------
    pol_good, pol_bad, ref_good, ref_bad : (P,) float tensors
        Per-sequence log-probabilities under the policy and the reference.
    beta : float
        Strength of the tie to the reference (0.3 in the paper).

    Returns
    -------
    scalar tensor
    """
    margin = _margin(pol_good, pol_bad, ref_good, ref_bad)
    return -F.logsigmoid(beta * margin).mean()


def reward_weighted_dpo_loss(
    pol_good: torch.Tensor,
    pol_bad: torch.Tensor,
    ref_good: torch.Tensor,
    ref_bad: torch.Tensor,
    r_good: torch.Tensor,
    r_bad: torch.Tensor,
    beta: float = 0.3,
) -> torch.Tensor:
    """The paper's reward-guided DPO loss (DESIGN §6).

    ``mean_p  -log sigma(beta * [(pol_good - ref_good) - (pol_bad - ref_bad)]) * (r_good - r_bad)``

    Parameters
    ----------
    pol_good, pol_bad, ref_good, ref_bad : (P,) float tensors
        Per-sequence log-probabilities (summed over generated tokens, EOS included).
    r_good, r_bad : (P,) float tensors
        Topology-aware rewards of the two sides; the gap weights each pair.
    beta : float

    Returns
    -------
    scalar tensor
    """
    _check_pairs(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad)
    margin = _margin(pol_good, pol_bad, ref_good, ref_bad)
    gap = (r_good - r_bad).to(margin.dtype)
    return (-F.logsigmoid(beta * margin) * gap).mean()


def ipo_loss(
    pol_good: torch.Tensor,
    pol_bad: torch.Tensor,
    ref_good: torch.Tensor,
    ref_bad: torch.Tensor,
    beta: float = 0.3,
) -> torch.Tensor:
    """IPO: the mean over P pairs of ``(h - 1 / (2 beta))^2``, ``h`` the log-ratio margin.

    Parameters
    ----------
    pol_good, pol_bad, ref_good, ref_bad : (P,) float tensors
        Per-sequence log-probabilities under the policy and the reference.
    beta : float
        > 0; the margin's target is ``1 / (2 beta)``.

    Returns
    -------
    scalar tensor

    Examples
    --------
    >>> z = torch.zeros(2)
    >>> float(ipo_loss(z + 1, z, z, z, beta=0.5))  # h = 1 is exactly the target 1 / (2 * 0.5)
    0.0
    """
    if not beta > 0:
        raise ValueError(f"IPO needs beta > 0, got {beta}")
    margin = _margin(pol_good, pol_bad, ref_good, ref_bad)
    return ((margin - 1.0 / (2.0 * beta)) ** 2).mean()


def dpo_positive_loss(
    pol_good: torch.Tensor,
    pol_bad: torch.Tensor,
    ref_good: torch.Tensor,
    ref_bad: torch.Tensor,
    beta: float = 0.3,
    lam: float = 50.0,
) -> torch.Tensor:
    """DPO-Positive: ``mean_p -log sigma(beta * [h - lam * max(0, ref_good - pol_good)])``.

    The penalty is zero while the policy gives the preferred side at least the reference's
    log-probability, so it only acts when DPO would pull the preferred side down.

    Parameters
    ----------
    pol_good, pol_bad, ref_good, ref_bad : (P,) float tensors
    beta : float
    lam : float
        Weight of the penalty (50 in Pal et al.), >= 0; 0 gives plain DPO.

    Returns
    -------
    scalar tensor
    """
    if not lam >= 0:
        raise ValueError(f"DPO-Positive needs lam >= 0, got {lam}")
    margin = _margin(pol_good, pol_bad, ref_good, ref_bad)
    penalty = torch.clamp(ref_good - pol_good, min=0)
    return -F.logsigmoid(beta * (margin - lam * penalty)).mean()


def stage2_loss(dpo_term: torch.Tensor, sft_term: torch.Tensor, lam: float = 1.0) -> torch.Tensor:
    """Stage-2 objective: the DPO term plus ``lam`` times the SFT next-token loss."""
    return dpo_term + lam * sft_term
