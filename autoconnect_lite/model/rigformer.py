"""RigFormer: a shape-conditioned decoder-only transformer over skeleton tokens (§3.1).

Each input token is embedded as the sum of three vectors,

    h_t = E_token[tau_t] + E_position[t] + E_level[l_t],

where ``l_t`` is the token's skeleton level (DESIGN §3: root segment 0, BOS level 0, EOS
the deepest level; levels beyond the table share its last row): :func:`decoder_input`, which
:attr:`RigFormer.decoder_input` names (lesson 07 puts the student's there). The level
position embedding tells the network which level of the tree
it is writing (``level_embedding=False`` in the config drops ``E_level``: the ablation of
lesson 02). The blocks apply causal self-attention over the tokens so far,
cross-attention to the shape latents of :class:`PointEncoder`, and an MLP. Training
minimizes the next-token loss

    L = - sum_t log p(tau_{t+1} | tau_{<=t}, l_{<=t}, c_g).

With ``n_densities > 0``, the decoder is also told the joint density asked for: a learned
vector ``E_density[c]`` is added to the input of every position, ``h_t + E_density[c]`` (it
starts at zero, so a model warm-started from one without it begins exactly where that one
was).

With ``parent_embedding`` in the config, the decoder is also told where the joint whose
children it is writing lies: ``h_t + W_parent phi(p_t)``, with ``p_t`` the position of the
joint ``k_t`` that owns the block the next token belongs to (the number of ``E1`` so far,
:func:`~autoconnect_lite.tokenizer.batched.block_parents`; zero in the root's level) and
``phi`` the Fourier features of the shape encoder. Without it the network can tell whose
children it is writing only by counting ``E1`` tokens along a level. ``W_parent`` starts at
zero, so a model warm-started from one without it begins exactly where that one was.

With ``local_tokens > 0`` in the config, the shape condition also holds local shape tokens
(:class:`~autoconnect_lite.model.encoder.LocalPatchEncoder`): :meth:`RigFormer.encode` returns
the latents followed by the patch tokens, and every block cross-attends to the two in turn.

For generation, :meth:`RigFormer.start` returns a :class:`DecodeState` that holds the
shape's cross-attention keys/values and a key/value cache of the self-attention, so each new
token costs one position instead of re-running the whole prefix.

Explained in lesson 02.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import torch
from torch import nn
from torch.nn import functional as F

from ..skeleton import dequantize
from ..tokenizer.batched import block_parents
from .config import STANDARD_DENSITY, RigFormerConfig, density_index
from .encoder import FourierFeatures, LocalPatchEncoder, PointEncoder
from .layers import DecoderBlock, LayerCache


def decoder_input(
    token_table: torch.Tensor,
    position_table: torch.Tensor,
    level_table: torch.Tensor | None,
    tokens: torch.Tensor,
    level_ids: torch.Tensor,
    start: int = 0,
) -> torch.Tensor:
    """The decoder's input ``h_t = E_token[tau_t] + E_position[start + t] + E_level[l_t]``.

    Parameters
    ----------
    token_table : (V, d) tensor
        One row per token id.
    position_table : (max_len, d) tensor
        One row per position in the sequence.
    level_table : (L, d) tensor or None
        One row per skeleton level; levels at or beyond ``L`` read row ``L - 1``. ``None``
        for a model without the level embedding (no level term).
    tokens, level_ids : (B, T) long tensors
        The tokens and their levels.
    start : int
        Position of the first of the T tokens (a cached decoding step feeds one new token
        at the position it has in the sequence).

    Returns
    -------
    (B, T, d) tensor

    Explained in lesson 07 (its central exercise).
    """
    positions = torch.arange(start, start + tokens.shape[1], device=tokens.device)
    x = token_table[tokens] + position_table[positions]
    if level_table is not None:
        x = x + level_table[level_ids.clamp(0, len(level_table) - 1)]
    return x


#: A function like :func:`decoder_input`.
DecoderInput = Callable[..., torch.Tensor]


@dataclass
class DecodeState:
    """What generation keeps between steps.

    Attributes
    ----------
    context_kv : list of (k, v)
        Per decoder block, the cross-attention keys/values of the shape latents.
    local_kv : list of (k, v) or None
        Per decoder block, the keys/values of the local shape tokens (``None`` for a model
        without them).
    caches : list of LayerCache or None
        Per block, the self-attention cache (``None`` when decoding without a cache).
    position : int
        Number of tokens fed so far.
    density : (B, d_model) tensor or None
        ``E_density`` of each sequence's joint density, added to every decoder input
        (``None`` for a model without the condition).
    history : (B, position) long tensor or None
        The tokens fed so far, kept by a cached state of a model with the parent embedding
        (which reads the whole prefix to find each block's parent).
    """

    context_kv: list
    caches: list | None
    position: int = 0
    local_kv: list | None = None
    density: torch.Tensor | None = None
    history: torch.Tensor | None = None


class RigFormer(nn.Module):
    """Shape encoder + causal decoder.

    Parameters
    ----------
    config : RigFormerConfig

    Attributes
    ----------
    decoder_input : callable
        What :meth:`embed` computes the decoder's input with, called as :func:`decoder_input`
        (the default) is: replace it to run the model on another definition (lesson 07 runs
        the student's: ``paper.tables.evaluate_rig_checkpoints(decoder_input=)`` sets it on
        the models it loads).
    source : Path or None
        The checkpoint folder it was loaded from (set by
        :func:`~autoconnect_lite.model.checkpoint.load_checkpoint`); None for a model built
        or trained in memory. It picks the learned joint refiner trained on this model's
        errors (:func:`~autoconnect_lite.pretrain.joint_refiner.refiner_for`).
    """

    def __init__(self, config: RigFormerConfig):
        super().__init__()
        self.config = config
        self.decoder_input: DecoderInput = decoder_input
        self.source: Path | None = None
        d = config.d_model
        self.encoder = PointEncoder(config)
        self.patches = LocalPatchEncoder(config) if config.local_tokens else None
        self.density_emb = nn.Embedding(config.n_densities, d) if config.n_densities else None
        self.token_emb = nn.Embedding(config.vocab_size, d)
        self.pos_emb = nn.Embedding(config.max_len, d)
        self.level_emb = nn.Embedding(config.max_levels, d) if config.level_embedding else None
        self.parent_features = FourierFeatures(config.n_freqs) if config.parent_embedding else None
        self.parent_proj = (
            nn.Linear(self.parent_features.out_dim, d) if self.parent_features is not None else None
        )
        self.drop = nn.Dropout(config.dropout)
        self.blocks = nn.ModuleList(
            DecoderBlock(
                d, config.n_heads, config.mlp_ratio, config.dropout, local=bool(config.local_tokens)
            )
            for _ in range(config.n_layers)
        )
        self.ln_f = nn.LayerNorm(d)
        self.head = nn.Linear(d, config.vocab_size, bias=False)
        self.apply(self._init_weights)
        for name, p in self.named_parameters():  # GPT-2's scaled init of residual projections
            if name.endswith("proj.weight"):
                nn.init.normal_(p, mean=0.0, std=0.02 / (2 * config.n_layers) ** 0.5)
        for block in self._decoder_blocks:  # the local branch starts silent (see DecoderBlock)
            if block.local_attn is not None:
                nn.init.zeros_(block.local_attn.proj.weight)
        if self.density_emb is not None:  # so does the density condition
            nn.init.zeros_(self.density_emb.weight)
        if self.parent_proj is not None:  # and the parent embedding
            nn.init.zeros_(self.parent_proj.weight)

    @property
    def _decoder_blocks(self) -> list[DecoderBlock]:
        """The decoder blocks, bottom first (``blocks`` as the type they are)."""
        return cast("list[DecoderBlock]", list(self.blocks))

    @staticmethod
    def _init_weights(module: nn.Module) -> None:
        if isinstance(module, nn.Linear):
            nn.init.normal_(module.weight, mean=0.0, std=0.02)
            if module.bias is not None:
                nn.init.zeros_(module.bias)
        elif isinstance(module, nn.Embedding):
            nn.init.normal_(module.weight, mean=0.0, std=0.02)

    def n_parameters(self) -> int:
        """Number of trainable parameters."""
        return sum(p.numel() for p in self.parameters() if p.requires_grad)

    # ------------------------------------------------------------------ pieces
    def encode(self, points: torch.Tensor) -> torch.Tensor:
        """(B, N, 6) points with normals -> (B, S, d_model) shape condition.

        ``S = n_latents``, or ``n_latents + local_tokens`` with local shape tokens (the
        latents first, then the patch tokens).
        """
        latents = self.encoder(points)
        if self.patches is None:
            return latents
        return torch.cat([latents, self.patches(points)], dim=1)

    def density_indices(self, density: str, n: int) -> torch.Tensor | None:
        """The ``density`` argument of :meth:`start` and :meth:`forward` for ``n`` sequences
        at a named density.

        Parameters
        ----------
        density : str
            A name in :data:`~autoconnect_lite.model.config.DENSITIES`.
        n : int
            Sequences.

        Returns
        -------
        (n,) long tensor on the model's device, or ``None`` for the standard density.
        ``ValueError`` when the model has no density condition and another is asked for.
        """
        index = density_index(density)
        if index == STANDARD_DENSITY:
            return None
        if self.density_emb is None:
            raise ValueError(
                f"density {density!r} needs a RigFormer trained with a density condition "
                "(data_samples/checkpoints/rigformer_shape_density); this checkpoint writes the "
                "standard density only"
            )
        return torch.full((n,), index, dtype=torch.long, device=self.density_emb.weight.device)

    def density_vectors(self, density, batch: int, device) -> torch.Tensor | None:
        """(batch, d_model) ``E_density[density]`` added to the decoder's inputs, or ``None``
        for the standard density of a model without the condition.

        Parameters
        ----------
        density : (batch,) long tensor or None
            Indices into :data:`~autoconnect_lite.model.config.DENSITIES`; ``None``: the
            standard density (the only one a model without the condition accepts).
        """
        if self.density_emb is None:
            if density is not None and bool((torch.as_tensor(density) != STANDARD_DENSITY).any()):
                raise ValueError(
                    "this RigFormer has no density condition (n_densities = 0): it writes the "
                    "standard density only"
                )
            return None
        if density is None:
            density = torch.full((batch,), STANDARD_DENSITY)
        density = torch.as_tensor(density, device=device).reshape(-1).long()
        n = self.config.n_densities
        if density.shape != (batch,) or int(density.min()) < 0 or int(density.max()) >= n:
            raise ValueError(
                f"density must hold one index in [0, {n - 1}] per shape ({batch}), "
                f"got {density.tolist()}"
            )
        return self.density_emb(density)

    def parent_vectors(self, tokens: torch.Tensor, last: int | None = None) -> torch.Tensor:
        """``W_parent phi(p_t)`` at the positions of (B, T) tokens written from ``BOS``.

        ``p_t`` is the dequantized position of the joint whose children the token after
        position ``t`` belongs to (:func:`~autoconnect_lite.tokenizer.batched.block_parents`);
        positions without one (the root's level) get zero.

        Parameters
        ----------
        tokens : (B, T) long tensor
            The whole prefix (the parents are found from all of it).
        last : int, optional
            Project only the last ``last`` positions (a cached decoding step's new tokens).

        Returns
        -------
        (B, T, d_model) tensor, or (B, last, d_model)
        """
        if self.parent_proj is None or self.parent_features is None:
            raise ValueError("this RigFormer has no parent embedding (parent_embedding = False)")
        bins, known = block_parents(tokens, self.config.bits)
        if last is not None:
            bins, known = bins[:, tokens.shape[1] - last :], known[:, tokens.shape[1] - last :]
        xyz = dequantize(bins, self.config.bits)
        return self.parent_proj(self.parent_features(xyz)) * known[..., None]

    def embed(self, tokens: torch.Tensor, level_ids: torch.Tensor, start: int = 0) -> torch.Tensor:
        """Token + position + level embeddings of (B, T) tokens at positions start.. .
        (:attr:`decoder_input`, then dropout)."""
        if tokens.shape != level_ids.shape:
            raise ValueError(
                f"tokens {tuple(tokens.shape)} and level_ids {tuple(level_ids.shape)} differ in shape"
            )
        t = tokens.shape[1]
        if start + t > self.config.max_len:
            raise ValueError(
                f"sequence of {start + t} tokens is longer than max_len {self.config.max_len}"
            )
        if tokens.numel() and (
            int(tokens.min()) < 0 or int(tokens.max()) >= self.config.vocab_size
        ):
            raise ValueError(f"token ids must lie in [0, {self.config.vocab_size - 1}]")
        level_table = None if self.level_emb is None else self.level_emb.weight
        x = self.decoder_input(
            self.token_emb.weight, self.pos_emb.weight, level_table, tokens, level_ids, start
        )
        expected = (*tokens.shape, self.config.d_model)
        if not isinstance(x, torch.Tensor) or tuple(x.shape) != expected:
            name = getattr(self.decoder_input, "__name__", "decoder_input")
            got = tuple(x.shape) if isinstance(x, torch.Tensor) else type(x).__name__
            raise ValueError(f"{name} returned {got}, expected a tensor of shape {expected}")
        return self.drop(x)

    def start(self, latents: torch.Tensor, use_cache: bool = True, density=None) -> DecodeState:
        """Prepare generation for the (B, S, C) shape condition of :meth:`encode` and the
        (B,) joint densities asked for (``None``: standard; :meth:`density_vectors`)."""
        expected = self.config.n_latents + self.config.local_tokens
        if latents.ndim != 3 or latents.shape[1] != expected:
            raise ValueError(
                f"the shape condition must be (B, {expected}, C) (see RigFormer.encode), "
                f"got {tuple(latents.shape)}"
            )
        global_part = latents[:, : self.config.n_latents]
        kv = [block.cross_attn.context_kv(global_part) for block in self._decoder_blocks]
        local_kv = None
        if self.patches is not None:
            local_part = latents[:, self.config.n_latents :]
            local_kv = []
            for block in self._decoder_blocks:
                assert block.local_attn is not None  # built with local_tokens, as self.patches
                local_kv.append(block.local_attn.context_kv(local_part))
        caches = None
        if use_cache:
            b = latents.shape[0]
            caches = [
                LayerCache(
                    b,
                    self.config.n_heads,
                    self.config.max_len,
                    self.config.head_dim,
                    latents.dtype,
                    latents.device,
                )
                for _ in self.blocks
            ]
        vectors = self.density_vectors(density, latents.shape[0], latents.device)
        return DecodeState(context_kv=kv, caches=caches, local_kv=local_kv, density=vectors)

    def decode(self, tokens, level_ids, state: DecodeState) -> torch.Tensor:
        """Logits for the next token after each position of ``tokens``.

        With a cached state, ``tokens`` (B, t) are the NEW tokens only and the cache grows;
        without a cache, ``tokens`` must be the whole sequence so far.

        Returns
        -------
        (B, t, vocab_size) tensor of logits
        """
        start = state.position if state.caches is not None else 0
        x = self.embed(tokens, level_ids, start)
        if state.density is not None:
            x = x + state.density[:, None, :]
        if self.parent_proj is not None:
            prefix = tokens
            if state.caches is not None:
                if state.history is not None:
                    prefix = torch.cat([state.history, tokens], dim=1)
                state.history = prefix
            x = x + self.parent_vectors(prefix, last=tokens.shape[1])
        for i, block in enumerate(self.blocks):
            cache = state.caches[i] if state.caches is not None else None
            local = state.local_kv[i] if state.local_kv is not None else None
            x = block(x, state.context_kv[i], cache, local)
        state.position = start + tokens.shape[1]
        return self.head(self.ln_f(x))

    # ------------------------------------------------------------------ training
    def forward(
        self,
        points: torch.Tensor,
        tokens: torch.Tensor,
        level_ids: torch.Tensor,
        density: torch.Tensor | None = None,
    ):
        """Teacher-forced logits.

        Parameters
        ----------
        points : (B, N, 6) float tensor
        tokens : (B, T) long tensor, starting with BOS, right-padded
        level_ids : (B, T) long tensor
        density : (B,) long tensor, optional
            The joint densities (see :meth:`density_vectors`).

        Returns
        -------
        (B, T, vocab_size) tensor: position t predicts token t + 1.
        """
        state = self.start(self.encode(points), use_cache=False, density=density)
        return self.decode(tokens, level_ids, state)


def next_token_loss(logits: torch.Tensor, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean cross-entropy of predicting ``tokens[:, 1:]`` from ``logits[:, :-1]``.

    Parameters
    ----------
    logits : (B, T, V) tensor
    tokens : (B, T) long tensor
    mask : (B, T) bool tensor, True on real (non-padding) tokens

    Returns
    -------
    scalar tensor: the mean over real target tokens (EOS included, BOS never a target).
    """
    target_mask = mask[:, 1:]
    return F.cross_entropy(logits[:, :-1][target_mask], tokens[:, 1:][target_mask])
