"""Run scaffolding that every training loop shares: the JSON-lines log, atomic saves, the
resume point (a group of files saved all together or not at all), reading a JSON file that
must be of a given kind, configs from JSON, and the learning-rate schedule.

Pre-training (:mod:`autoconnect_lite.pretrain.train`), DPO post-training
(:mod:`autoconnect_lite.dpo.post_train`) and skinning training
(:mod:`autoconnect_lite.skinning.train`) write their folders with these, so a run folder
always looks the same (DESIGN §8): files appear whole or not at all, and the log is one JSON
object per line.

Where a run's model runs (``--device``, autocast) is :mod:`autoconnect_lite.runs.devices`.

Explained in lesson 02.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

#: A run folder's JSON-lines log (DESIGN §8), in every training loop's run folder.
RUN_LOG = "train_log.jsonl"
#: A run folder's summary, written when the run ends.
RUN_SUMMARY = "summary.json"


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


#: The folder inside a run folder that holds the resume points' files.
RESUME_DIR = "resume"


def save_resume_point(folder, state_file: str, state: dict, write: Callable[[Path], None]) -> Path:
    """Save what a run resumes from (weights, optimizer state, ...) as one group.

    Several files written one after another are not atomic together: a run killed between
    the weights and the optimizer state would resume new weights with old moments. So
    ``write`` fills a fresh folder ``resume/step-NNNNNNNN.partial``, which is renamed to
    ``resume/step-NNNNNNNN`` when complete; then ``state_file`` is written (atomically) with
    ``state`` and the folder's name. That last write is the commit: until it happens the
    previous resume point is the one ``state_file`` names, whole. Older step folders and
    partial ones left by a killed run are removed after the commit.

    Parameters
    ----------
    folder : path-like
        The run folder (created when missing).
    state_file : str
        Name of the state file in ``folder`` (``train_state.json``).
    state : dict
        JSON-serializable; must hold ``step`` (int).
    write : callable
        ``write(directory)`` writes the point's files into ``directory``.

    Returns
    -------
    Path
        The new resume point's folder.

    Examples
    --------
    >>> import tempfile
    >>> run = Path(tempfile.mkdtemp())
    >>> _ = save_resume_point(run, "state.json", {"step": 1}, lambda d: (d / "w").write_text("1"))
    >>> _ = save_resume_point(run, "state.json", {"step": 2}, lambda d: (d / "w").write_text("2"))
    >>> state, files = load_resume_point(run, "state.json")
    >>> state["step"], (files / "w").read_text(), sorted(p.name for p in (run / RESUME_DIR).iterdir())
    (2, '2', ['step-00000002'])
    """
    folder = Path(folder)
    root = folder / RESUME_DIR
    root.mkdir(parents=True, exist_ok=True)
    name = f"step-{int(state['step']):08d}"
    partial = root / f"{name}.partial"
    final = root / name
    for stale in (partial, final):  # left by a run killed at this very step
        if stale.exists():
            shutil.rmtree(stale)
    partial.mkdir()
    write(partial)
    partial.rename(final)
    write_json(folder / state_file, {**state, "files": f"{RESUME_DIR}/{name}"}, indent=None)
    for other in root.iterdir():
        if other.name != name:
            shutil.rmtree(other, ignore_errors=True)
    return final


def load_resume_point(folder, state_file: str) -> tuple[dict, Path] | None:
    """The committed resume point of a run folder: ``(state, files folder)``, or ``None``
    when the run has none (never saved one, or completed and dropped it).

    Raises
    ------
    ValueError
        When the state file names a folder that is not there (the run folder was edited by
        hand, or copied without it).
    """
    folder = Path(folder)
    path = folder / state_file
    if not path.is_file():
        return None
    state = read_json(path, "training state")
    files = folder / str(state.get("files", ""))
    if "files" not in state or not files.is_dir():
        raise ValueError(
            f"{path} names the resume point {state.get('files')!r}, which is not in {folder}"
        )
    return state, files


def drop_resume_point(folder, state_file: str) -> None:
    """Remove a run's resume point and its state file (a completed run needs neither)."""
    folder = Path(folder)
    (folder / state_file).unlink(missing_ok=True)
    shutil.rmtree(folder / RESUME_DIR, ignore_errors=True)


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


# ---------------------------------------------------------------------- checkpoints (DESIGN §8)
#: The weights of every checkpoint folder (safetensors, so nothing is unpickled).
CHECKPOINT_WEIGHTS = "model.safetensors"
#: Beside them: ``{"kind": ..., "config": {...}, "meta": {...}}``.
CHECKPOINT_CONFIG = "config.json"


def save_checkpoint_files(directory, state: dict, kind: str, config: dict, meta=None) -> Path:
    """Write a checkpoint folder: the weights and ``config.json``, each atomically.

    Every model of the library is saved by this, so every checkpoint has the same two files
    and one schema: ``kind`` (which model, e.g. ``"autoconnect-lite/skinning"``), its
    ``config`` and ``meta`` (JSON facts such as the step and training time).

    Parameters
    ----------
    directory : path-like
        Created when missing.
    state : dict of str to torch.Tensor
        A state dict; tensors are copied to the CPU, contiguous.
    kind : str
    config : dict
        The model's config as JSON.
    meta : dict, optional

    Returns
    -------
    Path
        The directory.
    """
    from safetensors.torch import save_file

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().cpu().contiguous() for k, v in state.items()}
    with atomic_path(directory / CHECKPOINT_WEIGHTS) as tmp:
        save_file(tensors, str(tmp))
    doc = {"kind": kind, "config": config, "meta": dict(meta or {})}
    write_json(directory / CHECKPOINT_CONFIG, doc)
    return directory


def read_checkpoint_config(
    directory, kind: str, what: str, untagged: bool = False
) -> tuple[dict, dict]:
    """The ``config`` and ``meta`` of a checkpoint folder of ``kind``.

    Parameters
    ----------
    directory : path-like
    kind : str
        The kind the caller can load.
    what : str
        What the messages call it (``"skinning"``, ``"RigFormer"``).
    untagged : bool
        Also accept a ``config.json`` without a ``kind`` (checkpoints written before the
        kind was recorded: the shipped RigFormer ones).

    Raises
    ------
    FileNotFoundError
        When ``config.json`` is missing.
    ValueError
        When it is not a checkpoint of ``kind``: the message names the file and its kind.
    """
    directory = Path(directory)
    path = directory / CHECKPOINT_CONFIG
    if not path.is_file():
        raise FileNotFoundError(f"{directory} is not a {what} checkpoint: {path} is missing")
    doc = read_json(path, f"{what} config")
    found = doc.get("kind") if isinstance(doc, dict) else None
    if found != kind and not (found is None and untagged):
        raise ValueError(f"{path} is not a {what} checkpoint (kind {found!r}, expected {kind!r})")
    if not isinstance(doc, dict) or not isinstance(doc.get("config"), dict):
        raise ValueError(f"{path} is not a {what} checkpoint config (no 'config' object)")
    meta = doc.get("meta", {})
    return doc["config"], meta if isinstance(meta, dict) else {}


def read_checkpoint_weights(directory, device="cpu") -> dict:
    """The tensors of a checkpoint folder's ``model.safetensors`` on ``device``.

    Raises
    ------
    FileNotFoundError
        When the weights are missing.
    """
    from safetensors.torch import load_file

    path = Path(directory) / CHECKPOINT_WEIGHTS
    if not path.is_file():
        raise FileNotFoundError(f"{directory} has a config but no weights ({path} is missing)")
    return load_file(str(path), device=str(device))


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
