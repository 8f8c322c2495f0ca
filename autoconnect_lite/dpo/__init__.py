"""Reward-guided DPO (lesson 04): preference pairs, the preference data set, the losses and
the post-training loop.

- :mod:`.pairs`: which candidates of one input make a (better, worse) pair (DESIGN §6);
- :mod:`.losses`: plain and reward-weighted DPO, IPO and DPO-Positive, the stage-2 loss;
- :mod:`.preferences`: sampled candidates, their rewards and pairs, cached;
- :mod:`.post_train`: DPO post-training of a pre-trained RigFormer.

Explained in lesson 04.
"""

from .losses import (
    dpo_loss,
    dpo_positive_loss,
    implicit_rewards,
    ipo_loss,
    reward_weighted_dpo_loss,
    sequence_log_probs,
    stage2_loss,
)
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
