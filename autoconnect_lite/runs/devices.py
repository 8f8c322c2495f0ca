"""Where a model runs: ``--device auto|cpu|cuda|cuda:N|mps``, checked before any work starts.

``auto`` is the first CUDA GPU when torch sees one, else the CPU. A device that is not there
raises :class:`DeviceError`, whose one-line message names it and what is available; the
command line prints that line and exits with status 2.

Mixed precision follows the device: bf16 autocast on CUDA; nothing on the CPU, where bf16
measured slower than fp32 on the project's 2-core machine (366 vs 283 ms per training step).

>>> resolve_device("cpu")
device(type='cpu')
>>> autocast(torch.device("cpu")).__class__.__name__
'nullcontext'
"""

from __future__ import annotations

import contextlib
import re

import torch

#: The forms ``--device`` accepts.
DEVICE_CHOICES = "auto, cpu, cuda, cuda:N, mps"


class DeviceError(ValueError):
    """A device that is not there, or a device name that is not one (the message says which)."""


def available_devices() -> list[str]:
    """The devices torch can use here: ``cpu``, then ``cuda:0`` …, then ``mps``.

    Returns
    -------
    list of str
    """
    names = ["cpu"]
    if torch.cuda.is_available():
        names += [f"cuda:{i}" for i in range(torch.cuda.device_count())]
    if torch.backends.mps.is_available():
        names.append("mps")
    return names


def resolve_device(spec: str | torch.device | None = "auto") -> torch.device:
    """The ``torch.device`` for ``spec``, checked to exist.

    Parameters
    ----------
    spec : str, torch.device or None
        ``"auto"`` (or None): ``cuda:0`` when a GPU is visible, else ``cpu``. ``"cpu"``,
        ``"cuda"`` (the current GPU, ``cuda:0`` unless set otherwise), ``"cuda:N"``, ``"mps"``.

    Returns
    -------
    torch.device

    Raises
    ------
    DeviceError
        When ``spec`` is not one of the accepted forms, or names a device that is not here.
    """
    if isinstance(spec, torch.device):
        spec = str(spec)
    text = "auto" if spec is None else str(spec).strip().lower()
    available = available_devices()
    if text == "auto":
        return torch.device("cuda", 0) if torch.cuda.is_available() else torch.device("cpu")
    if text == "cpu":
        return torch.device("cpu")
    if text == "mps":
        if "mps" not in available:
            raise DeviceError(f"device mps is not available (available: {', '.join(available)})")
        return torch.device("mps")
    match = re.fullmatch(r"cuda(?::(\d+))?", text)
    if not match:
        raise DeviceError(f"unknown device {spec!r}: use one of {DEVICE_CHOICES}")
    index = int(match.group(1)) if match.group(1) is not None else None
    wanted = f"cuda:{index}" if index is not None else "cuda"
    if not torch.cuda.is_available():
        raise DeviceError(
            f"device {wanted} is not available: torch sees no CUDA GPU "
            f"(available: {', '.join(available)})"
        )
    if index is None:
        index = torch.cuda.current_device()
    if index >= torch.cuda.device_count():
        raise DeviceError(f"device {wanted} is not available (available: {', '.join(available)})")
    return torch.device("cuda", index)


def autocast(device: torch.device) -> contextlib.AbstractContextManager:
    """bf16 autocast on CUDA; a do-nothing context elsewhere (bf16 is slower on this CPU).

    Parameters
    ----------
    device : torch.device

    Returns
    -------
    context manager
    """
    if device.type == "cuda":
        return torch.autocast("cuda", dtype=torch.bfloat16)
    return contextlib.nullcontext()


def distributed_backend(device: torch.device) -> str:
    """The ``torch.distributed`` backend for processes on ``device``: NCCL on GPUs, else gloo."""
    return "nccl" if device.type == "cuda" else "gloo"
