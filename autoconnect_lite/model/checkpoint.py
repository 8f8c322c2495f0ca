"""Saving and loading RigFormer checkpoints: ``model.safetensors`` + ``config.json``.

The files and their schema are every checkpoint's (:func:`autoconnect_lite.runs.save_checkpoint_files`);
nothing is unpickled: weights are safetensors, the config is JSON (DESIGN §8).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import torch

from ..paths import REPO_ROOT
from ..runs import (
    CHECKPOINT_CONFIG,
    read_checkpoint_config,
    read_checkpoint_weights,
    save_checkpoint_files,
)
from .config import RigFormerConfig
from .rigformer import RigFormer

#: The ``kind`` of a RigFormer checkpoint's ``config.json`` (the shipped ones, written
#: before kinds were recorded, have none and load as RigFormer's).
RIGFORMER_KIND = "autoconnect-lite/rigformer"


def weights_digest(checkpoint) -> str:
    """First 12 hex digits of the SHA-256 of a checkpoint folder's ``model.safetensors``: what
    names a RigFormer in the caches sampled from it and in the refiner trained on its errors."""
    return hashlib.sha256((Path(checkpoint) / "model.safetensors").read_bytes()).hexdigest()[:12]


def ancestry(directory) -> list[str]:
    """Weights digests (:func:`weights_digest`) of the checkpoints a checkpoint was trained on
    top of, the nearest first: ``meta["lineage"]`` of its ``config.json``, which ``train-rig
    --init`` and ``train-dpo`` write (:func:`lineage_from`); empty for one trained from
    scratch. Digests, not folders, so a checkpoint copied or shipped elsewhere keeps them."""
    _, meta = read_config(directory)
    lineage = meta.get("lineage", [])
    if not isinstance(lineage, list) or not all(isinstance(d, str) for d in lineage):
        raise ValueError(
            f"{Path(directory) / CHECKPOINT_CONFIG}: meta lineage must be a list of digests"
        )
    return lineage


def lineage_from(init) -> list[str]:
    """The ``meta["lineage"]`` of a checkpoint trained on top of the checkpoint ``init``:
    ``init``'s digest, then its own :func:`ancestry`."""
    return [weights_digest(init), *ancestry(init)]


def save_checkpoint(model: RigFormer, directory, extra: dict | None = None) -> Path:
    """Write a RigFormer checkpoint: ``model.safetensors`` and ``config.json`` (the config
    plus ``extra`` metadata), by :func:`autoconnect_lite.runs.save_checkpoint_files`.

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
    return save_checkpoint_files(
        directory, model.state_dict(), RIGFORMER_KIND, model.config.to_dict(), extra
    )


def read_config(directory) -> tuple[RigFormerConfig, dict]:
    """The config and metadata stored in a RigFormer checkpoint folder."""
    raw, meta = read_checkpoint_config(directory, RIGFORMER_KIND, "RigFormer", untagged=True)
    try:
        config = RigFormerConfig.from_dict(raw)
    except (KeyError, TypeError) as exc:
        raise ValueError(
            f"{Path(directory) / 'config.json'} is not a RigFormer config "
            f"({type(exc).__name__}: {exc})"
        ) from None
    return config, meta


def load_checkpoint(directory, device: str | torch.device = "cpu") -> RigFormer:
    """Rebuild the RigFormer stored in ``directory`` (in eval mode).

    Raises
    ------
    FileNotFoundError
        When ``config.json`` or ``model.safetensors`` is missing.
    ValueError
        When the folder holds another kind of checkpoint, or the weights do not match the
        config (missing, unexpected or mis-shaped tensors).
    """
    directory = Path(directory)
    config, _ = read_config(directory)
    state = read_checkpoint_weights(directory, device)
    model = RigFormer(config).to(device)
    expected = model.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    bad_shape = [k for k in expected if k in state and state[k].shape != expected[k].shape]
    if missing or unexpected or bad_shape:
        raise ValueError(
            f"{directory / 'model.safetensors'} does not match its config: missing "
            f"{missing[:5]}, unexpected {unexpected[:5]}, wrong shape {bad_shape[:5]}"
        )
    model.load_state_dict(state)
    model.source = directory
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
        if (candidate / CHECKPOINT_CONFIG).is_file():
            return candidate
    raise ValueError(f"{directory}: its DPO reference {init} is not a checkpoint folder here")


#: The position-embedding table, which a warm start may lengthen.
POSITION_TABLE = "pos_emb.weight"


def warm_start(model: RigFormer, directory) -> list[str]:
    """Copy a checkpoint's weights into a model that may have more parts than it.

    Every tensor of the checkpoint must exist in ``model`` with the same shape (a wider model,
    another tokenizer or vocabulary is refused); the model's tensors the checkpoint lacks keep
    their initialization. This is how a model with local shape tokens or a density condition
    starts from one without them: those parts start silent, so it begins exactly where the
    checkpoint was. A model with a longer position table (``max_len``) takes the checkpoint's
    rows for the first positions and keeps its initialization for the others.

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
    state = read_checkpoint_weights(directory, next(model.parameters()).device)
    own = model.state_dict()
    longer = POSITION_TABLE in state and POSITION_TABLE in own
    if longer and state[POSITION_TABLE].shape[1:] == own[POSITION_TABLE].shape[1:]:
        rows = state[POSITION_TABLE].shape[0]
        if rows < own[POSITION_TABLE].shape[0]:  # a longer table: its first rows
            table = own[POSITION_TABLE].clone()
            table[:rows] = state[POSITION_TABLE]
            state[POSITION_TABLE] = table
    unexpected = sorted(set(state) - set(own))
    bad_shape = sorted(k for k in state if k in own and state[k].shape != own[k].shape)
    if unexpected or bad_shape:
        raise ValueError(
            f"cannot start from {directory}: its tensors {unexpected[:5]} are not in this "
            f"model, {bad_shape[:5]} have other shapes"
        )
    model.load_state_dict(state, strict=False)
    return sorted(set(own) - set(state))
