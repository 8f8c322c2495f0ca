"""The one error type of file I/O: a file that cannot be read or written as a character."""

from __future__ import annotations

from pathlib import Path


class CharacterFileError(ValueError):
    """A character file that is missing, of an unknown kind, or malformed.

    The message names the file and the problem (``"Fox.glb: vertex 12 ..."``).

    Attributes
    ----------
    path : pathlib.Path
        The file concerned.
    problem : str
        What is wrong, without the file name.
    """

    def __init__(self, path, problem: str):
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
