"""Saving and loading RigFormer checkpoints: ``model.safetensors`` + ``config.json``.

Nothing is unpickled: weights are safetensors, the config is JSON (DESIGN §8).
"""

from __future__ import annotations

from pathlib import Path

import torch
from safetensors.torch import load_file, save_file

from ..paths import REPO_ROOT
from ..runs import atomic_path, read_json, write_json
from .config import RigFormerConfig
from .rigformer import RigFormer

WEIGHTS = "model.safetensors"
CONFIG = "config.json"


def save_checkpoint(model: RigFormer, directory, extra: dict | None = None) -> Path:
    """Write ``model.safetensors`` and ``config.json`` (the config plus ``extra`` metadata).

    Parameters
    ----------
    model : RigFormer
    directory : path-like
        Created when missing.
    extra : dict, optional
        JSON-serializable facts stored under ``"meta"`` (step, training time, ...).

    Returns
    -------
    Path of the directory.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    with atomic_path(directory / WEIGHTS) as tmp:
        save_file(state, str(tmp))
    write_json(directory / CONFIG, {"config": model.config.to_dict(), "meta": extra or {}})
    return directory


def read_config(directory) -> tuple[RigFormerConfig, dict]:
    """The config and metadata stored in a checkpoint folder."""
    directory = Path(directory)
    path = directory / CONFIG
    if not path.is_file():
        raise FileNotFoundError(f"{directory} is not a RigFormer checkpoint: {path} is missing")
    doc = read_json(path, "RigFormer config")
    try:
        config = RigFormerConfig.from_dict(doc["config"])
    except (KeyError, TypeError) as exc:
        raise ValueError(
            f"{path} is not a RigFormer config ({type(exc).__name__}: {exc})"
        ) from None
    return config, doc.get("meta", {})


def load_checkpoint(directory, device: str | torch.device = "cpu") -> RigFormer:
    """Rebuild the RigFormer stored in ``directory`` (in eval mode).

    Raises
    ------
    FileNotFoundError
        When ``config.json`` or ``model.safetensors`` is missing.
    ValueError
        When the weights do not match the config (missing, unexpected or mis-shaped tensors).
    """
    directory = Path(directory)
    config, _ = read_config(directory)
    weights = directory / WEIGHTS
    if not weights.is_file():
        raise FileNotFoundError(f"{directory} has a config but no weights ({weights} is missing)")
    state = load_file(str(weights), device=str(device))
    model = RigFormer(config).to(device)
    expected = model.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    bad_shape = [k for k in expected if k in state and state[k].shape != expected[k].shape]
    if missing or unexpected or bad_shape:
        raise ValueError(
            f"{weights} does not match its config: missing {missing[:5]}, unexpected "
            f"{unexpected[:5]}, wrong shape {bad_shape[:5]}"
        )
    model.load_state_dict(state)
    model.eval()
    return model


def dpo_reference(directory) -> Path:
    """The checkpoint a DPO-trained checkpoint was post-trained from: its DPO reference.

    ``train-dpo`` records it in ``config.json`` (``meta["init"]``); a relative path there is
    taken from the working directory, else from the repository root (where the shipped
    checkpoints name each other).

    Raises
    ------
    ValueError
        When ``directory`` is not a DPO checkpoint, or its reference folder is gone.
    """
    _, meta = read_config(directory)
    if meta.get("stage") != "dpo" or not meta.get("init"):
        raise ValueError(
            f"{directory} is not a DPO-trained checkpoint (no reference in its config.json "
            "meta): the implicit reward needs the checkpoint DPO started from"
        )
    init = Path(meta["init"])
    for candidate in (init, REPO_ROOT / init):
        if (candidate / CONFIG).is_file():
            return candidate
    raise ValueError(f"{directory}: its DPO reference {init} is not a checkpoint folder here")


def warm_start(model: RigFormer, directory) -> list[str]:
    """Copy a checkpoint's weights into a model that may have more parts than it.

    Every tensor of the checkpoint must exist in ``model`` with the same shape (a wider model,
    another tokenizer or vocabulary is refused); the model's tensors the checkpoint lacks keep
    their initialization. This is how a model with local shape tokens starts from one without
    them: its local branches start silent, so it begins exactly where the checkpoint was.

    Parameters
    ----------
    model : RigFormer
        Modified in place.
    directory : path-like
        A RigFormer checkpoint folder.

    Returns
    -------
    list of str
        The names of the model's tensors that were not in the checkpoint (sorted).

    Raises
    ------
    FileNotFoundError
        When the folder is not a checkpoint.
    ValueError
        When a checkpoint tensor is missing from the model or has another shape.
    """
    directory = Path(directory)
    read_config(directory)  # a folder without a config is not a checkpoint: say so
    weights = directory / WEIGHTS
    if not weights.is_file():
        raise FileNotFoundError(f"{directory} has a config but no weights ({weights} is missing)")
    state = load_file(str(weights), device=str(next(model.parameters()).device))
    own = model.state_dict()
    unexpected = sorted(set(state) - set(own))
    bad_shape = sorted(k for k in state if k in own and state[k].shape != own[k].shape)
    if unexpected or bad_shape:
        raise ValueError(
            f"cannot start from {directory}: its tensors {unexpected[:5]} are not in this "
            f"model, {bad_shape[:5]} have other shapes"
        )
    model.load_state_dict(state, strict=False)
    return sorted(set(own) - set(state))
