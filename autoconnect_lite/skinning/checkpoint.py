"""Checkpoint I/O of skinning models: ``model.safetensors`` + ``config.json`` (DESIGN §8),
in the files and schema of every checkpoint (:func:`autoconnect_lite.runs.save_checkpoint_files`)."""

from __future__ import annotations

from pathlib import Path

from ..runs import read_checkpoint_config, read_checkpoint_weights, save_checkpoint_files
from .features import N_WEIGHT_FEATURES
from .model import SkinningConfig, SkinningModel

#: The ``kind`` written in every skinning checkpoint's config.json.
CHECKPOINT_KIND = "autoconnect-lite/skinning"


def save_skinning_model(model: SkinningModel, directory: Path, meta: dict | None = None) -> Path:
    """Write ``model.safetensors`` and ``config.json`` into ``directory`` (created).

    Parameters
    ----------
    model : SkinningModel
    directory : Path
    meta : dict, optional
        JSON facts stored beside the config.

    Returns
    -------
    Path
        The directory.
    """
    return save_checkpoint_files(
        directory, model.state_dict(), CHECKPOINT_KIND, model.config.to_dict(), meta
    )


def load_skinning_model(directory: Path, device="cpu") -> SkinningModel:
    """Read a checkpoint written by :func:`save_skinning_model` (no pickle involved).

    Parameters
    ----------
    directory : Path
        Holds ``config.json`` and ``model.safetensors``.
    device : str or torch.device
        Where the model is put.

    Returns
    -------
    SkinningModel
        In eval mode.

    Raises
    ------
    FileNotFoundError
        When either file is missing.
    ValueError
        When ``config.json`` is not a skinning checkpoint's or the weights do not fit it.
    """
    directory = Path(directory)
    config, _ = read_checkpoint_config(directory, CHECKPOINT_KIND, "skinning")
    if "n_weight_features" not in config:
        raise ValueError(
            f"{directory / 'config.json'} was written by an older autoconnect-lite, whose "
            f"weight predictor read {config.get('n_pair_features', '?')} features per pair "
            f"(this one reads {N_WEIGHT_FEATURES}): train it again with autoconnect-lite "
            "train-skin"
        )
    model = SkinningModel(SkinningConfig.from_dict(config))
    state = read_checkpoint_weights(directory)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise ValueError(
            f"{directory / 'model.safetensors'} does not match its config.json: {first}"
        ) from None
    return model.to(device).eval()


__all__ = ["CHECKPOINT_KIND", "load_skinning_model", "save_skinning_model"]
