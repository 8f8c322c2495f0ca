"""Transformer building blocks shared by the shape encoder and the RigFormer decoder.

Written in the style of nanoGPT's ``model.py``: pre-norm residual blocks, fused projections,
``torch.nn.functional.scaled_dot_product_attention`` for the attention itself.

Explained in lesson 02.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F


def _split_heads(x: torch.Tensor, n_heads: int) -> torch.Tensor:
    """(B, T, C) -> (B, heads, T, C // heads)."""
    b, t, c = x.shape
    return x.view(b, t, n_heads, c // n_heads).transpose(1, 2)


def _merge_heads(x: torch.Tensor) -> torch.Tensor:
    """(B, heads, T, D) -> (B, T, heads * D)."""
    b, h, t, d = x.shape
    return x.transpose(1, 2).reshape(b, t, h * d)


class SelfAttention(nn.Module):
    """Multi-head self-attention, causal or not, with an optional key/value cache.

    Parameters
    ----------
    d_model, n_heads : int
    causal : bool
        Whether position ``t`` may only attend to positions ``<= t``.
    dropout : float
    """

    def __init__(self, d_model: int, n_heads: int, causal: bool, dropout: float = 0.0):
        super().__init__()
        self.qkv = nn.Linear(d_model, 3 * d_model)
        self.proj = nn.Linear(d_model, d_model)
        self.n_heads = n_heads
        self.causal = causal
        self.dropout = dropout

    def forward(self, x: torch.Tensor, cache: LayerCache | None = None) -> torch.Tensor:
        """Attend within ``x`` (B, T, C); with ``cache``, also to the cached past.

        With a cache, the new keys and values are appended to it, so feeding a sequence
        in pieces gives the same result as feeding it whole.
        """
        q, k, v = (_split_heads(t, self.n_heads) for t in self.qkv(x).chunk(3, dim=-1))
        past = 0
        if cache is not None:
            past = cache.length
            k, v = cache.append(k, v)
        t_new, t_all = q.shape[2], k.shape[2]
        drop = self.dropout if self.training else 0.0
        if self.causal and t_new > 1 and past > 0:
            # new query i sits at absolute position past + i and sees keys 0..past + i
            mask = torch.ones(t_new, t_all, dtype=torch.bool, device=x.device).tril(past)
            y = F.scaled_dot_product_attention(q, k, v, attn_mask=mask, dropout_p=drop)
        else:
            causal = self.causal and t_new > 1
            y = F.scaled_dot_product_attention(q, k, v, is_causal=causal, dropout_p=drop)
        return self.proj(_merge_heads(y))


class CrossAttention(nn.Module):
    """Multi-head attention from queries ``x`` to a context (the shape latents or points).

    The context's keys and values can be computed once (:meth:`context_kv`) and reused for
    every generated token.
    """

    def __init__(
        self, d_model: int, n_heads: int, dropout: float = 0.0, d_context: int | None = None
    ):
        super().__init__()
        self.q = nn.Linear(d_model, d_model)
        self.kv = nn.Linear(d_context or d_model, 2 * d_model)
        self.proj = nn.Linear(d_model, d_model)
        self.n_heads = n_heads
        self.dropout = dropout

    def context_kv(self, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, S, C) context -> keys and values, each (B, heads, S, C // heads)."""
        k, v = self.kv(context).chunk(2, dim=-1)
        return _split_heads(k, self.n_heads), _split_heads(v, self.n_heads)

    def forward(self, x: torch.Tensor, kv: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        """``x`` (B, T, C) attends to the precomputed context ``kv``."""
        q = _split_heads(self.q(x), self.n_heads)
        drop = self.dropout if self.training else 0.0
        y = F.scaled_dot_product_attention(q, kv[0], kv[1], dropout_p=drop)
        return self.proj(_merge_heads(y))


class MLP(nn.Module):
    """Position-wise feed-forward layer: Linear, GELU, Linear, dropout."""

    def __init__(self, d_model: int, ratio: int = 4, dropout: float = 0.0):
        super().__init__()
        self.fc = nn.Linear(d_model, ratio * d_model)
        self.proj = nn.Linear(ratio * d_model, d_model)
        self.drop = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.drop(self.proj(F.gelu(self.fc(x))))


class LayerCache:
    """Keys and values of one self-attention layer for the positions seen so far.

    Preallocated to ``max_len`` positions so a generation step writes in place.

    Parameters
    ----------
    batch, n_heads, max_len, head_dim : int
    dtype, device : torch dtype and device
    """

    def __init__(self, batch: int, n_heads: int, max_len: int, head_dim: int, dtype, device):
        self.k = torch.zeros(batch, n_heads, max_len, head_dim, dtype=dtype, device=device)
        self.v = torch.zeros_like(self.k)
        self.length = 0

    def append(self, k: torch.Tensor, v: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Store new (B, heads, t, D) keys/values; return all keys/values so far."""
        end = self.length + k.shape[2]
        if end > self.k.shape[2]:
            raise ValueError(
                f"the sequence grew to {end} tokens, past the cache's max_len {self.k.shape[2]}"
            )
        self.k[:, :, self.length : end] = k
        self.v[:, :, self.length : end] = v
        self.length = end
        return self.k[:, :, :end], self.v[:, :, :end]


class EncoderBlock(nn.Module):
    """Pre-norm non-causal self-attention block (the encoder's latent processor)."""

    def __init__(self, d_model: int, n_heads: int, mlp_ratio: int = 4, dropout: float = 0.0):
        super().__init__()
        self.ln1 = nn.LayerNorm(d_model)
        self.attn = SelfAttention(d_model, n_heads, causal=False, dropout=dropout)
        self.ln2 = nn.LayerNorm(d_model)
        self.mlp = MLP(d_model, mlp_ratio, dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + self.attn(self.ln1(x))
        return x + self.mlp(self.ln2(x))


class DecoderBlock(nn.Module):
    """Pre-norm decoder block: causal self-attention, cross-attention to the shape, MLP.

    With ``local=True`` a second cross-attention, to the local shape tokens, follows the first
    (its own layer norm; its output projection starts at zero, so a block that gains it
    computes exactly what it computed before until training moves it).
    """

    def __init__(
        self,
        d_model: int,
        n_heads: int,
        mlp_ratio: int = 4,
        dropout: float = 0.0,
        local: bool = False,
    ):
        super().__init__()
        self.ln1 = nn.LayerNorm(d_model)
        self.self_attn = SelfAttention(d_model, n_heads, causal=True, dropout=dropout)
        self.ln2 = nn.LayerNorm(d_model)
        self.cross_attn = CrossAttention(d_model, n_heads, dropout)
        self.ln_local = nn.LayerNorm(d_model) if local else None
        self.local_attn = CrossAttention(d_model, n_heads, dropout) if local else None
        self.ln3 = nn.LayerNorm(d_model)
        self.mlp = MLP(d_model, mlp_ratio, dropout)

    def forward(
        self, x, context_kv, cache: LayerCache | None = None, local_kv=None
    ) -> torch.Tensor:
        """``x`` (B, T, C); ``context_kv`` from ``self.cross_attn.context_kv(latents)``,
        ``local_kv`` from ``self.local_attn.context_kv(patch_tokens)`` (blocks with local
        attention only)."""
        x = x + self.self_attn(self.ln1(x), cache)
        x = x + self.cross_attn(self.ln2(x), context_kv)
        if self.local_attn is not None and self.ln_local is not None:
            x = x + self.local_attn(self.ln_local(x), local_kv)
        return x + self.mlp(self.ln3(x))
