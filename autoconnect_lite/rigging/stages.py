"""Timing the stages of ``rig`` and ``skin``: seconds per stage, a progress bar, torch threads.

Explained in lesson 06.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

import torch
from tqdm.auto import tqdm


class StageClock:
    """Seconds of named stages that run one after the other, with a tqdm bar over them.

    Parameters
    ----------
    stages : tuple of str
        The stages, in the order they run.
    bar : tqdm
        The bar, of ``len(stages)`` steps.

    Attributes
    ----------
    seconds : dict of str to float
        Wall-clock seconds of each stage done so far.
    """

    def __init__(self, stages: tuple[str, ...], bar):
        self.stages = stages
        self.seconds: dict[str, float] = {}
        self._bar = bar
        self._bar.set_postfix_str(stages[0])
        self._clock = time.perf_counter()

    def done(self, stage: str) -> None:
        """Close ``stage`` (the next one of :attr:`stages`) and start the next."""
        now = time.perf_counter()
        self.seconds[stage] = now - self._clock
        self._clock = now
        self._bar.update(1)
        if len(self.seconds) < len(self.stages):
            self._bar.set_postfix_str(self.stages[len(self.seconds)])


@contextlib.contextmanager
def timed_stages(
    stages: tuple[str, ...], desc: str, threads: int | None, progress: bool
) -> Iterator[StageClock]:
    """A :class:`StageClock` for a ``with`` block that runs under ``threads`` torch threads.

    Parameters
    ----------
    stages : tuple of str
        The stages, in order.
    desc : str
        The progress bar's label.
    threads : int or None
        torch CPU threads inside the block (restored on leaving it, also on an error);
        ``None`` keeps torch's own setting.
    progress : bool
        Show the bar.

    Examples
    --------
    >>> with timed_stages(("load", "work"), "demo", threads=None, progress=False) as clock:
    ...     clock.done("load")
    ...     clock.done("work")
    >>> list(clock.seconds)
    ['load', 'work']
    """
    old_threads = torch.get_num_threads()
    bar = tqdm(total=len(stages), desc=desc, disable=not progress, leave=False)
    try:
        if threads is not None:
            torch.set_num_threads(int(threads))
        yield StageClock(stages, bar)
    finally:
        torch.set_num_threads(old_threads)
        bar.close()


def seconds_line(seconds: dict[str, float]) -> str:
    """``"seconds: load 0.10, work 1.20; total 1.30"``, as the summaries print it."""
    stages = ", ".join(f"{k} {v:.2f}" for k, v in seconds.items())
    return f"seconds: {stages}; total {sum(seconds.values()):.2f}"
