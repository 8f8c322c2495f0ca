"""The shape encoder: surface points with normals -> a fixed set of latent vectors.

A small Perceiver (Jaegle et al. 2021) standing in for the paper's pre-trained Michelangelo
encoder, trained end to end with the decoder:

1. Fourier features of each point position, ``[x, sin(2^k pi x), cos(2^k pi x)]`` for
   ``k = 0 .. n_freqs - 1``, concatenated with the normal and embedded linearly;
2. ``n_latents`` learned query vectors cross-attend to all N embedded points, which
   compresses any number of points into a fixed-size summary;
3. a few self-attention blocks let the latents exchange information.

Explained in lesson 02.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from .config import RigFormerConfig
from .layers import MLP, CrossAttention, EncoderBlock


class FourierFeatures(nn.Module):
    """Positional encoding of 3-D points at octave frequencies.

    Parameters
    ----------
    n_freqs : int
        Number of octaves ``k = 0 .. n_freqs - 1`` (frequency ``2^k * pi``).
    """

    def __init__(self, n_freqs: int):
        super().__init__()
        self.register_buffer("freqs", math.pi * 2.0 ** torch.arange(n_freqs), persistent=False)

    @property
    def out_dim(self) -> int:
        return 3 * (1 + 2 * len(self.freqs))

    def forward(self, xyz: torch.Tensor) -> torch.Tensor:
        """(B, N, 3) -> (B, N, 3 (1 + 2 n_freqs))."""
        angles = (xyz.unsqueeze(-1) * self.freqs).flatten(-2)  # (B, N, 3 F)
        return torch.cat([xyz, angles.sin(), angles.cos()], dim=-1)


class PointEncoder(nn.Module):
    """Perceiver-style encoder of a point cloud with normals.

    Parameters
    ----------
    config : RigFormerConfig
        Uses ``d_model``, ``n_heads``, ``n_latents``, ``encoder_layers``, ``n_freqs``,
        ``mlp_ratio`` and ``dropout``.
    """

    def __init__(self, config: RigFormerConfig):
        super().__init__()
        d = config.d_model
        self.fourier = FourierFeatures(config.n_freqs)
        self.embed = nn.Linear(self.fourier.out_dim + 3, d)
        self.latents = nn.Parameter(torch.randn(config.n_latents, d) * 0.02)
        self.ln_points = nn.LayerNorm(d)
        self.ln_latents = nn.LayerNorm(d)
        self.cross = CrossAttention(d, config.n_heads, config.dropout)
        self.ln_cross_mlp = nn.LayerNorm(d)
        self.cross_mlp = MLP(d, config.mlp_ratio, config.dropout)
        self.blocks = nn.ModuleList(
            EncoderBlock(d, config.n_heads, config.mlp_ratio, config.dropout)
            for _ in range(config.encoder_layers)
        )
        self.ln_out = nn.LayerNorm(d)

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """Encode a batch of point clouds.

        Parameters
        ----------
        points : (B, N, 6) float tensor
            Positions (normalized frame) in ``[..., :3]``, unit normals in ``[..., 3:]``.

        Returns
        -------
        (B, n_latents, d_model) tensor
            The shape condition the decoder cross-attends to.
        """
        if points.ndim != 3 or points.shape[-1] != 6:
            raise ValueError(
                f"points must have shape (B, N, 6) (xyz + normal), got {tuple(points.shape)}"
            )
        feats = torch.cat([self.fourier(points[..., :3]), points[..., 3:]], dim=-1)
        x = self.ln_points(self.embed(feats))
        lat = self.latents.unsqueeze(0).expand(points.shape[0], -1, -1)
        lat = lat + self.cross(self.ln_latents(lat), self.cross.context_kv(x))
        lat = lat + self.cross_mlp(self.ln_cross_mlp(lat))
        for block in self.blocks:
            lat = block(lat)
        return self.ln_out(lat)
