"""Solutions of lesson 02's exercises (02_rigformer.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_nucleus solutions/02_rigformer.py``. The
functions use only names the notebook has imported (``np``, ``torch``).
"""

import numpy as np
import torch


def my_learning_rate(step, lr, min_lr, warmup, total):
    """Linear warm-up to lr over `warmup` steps, then a cosine down to min_lr at `total`."""
    if step < warmup:
        return lr * (step + 1) / warmup
    progress = min((step - warmup) / max(total - warmup, 1), 1.0)
    return min_lr + 0.5 * (lr - min_lr) * (1 + np.cos(np.pi * progress))


def my_nucleus(probs, top_p):
    """Keep the most probable tokens until their mass reaches top_p; renormalize."""
    if top_p >= 1:
        return probs / probs.sum()
    order = np.argsort(-probs)
    sorted_p = probs[order]
    before = np.cumsum(sorted_p) - sorted_p  # mass of the tokens more probable than each
    keep = before < top_p
    out = np.zeros_like(probs)
    out[order[keep]] = sorted_p[keep]
    return out / out.sum()


def my_next_token_loss(logits, tokens, mask):
    """Mean cross-entropy of tokens[:, t + 1] under logits[:, t], over real target tokens."""
    target_mask = mask[:, 1:]  # a target counts when it is a real token (BOS never is one)
    return torch.nn.functional.cross_entropy(
        logits[:, :-1][target_mask], tokens[:, 1:][target_mask]
    )
