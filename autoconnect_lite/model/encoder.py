"""The shape encoder: surface points with normals -> a fixed set of latent vectors.

A small Perceiver (Jaegle et al. 2021) standing in for the paper's pre-trained Michelangelo
encoder, trained end to end with the decoder:

1. Fourier features of each point position, ``[x, sin(2^k pi x), cos(2^k pi x)]`` for
   ``k = 0 .. n_freqs - 1``, concatenated with the normal and embedded linearly;
2. ``n_latents`` learned query vectors cross-attend to all N embedded points, which
   compresses any number of points into a fixed-size summary;
3. a few self-attention blocks let the latents exchange information.

Each latent averages over hundreds of points, so the latents summarize the shape but cannot
say exactly where its surface is. :class:`LocalPatchEncoder` adds *local* shape tokens that
can: ``local_tokens`` centres spread over the surface by farthest-point sampling, each the
summary of its ``local_k`` nearest points (PointNet: a shared MLP of each point's offset from
the centre and its normal, max-pooled, then a linear layer) plus a Fourier embedding of the centre's position.
The decoder cross-attends to them in a second cross-attention of its own
(:class:`~autoconnect_lite.model.layers.DecoderBlock`).

Explained in lesson 02.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from .config import RigFormerConfig
from .layers import MLP, CrossAttention, EncoderBlock


class FourierFeatures(nn.Module):
    """Positional encoding of 3-D points at octave frequencies.

    Parameters
    ----------
    n_freqs : int
        Number of octaves ``k = 0 .. n_freqs - 1`` (frequency ``2^k * pi``).
    """

    freqs: torch.Tensor  # (n_freqs,) buffer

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


def farthest_point_indices(xyz: torch.Tensor, m: int) -> torch.Tensor:
    """Farthest-point sampling: ``m`` indices per cloud, each the point farthest from those
    already taken (the first is point 0).

    Parameters
    ----------
    xyz : (B, N, 3) tensor
    m : int
        Number of centres, ``1 <= m <= N``.

    Returns
    -------
    (B, m) long tensor of indices into ``N``.

    Examples
    --------
    >>> pts = torch.tensor([[[0.0, 0, 0], [0.1, 0, 0], [1.0, 0, 0], [0.5, 0, 0]]])
    >>> farthest_point_indices(pts, 3).tolist()
    [[0, 2, 3]]
    """
    b, n, _ = xyz.shape
    if not 1 <= m <= n:
        raise ValueError(f"cannot take {m} farthest points of a cloud of {n}")
    idx = torch.zeros(b, m, dtype=torch.long, device=xyz.device)
    nearest = torch.full((b, n), float("inf"), dtype=xyz.dtype, device=xyz.device)
    farthest = torch.zeros(b, dtype=torch.long, device=xyz.device)
    rows = torch.arange(b, device=xyz.device)
    for i in range(m):
        idx[:, i] = farthest
        centre = xyz[rows, farthest]  # (B, 3)
        nearest = torch.minimum(nearest, ((xyz - centre[:, None]) ** 2).sum(-1))
        farthest = nearest.argmax(dim=-1)
    return idx


class LocalPatchEncoder(nn.Module):
    """Local shape tokens: surface patches around farthest-point centres.

    Parameters
    ----------
    config : RigFormerConfig
        Uses ``d_model``, ``n_heads``, ``local_tokens`` (patches), ``local_k`` (points per
        patch), ``n_freqs``, ``mlp_ratio`` and ``dropout``.
    """

    #: Offsets from a patch centre are multiplied by this before the MLP: a patch of 32 of
    #: 2,048 points spans a few hundredths of the normalized frame, so this brings them near 1.
    OFFSET_SCALE = 20.0

    def __init__(self, config: RigFormerConfig):
        super().__init__()
        d = config.d_model
        self.n_patches = config.local_tokens
        self.k = config.local_k
        self.fourier = FourierFeatures(config.n_freqs)
        self.point_in = nn.Linear(6, d // 2)
        self.point_out = nn.Linear(d // 2, d)
        self.centre_embed = nn.Linear(self.fourier.out_dim, d)
        self.ln_patches = nn.LayerNorm(d)
        self.block = EncoderBlock(d, config.n_heads, config.mlp_ratio, config.dropout)
        self.ln_out = nn.LayerNorm(d)

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """(B, N, 6) points with normals -> (B, local_tokens, d_model) patch tokens.

        Clouds with fewer points than ``local_tokens`` or ``local_k`` are an error.
        """
        b, n, _ = points.shape
        if n < max(self.n_patches, self.k):
            raise ValueError(
                f"local shape tokens need at least {max(self.n_patches, self.k)} points, got {n}"
            )
        xyz = points[..., :3]
        rows = torch.arange(b, device=points.device)[:, None]
        centres = xyz[rows, farthest_point_indices(xyz, self.n_patches)]  # (B, M, 3)
        near = torch.cdist(centres, xyz).topk(self.k, dim=-1, largest=False).indices
        # point_in([offset * s, normal]) for every (patch, point) pair without building the
        # pairs' inputs: the layer is linear, so it is point_in([p s, n]) - W_offset c s
        scaled = torch.cat([xyz * self.OFFSET_SCALE, points[..., 3:]], dim=-1)
        per_point = self.point_in(scaled)  # (B, N, d / 2)
        centre_term = (centres * self.OFFSET_SCALE) @ self.point_in.weight[:, :3].T  # (B, M, d / 2)
        hidden = per_point[rows[:, :, None], near] - centre_term[:, :, None]  # (B, M, k, d / 2)
        feats = self.point_out(F.gelu(hidden).amax(dim=2))  # (B, M, d)
        tokens = self.ln_patches(feats + self.centre_embed(self.fourier(centres)))
        return self.ln_out(self.block(tokens))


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
