"""Solutions of lesson 04's exercises (04_reward_guided_dpo.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_dpo_loss solutions/04_reward_guided_dpo.py``.
"""

import numpy as np
import torch


def my_dpo_loss(pol_good, pol_bad, ref_good, ref_bad, r_good, r_bad, beta=0.3):
    """mean over pairs of -log sigma(beta * margin) * (r_good - r_bad), in torch (it trains)."""
    margin = (pol_good - ref_good) - (pol_bad - ref_bad)
    neg_log_sigmoid = -torch.nn.functional.logsigmoid(beta * margin)  # stable: log(1 + e^-x)
    return (neg_log_sigmoid * (r_good - r_bad)).mean()


def my_margin_gradient(margin, gap, beta=0.3):
    """d/dm [-log sigma(beta m) gap] = -beta sigma(-beta m) gap."""
    sigma_neg = 0.5 * (1 - np.tanh(0.5 * beta * margin))  # sigma(-beta m), without overflow
    return -beta * sigma_neg * gap
