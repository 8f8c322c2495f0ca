"""Which zoo characters a RigFormer is trained and validated on (the run's data, not the model).

:class:`TrainingData` is the data half of a pre-training run; the model's
:class:`~autoconnect_lite.model.RigFormerConfig` holds the architecture and the recipe only,
so importing the model never imports the zoo. A checkpoint records its data in the ``meta``
of its ``config.json`` (``meta["data"]``); checkpoints written while the model config still
held these fields (the shipped ones) keep them in ``config`` under the same names, and
:func:`checkpoint_training_data` reads either.

Explained in lesson 02.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..model.checkpoint import RIGFORMER_KIND
from ..model.config import LEGACY_DATA_KEYS
from ..runs import dataclass_from_dict, read_checkpoint_config
from ..zoo.generate import FAMILIES, SHAPES
from ..zoo.splits import TEST_SEED_START, VAL_SEED_START

#: What a training set's ``zoo_shape`` may be: a zoo shape, or ``mixed`` (the first half of
#: the characters base, the second half varied; :func:`~.data.cached_character_set`).
TRAINING_SHAPES: tuple[str, ...] = (*SHAPES, "mixed")


@dataclass(frozen=True)
class TrainingData:
    """The zoo characters of a pre-training run.

    Attributes
    ----------
    train_count, val_count : int
        Zoo characters for training (seeds from ``train_seed_start``) and validation
        (seeds from ``val_seed_start``); both below the test split.
    train_seed_start, val_seed_start : int
        First zoo seed of each split.
    zoo_shape : str
        ``"base"`` (the original zoo; runs written before the knob existed read as this),
        ``"varied"`` (stylized proportions and surfaces of separate pieces) or ``"mixed"``
        (half of each, :data:`TRAINING_SHAPES`).
    held_out_family : str or None
        A zoo family left out of training and validation (the other families take turns),
        to test generalization to a family never seen (lesson 07); ``None``: every family.
    density_count : int
        Dense zoo characters added to the training set at the three joint densities in turn
        (:func:`~autoconnect_lite.pretrain.density.character_at_density`; half base shape, half
        varied), seeds from ``density_seed_start``; 0: none (every character at the
        standard density). A model trained with them needs ``n_densities = 3``.
    density_seed_start : int
        First zoo seed of those characters (after the 12,000 of the shipped recipe).
    """

    train_count: int = 2000
    val_count: int = 32
    train_seed_start: int = 0
    val_seed_start: int = VAL_SEED_START
    zoo_shape: str = "base"
    held_out_family: str | None = None
    density_count: int = 0
    density_seed_start: int = 12_000

    def __post_init__(self):
        problems = []
        if self.zoo_shape not in TRAINING_SHAPES:
            problems.append(f"zoo_shape must be one of {TRAINING_SHAPES}, got {self.zoo_shape!r}")
        if self.held_out_family is not None and self.held_out_family not in FAMILIES:
            problems.append(
                f"held_out_family must be one of {FAMILIES} or None, got {self.held_out_family!r}"
            )
        if min(self.train_count, self.val_count) < 1:
            problems.append(
                f"train_count and val_count must be >= 1, got {self.train_count}, {self.val_count}"
            )
        if self.density_count < 0:
            problems.append(f"density_count must be >= 0, got {self.density_count}")
        if (
            self.val_seed_start + self.val_count > TEST_SEED_START
            or self.train_seed_start + self.train_count > TEST_SEED_START
            or self.density_seed_start + self.density_count > TEST_SEED_START
        ):
            problems.append(
                f"training and validation seeds must stay below {TEST_SEED_START:,} (test split)"
            )
        if problems:
            raise ValueError("invalid TrainingData: " + "; ".join(problems))

    @property
    def training_families(self) -> tuple[str, ...]:
        """The zoo families of the training and validation characters, in turn."""
        return tuple(f for f in FAMILIES if f != self.held_out_family)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> TrainingData:
        """Inverse of :meth:`to_dict`; unknown keys are an error naming them."""
        return dataclass_from_dict(cls, data, "TrainingData")

    @classmethod
    def preset(cls, name: str, **overrides) -> TrainingData:
        """The data of the model preset ``name`` (:data:`PRESETS`), fields replaced by
        ``overrides``."""
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
        return dataclasses.replace(PRESETS[name], **overrides)

    def replace(self, **changes) -> TrainingData:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


#: The data of each :data:`~autoconnect_lite.model.config.PRESETS` model.
PRESETS: dict[str, TrainingData] = {
    "tiny": TrainingData(train_count=16, val_count=4),
    "course": TrainingData(train_count=2000, val_count=32),
    "paper": TrainingData(train_count=46_000, val_count=256),
}


def checkpoint_training_data(directory) -> TrainingData:
    """The data a RigFormer checkpoint was trained on.

    Read from ``meta["data"]`` of its ``config.json``, or, for a checkpoint written while
    the model config held these fields, from those fields (absent ones at their defaults:
    ``zoo_shape`` ``"base"``).

    Raises
    ------
    FileNotFoundError, ValueError
        As :func:`autoconnect_lite.runs.read_checkpoint_config`.
    """
    config, meta = read_checkpoint_config(directory, RIGFORMER_KIND, "RigFormer", untagged=True)
    if isinstance(meta.get("data"), dict):
        return TrainingData.from_dict(meta["data"])
    return TrainingData.from_dict({k: config[k] for k in LEGACY_DATA_KEYS if k in config})


__all__ = ["PRESETS", "TRAINING_SHAPES", "TrainingData", "checkpoint_training_data"]
