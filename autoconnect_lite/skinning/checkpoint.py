"""Checkpoint I/O of skinning models: ``model.safetensors`` + ``config.json`` (DESIGN §8)."""

from __future__ import annotations

from pathlib import Path

from safetensors.torch import load_file, save_file

from ..runs import atomic_path, read_json, write_json
from .features import N_WEIGHT_FEATURES
from .model import SkinningConfig, SkinningModel

#: The ``kind`` written in every skinning checkpoint's config.json.
CHECKPOINT_KIND = "autoconnect-lite/skinning"


def save_checkpoint(model: SkinningModel, directory: Path) -> Path:
    """Write ``model.safetensors`` and ``config.json`` into ``directory`` (created).

    Parameters
    ----------
    model : SkinningModel
    directory : Path

    Returns
    -------
    Path
        The directory.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    with atomic_path(directory / "model.safetensors") as tmp:
        save_file(state, str(tmp))
    write_json(
        directory / "config.json", {"kind": CHECKPOINT_KIND, "config": model.config.to_dict()}
    )
    return directory


def load_checkpoint(directory: Path, device="cpu") -> SkinningModel:
    """Read a checkpoint written by :func:`save_checkpoint` (no pickle involved).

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
    cfg_path, w_path = directory / "config.json", directory / "model.safetensors"
    for p in (cfg_path, w_path):
        if not p.is_file():
            raise FileNotFoundError(
                f"{directory} is not a skinning checkpoint: {p.name} is missing"
            )
    raw = read_json(cfg_path, "skinning checkpoint")
    if not isinstance(raw, dict) or raw.get("kind") != CHECKPOINT_KIND:
        raise ValueError(
            f"{cfg_path} is not a skinning checkpoint (kind must be {CHECKPOINT_KIND!r})"
        )
    if isinstance(raw.get("config"), dict) and "n_weight_features" not in raw["config"]:
        raise ValueError(
            f"{cfg_path} was written by an older autoconnect-lite, whose weight predictor read "
            f"{raw['config'].get('n_pair_features', '?')} features per pair (this one reads "
            f"{N_WEIGHT_FEATURES}): train it again with autoconnect-lite train-skin"
        )
    model = SkinningModel(SkinningConfig.from_dict(raw["config"]))
    state = load_file(str(w_path))
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise ValueError(f"{w_path} does not match its config.json: {first}") from None
    return model.to(device).eval()


__all__ = ["CHECKPOINT_KIND", "load_checkpoint", "save_checkpoint"]
