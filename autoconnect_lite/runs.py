"""Run scaffolding that every training loop shares: the JSON-lines log, atomic saves,
reading a JSON file that must be of a given kind, configs from JSON, and the learning-rate
schedule.

Pre-training (:mod:`autoconnect_lite.pretrain.train`), DPO post-training
(:mod:`autoconnect_lite.dpo.post_train`) and skinning training
(:mod:`autoconnect_lite.skinning.train`) write their folders with these, so a run folder
always looks the same (DESIGN §8): files appear whole or not at all, and the log is one JSON
object per line.

Explained in lesson 02.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary name beside ``path`` to write to; renamed to ``path`` when the block ends.

    The temporary name keeps the suffix (``model.tmp123.safetensors``), so writers that add
    or check a suffix (``np.savez``) write exactly that file. When the block raises, the
    temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : path-like
        The file to write; its folder must exist.

    Yields
    ------
    Path
        Where to write.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> with atomic_path(folder / "a.txt") as tmp:
    ...     _ = tmp.write_text("whole")
    >>> (folder / "a.txt").read_text(), sorted(p.name for p in folder.iterdir())
    ('whole', ['a.txt'])
    """
    path = Path(path)
    tmp = path.with_name(f"{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json(path, obj, indent: int | None = 2, allow_nan: bool = True) -> Path:
    """Write ``obj`` as JSON (and a final newline) to ``path``, atomically.

    Parameters
    ----------
    path : path-like
    obj : JSON-serializable
    indent : int or None
        ``json.dumps`` indentation; ``None`` writes one line.
    allow_nan : bool
        ``False`` refuses NaN and infinities (strict JSON).

    Returns
    -------
    Path
    """
    path = Path(path)
    text = json.dumps(obj, indent=indent, allow_nan=allow_nan) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return path


def read_json(path, kind: str):
    """The JSON document in ``path``, which should hold a ``kind`` (for the error messages).

    Parameters
    ----------
    path : path-like
    kind : str
        What the file should be, e.g. ``"RigFormer config"``.

    Returns
    -------
    The parsed document (usually a dict; the caller checks its shape).

    Raises
    ------
    FileNotFoundError
        When there is no file at ``path``.
    ValueError
        When it is not valid JSON; the message names the file and the kind.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing (expected a {kind})")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not valid JSON, so not a {kind}: {exc}") from None


def dataclass_from_dict(cls, data: dict, what: str):
    """``cls(**data)`` for a config dataclass, refusing unknown keys in one line naming them.

    Parameters
    ----------
    cls : a dataclass type
    data : dict
        Field values (from a config's JSON or the command line).
    what : str
        The config's name in the message (``"RigFormerConfig"``, ``"augmentation"``).

    Raises
    ------
    ValueError
        ``unknown WHAT keys [...] (known: ...)``.
    """
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"unknown {what} keys {unknown} (known: {', '.join(sorted(known))})")
    return cls(**data)


class JsonlLog:
    """A run's log: one JSON object per line, each flushed as soon as it is written.

    Parameters
    ----------
    path : path-like
        The log file (``train_log.jsonl``).
    resume_step : int, optional
        Continue an existing log: keep the rows whose ``step`` is at most this (an
        interrupted run may have logged past its last checkpoint) and append after them.
        Default: start an empty log.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "log.jsonl"
    >>> with JsonlLog(path) as log:
    ...     log.write({"step": 1, "loss": 2.5})
    ...     log.write({"step": 2, "loss": 2.0})
    >>> with JsonlLog(path, resume_step=1) as log:
    ...     log.write({"step": 2, "loss": 1.9})
    >>> path.read_text().splitlines()
    ['{"step": 1, "loss": 2.5}', '{"step": 2, "loss": 1.9}']
    """

    def __init__(self, path, resume_step: int | None = None):
        self.path = Path(path)
        kept = ""
        if resume_step is not None and self.path.is_file():
            rows = self.path.read_text().splitlines()
            kept = "".join(
                r + "\n" for r in rows if r.strip() and json.loads(r)["step"] <= resume_step
            )
        self.path.write_text(kept)
        self._file = self.path.open("a")

    def write(self, row: dict) -> None:
        """Append one row."""
        self._file.write(json.dumps(row) + "\n")
        self._file.flush()

    def close(self) -> None:
        """Close the file (rows already written stay)."""
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def parameter_groups(model, weight_decay: float) -> list[dict]:
    """AdamW parameter groups: weight decay on tensors of 2 or more dimensions only (matrices
    and embeddings), none on biases and norms.

    Parameters
    ----------
    model : torch.nn.Module
    weight_decay : float

    Returns
    -------
    list of two dicts for ``torch.optim.AdamW``
    """
    params = [p for p in model.parameters() if p.requires_grad]
    return [
        {"params": [p for p in params if p.dim() >= 2], "weight_decay": weight_decay},
        {"params": [p for p in params if p.dim() < 2], "weight_decay": 0.0},
    ]


def warmup_cosine(step: int, lr: float, min_lr: float, warmup: int, total: int) -> float:
    """The learning rate of every training loop: linear warm-up, then cosine decay.

    Parameters
    ----------
    step : int
        0-based optimizer step.
    lr, min_lr : float
        Peak and final learning rate.
    warmup : int
        Steps of linear warm-up from ``lr / warmup`` to ``lr`` (0: none).
    total : int
        The step at which the cosine reaches ``min_lr`` (it stays there after).

    Returns
    -------
    float

    Examples
    --------
    >>> warmup_cosine(0, 1.0, 0.1, 0, 10), warmup_cosine(10, 1.0, 0.1, 0, 10)
    (1.0, 0.1)
    >>> warmup_cosine(0, 1.0, 0.0, 4, 10)
    0.25
    """
    if step < warmup:
        return lr * (step + 1) / warmup
    span = max(total - warmup, 1)
    progress = min((step - warmup) / span, 1.0)
    return min_lr + 0.5 * (lr - min_lr) * (1 + math.cos(math.pi * progress))
