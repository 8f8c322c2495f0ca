"""Solutions of lesson 02's exercises (02_rigformer.ipynb), one function per exercise.

Reveal one in the notebook with ``%load -s my_nucleus solutions/02_rigformer.py``. The
functions use only names the notebook has imported (``np``, ``torch``).
"""

import numpy as np
import torch


def my_sampling_step(logits, allowed, temperature, top_p):
    """The grammar mask, then greedy (one-hot) or the tempered softmax cut to the nucleus."""
    logits = logits.masked_fill(~allowed, float("-inf"))
    if temperature == 0:
        probs = torch.zeros_like(logits)
        return probs.scatter(1, logits.argmax(dim=1, keepdim=True), 1.0)
    probs = torch.softmax(logits / temperature, dim=1)
    sorted_p, order = probs.sort(dim=1, descending=True)
    before = sorted_p.cumsum(dim=1) - sorted_p  # mass of the tokens more probable than each
    keep = torch.zeros_like(probs, dtype=torch.bool).scatter(1, order, before < top_p)
    probs = probs.masked_fill(~keep, 0.0)
    return probs / probs.sum(dim=1, keepdim=True)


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
