"""The one configuration of a RigFormer: architecture, shape encoder and training recipe.

A checkpoint carries its config (``config.json`` beside the weights), so loading never
guesses. Which zoo characters a run trains on is not the model's:
:class:`autoconnect_lite.pretrain.training_data.TrainingData` holds it, so this module
imports no zoo. Three presets:

- ``tiny``: about 85k parameters, for tests and the live cells of lesson 02;
- ``course``: the shipped checkpoint (1.6M parameters), trainable on 2 CPU cores in about
  45 minutes; bone perturbation, mild z rotation and scaling, no translation (the inputs
  of every lesson are centred by ``normalize``);
- ``paper``: the paper's RigFormer (§4 and appendix: 24 layers, width 1024, 16 heads, batch
  192, Adam at 5e-5, weight decay 0.001, 1,000 warm-up steps, 20,000 surface points).

Explained in lesson 02.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..runs import dataclass_from_dict
from ..tokenizer import TOKENIZERS

#: The joint densities a density-aware RigFormer can be asked for (``n_densities`` of them,
#: in this order): thinned axial chains, the zoo's own joints, and those with fingers and
#: toes (:mod:`autoconnect_lite.pretrain.density` makes the characters of each).
DENSITIES: tuple[str, ...] = ("coarse", "standard", "digits")
#: The density of a model without a density condition, and the one asked for by default.
STANDARD_DENSITY = DENSITIES.index("standard")


def density_index(density: str) -> int:
    """The index of a density name in :data:`DENSITIES`; ``ValueError`` naming them.

    Examples
    --------
    >>> density_index("digits")
    2
    """
    if density not in DENSITIES:
        raise ValueError(
            f"unknown joint density {density!r}; the densities are {', '.join(DENSITIES)}"
        )
    return DENSITIES.index(density)


#: The data-selection fields this config held before they moved to
#: :class:`~autoconnect_lite.pretrain.training_data.TrainingData`: old ``config.json``
#: files carry them, :meth:`RigFormerConfig.from_dict` accepts and leaves them to it.
LEGACY_DATA_KEYS = frozenset(
    {
        "train_count",
        "val_count",
        "train_seed_start",
        "val_seed_start",
        "zoo_shape",
        "held_out_family",
    }
)


@dataclass(frozen=True)
class Augmentation:
    """The paper's four augmentations (§4), each switched off by a zero
    (:func:`autoconnect_lite.pretrain.augment.augment` applies them).

    Attributes
    ----------
    translate : float
        Translation drawn uniformly in ``[-translate, translate]^3`` (paper: 0.3).
    rotate_z_deg : float
        Rotation about the up axis, angle uniform in ``[-rotate_z_deg, rotate_z_deg]``
        (180 = any facing).
    scale : float
        Per-axis scale factors uniform in ``[1 - scale, 1 + scale]``.
    bone_sigma_deg : float
        Standard deviation of the bone perturbation angle (paper: 25).
    """

    translate: float = 0.0
    rotate_z_deg: float = 0.0
    scale: float = 0.0
    bone_sigma_deg: float = 0.0

    def __post_init__(self):
        for name in ("translate", "rotate_z_deg", "scale", "bone_sigma_deg"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"augmentation {name} must be a finite number >= 0, got {value}")
        if self.scale >= 1:
            raise ValueError(
                f"augmentation scale must be < 1 (factors 1 +- scale), got {self.scale}"
            )
        if self.translate >= 0.5:
            raise ValueError(f"augmentation translate must be < 0.5, got {self.translate}")

    @property
    def enabled(self) -> bool:
        """Whether any augmentation is on."""
        return any((self.translate, self.rotate_z_deg, self.scale, self.bone_sigma_deg))

    @classmethod
    def from_dict(cls, data: dict) -> Augmentation:
        """Settings from a config's JSON; unknown keys are refused in one line naming them.

        Examples
        --------
        >>> Augmentation.from_dict({"scale": 0.1}).scale
        0.1
        >>> Augmentation.from_dict({"rotate_z": True})
        Traceback (most recent call last):
        ...
        ValueError: unknown augmentation keys ['rotate_z'] (known: bone_sigma_deg, rotate_z_deg, scale, translate)
        """
        return dataclass_from_dict(cls, data, "augmentation")


@dataclass
class RigFormerConfig:
    """Everything that defines a RigFormer and how it is trained (not on which characters:
    :class:`~autoconnect_lite.pretrain.training_data.TrainingData`).

    Attributes
    ----------
    name : str
        Preset name (or any label).
    tokenizer : str
        ``"autoconnect"`` (Auto-Connect, DESIGN §3), ``"magic_hier"`` (the tokenization
        ablation) or ``"autoconnect_unsorted"`` (siblings unsorted, the ordering ablation).
    bits : int
        Coordinate quantization bits; the vocabulary follows from the tokenizer.
    vocab_size : int
        Token vocabulary (133 for Auto-Connect at 7 bits).
    max_len : int
        Longest token sequence, BOS and EOS included (the position-embedding table).
    max_levels : int
        Size of the level-position-embedding table; deeper level ids share the last row.
    level_embedding : bool
        Add the level position embedding to every token (the paper's design); ``False`` is
        the ablation of lesson 02's appendix, where the network must count ``E2`` tokens itself.
    d_model, n_layers, n_heads : int
        Width, number of decoder blocks and attention heads of the decoder.
    mlp_ratio : int
        Hidden width of the feed-forward layers, as a multiple of ``d_model``.
    dropout : float
        Dropout on attention and residual branches during training.
    n_points : int
        Surface points (with normals) sampled from the mesh as the shape condition.
    n_latents : int
        Learned latent vectors of the Perceiver shape encoder.
    encoder_layers : int
        Self-attention blocks of the shape encoder after its cross-attention.
    n_freqs : int
        Octaves of the Fourier features of point positions.
    local_tokens : int
        Local shape tokens (surface patches around farthest-point centres) the decoder also
        cross-attends to; 0: none (the Perceiver latents alone, as the checkpoints trained
        before them).
    local_k : int
        Surface points summarized by each local shape token.
    parent_embedding : bool
        Also tell the decoder, at every position, where the joint whose children it is
        writing lies (:meth:`~autoconnect_lite.model.RigFormer.parent_vectors`; Auto-Connect
        tokens only). ``False``: the checkpoints trained before it.
    n_densities : int
        Joint densities the model can be asked for (a learned vector per density added to
        the decoder's input at every position,
        :meth:`~autoconnect_lite.model.RigFormer.density_vectors`); 0: no
        density condition (the checkpoints trained before it). The density-aware models
        use 3 (:data:`DENSITIES`).
    batch_size : int
        Global batch (split over DDP processes).
    lr, min_lr : float
        Peak learning rate after warm-up and the floor of the cosine decay.
    weight_decay : float
        AdamW weight decay (on matrices and embeddings only).
    betas : tuple of float
        AdamW betas.
    warmup_steps, max_steps : int
        Linear warm-up, then cosine decay to ``min_lr`` at ``max_steps``.
    grad_clip : float
        Gradient-norm clipping threshold (0 disables).
    augment : Augmentation
        The training augmentations (a dict of its fields is converted; unknown keys are
        refused).
    """

    name: str = "course"
    tokenizer: str = "autoconnect"
    bits: int = 7
    vocab_size: int = 133
    max_len: int = 448
    max_levels: int = 32
    level_embedding: bool = True
    d_model: int = 128
    n_layers: int = 4
    n_heads: int = 4
    mlp_ratio: int = 4
    dropout: float = 0.0
    n_points: int = 2048
    n_latents: int = 64
    encoder_layers: int = 1
    n_freqs: int = 8
    local_tokens: int = 0
    local_k: int = 32
    n_densities: int = 0
    parent_embedding: bool = False
    batch_size: int = 32
    lr: float = 1e-3
    min_lr: float = 5e-5
    weight_decay: float = 0.01
    betas: tuple[float, float] = (0.9, 0.95)
    warmup_steps: int = 200
    max_steps: int = 4000
    grad_clip: float = 1.0
    augment: Augmentation = field(default_factory=Augmentation)

    def __post_init__(self):
        if len(self.betas) != 2:
            raise ValueError(f"betas must be two numbers (Adam's beta1, beta2), got {self.betas!r}")
        self.betas = (self.betas[0], self.betas[1])  # a tuple, also when read from JSON
        if isinstance(self.augment, dict):
            self.augment = Augmentation.from_dict(self.augment)
        elif not isinstance(self.augment, Augmentation):
            raise ValueError(
                f"augment must be an Augmentation or a dict of its fields, got {self.augment!r}"
            )
        problems = []
        if self.tokenizer not in TOKENIZERS:
            problems.append(f"tokenizer must be one of {tuple(TOKENIZERS)}, got {self.tokenizer!r}")
        if self.d_model % self.n_heads:
            problems.append(f"d_model={self.d_model} is not divisible by n_heads={self.n_heads}")
        for name in (
            "d_model",
            "n_layers",
            "n_heads",
            "max_len",
            "max_levels",
            "n_points",
            "n_latents",
            "batch_size",
            "max_steps",
            "vocab_size",
        ):
            if int(getattr(self, name)) < 1:
                problems.append(f"{name} must be >= 1, got {getattr(self, name)}")
        if min(self.encoder_layers, self.n_freqs, self.warmup_steps, self.n_densities) < 0:
            problems.append("encoder_layers, n_freqs, warmup_steps and n_densities must be >= 0")
        if self.local_tokens < 0 or self.local_k < 1:
            problems.append(
                f"local_tokens must be >= 0 and local_k >= 1, got {self.local_tokens} "
                f"and {self.local_k}"
            )
        elif self.local_tokens and max(self.local_tokens, self.local_k) > self.n_points:
            problems.append(
                f"local_tokens ({self.local_tokens}) and local_k ({self.local_k}) cannot "
                f"exceed n_points ({self.n_points})"
            )
        if self.n_densities > len(DENSITIES):
            problems.append(f"n_densities must be at most {len(DENSITIES)}, got {self.n_densities}")
        if self.parent_embedding and not self.has_grammar:
            problems.append(
                f"parent_embedding needs Auto-Connect tokens (the parent of a block is known from "
                f"where it is written), not {self.tokenizer!r}"
            )
        if not 0 <= self.dropout < 1:
            problems.append(f"dropout must be in [0, 1), got {self.dropout}")
        if problems:
            raise ValueError("invalid RigFormerConfig: " + "; ".join(problems))

    @property
    def head_dim(self) -> int:
        return self.d_model // self.n_heads

    @property
    def has_grammar(self) -> bool:
        """Whether the model's tokens have a grammar to constrain decoding with.

        Only Auto-Connect sequences do; Magic-hier bone pairs are decoded unconstrained.
        """
        return self.tokenizer in ("autoconnect", "autoconnect_unsorted")

    def to_dict(self) -> dict:
        """JSON-ready dict (``betas`` as a list)."""
        d = dataclasses.asdict(self)
        d["betas"] = list(self.betas)
        return d

    @classmethod
    def from_dict(cls, data: dict) -> RigFormerConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error naming them. The data
        fields of older configs (:data:`LEGACY_DATA_KEYS`) are accepted and left out:
        :func:`~autoconnect_lite.pretrain.training_data.checkpoint_training_data` reads them."""
        kept = {k: v for k, v in data.items() if k not in LEGACY_DATA_KEYS}
        return dataclass_from_dict(cls, kept, "RigFormerConfig")

    @classmethod
    def preset(cls, name: str, **overrides) -> RigFormerConfig:
        """One of :data:`PRESETS`, with fields replaced by ``overrides``."""
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
        base = dataclasses.asdict(PRESETS[name])
        base.update(overrides)
        return cls(**base)

    def replace(self, **changes) -> RigFormerConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


PRESETS: dict[str, RigFormerConfig] = {
    "tiny": RigFormerConfig(
        name="tiny",
        d_model=32,
        n_layers=2,
        n_heads=2,
        n_points=256,
        n_latents=16,
        encoder_layers=1,
        n_freqs=4,
        batch_size=8,
        lr=3e-3,
        min_lr=3e-4,
        warmup_steps=10,
        max_steps=100,
    ),
    "course": RigFormerConfig(
        name="course",
        warmup_steps=100,
        max_steps=5400,
        augment=Augmentation(rotate_z_deg=10.0, scale=0.1, bone_sigma_deg=25.0),
    ),
    "paper": RigFormerConfig(
        name="paper",
        max_len=512,
        max_levels=64,
        d_model=1024,
        n_layers=24,
        n_heads=16,
        n_points=20_000,
        n_latents=256,
        encoder_layers=8,
        batch_size=192,
        lr=5e-5,
        min_lr=5e-6,
        weight_decay=0.001,
        betas=(0.9, 0.999),
        warmup_steps=1000,
        max_steps=200_000,
        dropout=0.0,
        augment=Augmentation(translate=0.3, rotate_z_deg=180.0, scale=0.2, bone_sigma_deg=25.0),
    ),
}
