"""How an exercise is checked: the student's function against the library on many cases.

A check calls the student's function on a list of :class:`Case` s (random ones and edge
cases, each with the answer the library's reference implementation gives) and returns a
:class:`CheckResult`, never raising, so a notebook still runs top to bottom:

- ``"not attempted"`` when the function still raises ``NotImplementedError`` or returns
  ``None`` / ``...`` on the first case (the stub as shipped);
- ``"wrong"`` naming the first case that failed, what was expected and what came back (or
  the exception the function raised there); the case's arguments are kept in
  :attr:`CheckResult.inputs` so they can be tried again by hand;
- ``"correct"`` when every case agrees.

Explained in every lesson's exercises (notebooks/, cells tagged ``exercise``).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

NOT_ATTEMPTED, WRONG, CORRECT = "not attempted", "wrong", "correct"


@dataclass(frozen=True)
class Exercise:
    """One exercise of a lesson: the function the student writes and its check.

    Attributes
    ----------
    lesson : str
        ``"00"`` … ``"07"``, the notebook's number.
    function : str
        Name of the function the student writes in the cell tagged ``exercise``
        (unique over the course; the solutions file defines the same name).
    title : str
        What the exercise is about, as its notebook heading says.
    check : callable
        ``check(function) -> CheckResult``.
    """

    lesson: str
    function: str
    title: str
    check: Callable[[Callable], CheckResult]


@dataclass(frozen=True)
class CheckResult:
    """What a check found.

    Attributes
    ----------
    title : str
        The exercise.
    status : {"not attempted", "wrong", "correct"}
    message : str
        What to do next (not attempted), what failed (wrong) or what was checked (correct).
    inputs : tuple or None
        The arguments of the failing case (wrong only), to call the function on by hand.
    """

    title: str
    status: str
    message: str
    inputs: tuple | None = None

    @property
    def passed(self) -> bool:
        return self.status == CORRECT

    def __repr__(self) -> str:
        head = {NOT_ATTEMPTED: "not attempted yet", WRONG: "not quite", CORRECT: "correct"}
        return f"{self.title}: {head[self.status]}. {self.message}"


@dataclass(frozen=True)
class Case:
    """One call of the student's function and the answer it should give.

    Attributes
    ----------
    description : str
        The case in words (shown when it fails), e.g. "a chain of 6 joints numbered from
        the leaf up".
    args : tuple
        Positional arguments (deep-copied for every call, so a function that changes its
        inputs cannot spoil later cases).
    expected : Any
        The reference answer.
    """

    description: str
    args: tuple
    expected: Any


#: A comparison returns ``None`` when ``got`` matches ``expected``, else what differs.
Compare = Callable[[Any, Any, Case], "str | None"]


def run_cases(
    title: str, function: Callable, cases: Sequence[Case], compare: Compare, success: str
) -> CheckResult:
    """Call ``function`` on every case and compare with the expected answers.

    Parameters
    ----------
    title : str
        The exercise, e.g. ``"Exercise 00.1 (levels)"``.
    function : callable
        The student's function.
    cases : sequence of Case
    compare : callable
        ``compare(got, expected, case) -> str | None``.
    success : str
        The message of a correct answer (what was checked).

    Returns
    -------
    CheckResult
    """
    name = getattr(function, "__name__", repr(function))
    if not callable(function):
        return CheckResult(title, NOT_ATTEMPTED, f"expected a function, got {function!r}.")
    for i, case in enumerate(cases):
        where = f"case {i + 1} of {len(cases)} ({case.description})"
        try:
            got = function(*copy.deepcopy(case.args))
        except NotImplementedError:
            return CheckResult(
                title,
                NOT_ATTEMPTED,
                f"{name} still raises NotImplementedError: write its body (the cell above), "
                "run that cell, then run this one again.",
            )
        except Exception as exc:  # noqa: BLE001 (the student's bug: reported, not raised)
            return CheckResult(
                title, WRONG, f"{where}: {name} raised {type(exc).__name__}: {exc}", case.args
            )
        if got is None or got is Ellipsis:
            if i == 0:
                return CheckResult(
                    title,
                    NOT_ATTEMPTED,
                    f"{name} returned {got!r}: write its body so that it returns the answer "
                    "(the cell above), run that cell, then run this one again.",
                )
            return CheckResult(title, WRONG, f"{where}: {name} returned {got!r}", case.args)
        try:
            problem = compare(got, case.expected, case)
        except Exception as exc:  # noqa: BLE001 (an answer the comparison cannot read)
            problem = f"could not read the answer {short(got)}: {type(exc).__name__}: {exc}"
        if problem is not None:
            return CheckResult(title, WRONG, f"{where}: {problem}", case.args)
    return CheckResult(title, CORRECT, success)


def short(value: Any, limit: int = 160) -> str:
    """``value`` as at most ``limit`` characters (arrays rounded to 4 decimals, numbers to
    6 significant digits)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        text = np.array2string(value, precision=4, suppress_small=True, threshold=40)
    elif isinstance(value, np.ndarray):
        text = np.array2string(value, threshold=40)
    else:
        text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def as_array(got: Any) -> np.ndarray:
    """An answer (array, list, tensor) as a numpy array."""
    if hasattr(got, "detach"):  # a torch tensor
        got = got.detach().cpu().numpy()
    return np.asarray(got)


def compare_arrays(
    got: Any, expected: np.ndarray, atol: float = 0.0, what: str = "entry"
) -> str | None:
    """``None`` when ``got`` has ``expected``'s shape and values (within ``atol``), else
    the shape that differs or the first entry that does."""
    expected = np.asarray(expected)
    a = as_array(got)
    if a.shape != expected.shape:
        return f"expected an array of shape {expected.shape}, got shape {a.shape}"
    if expected.dtype.kind in "iub" and atol == 0:
        wrong = a != expected
    else:
        a = a.astype(np.float64)
        wrong = ~np.isclose(a, expected, atol=atol, rtol=0)
    if not wrong.any():
        return None
    first = tuple(int(i) for i in np.argwhere(wrong)[0])
    index = first[0] if len(first) == 1 else first
    return (
        f"{int(wrong.sum())} of {wrong.size} entries differ; the first at {what} {index}: "
        f"expected {short(expected[first])}, got {short(a[first])}"
    )


def compare_numbers(got: Any, expected: float, tol: float = 1e-9) -> str | None:
    """``None`` when the number ``got`` equals ``expected`` within a relative and absolute
    ``tol``, else both values."""
    value = float(as_array(got))
    if np.isclose(value, expected, rtol=tol, atol=tol):
        return None
    return f"expected {expected:.6g}, got {value:.6g}"


def compare_named(got: Any, expected: Sequence[float], names: Sequence[str], tol: float = 1e-9):
    """``None`` when the numbers ``got`` equal ``expected`` (within a relative and absolute
    ``tol``), else each one that differs, by name."""
    values = [float(as_array(v)) for v in got]
    if len(values) != len(expected):
        return f"expected {len(expected)} numbers ({', '.join(names)}), got {len(values)}"
    wrong = [
        f"{k}: expected {e:.6g}, got {g:.6g}"
        for k, e, g in zip(names, expected, values, strict=True)
        if not np.isclose(g, e, rtol=tol, atol=tol)
    ]
    return "; ".join(wrong) if wrong else None


@dataclass(frozen=True)
class Chosen:
    """The function the cells after an exercise run: the student's once attempted, else the
    library's (see :func:`yours_or_library`). Call it like either.

    Attributes
    ----------
    result : CheckResult
        The check of the student's function.
    function : callable
        What runs: the student's function, or the library's while the exercise is not
        attempted.
    yours : bool
        Whether ``function`` is the student's.
    name : str
        What runs, in words (``"your my_encode"``, ``"the library's encode"``).
    """

    result: CheckResult
    function: Callable
    yours: bool
    name: str

    def __call__(self, *args, **kwargs):
        return self.function(*args, **kwargs)

    def __repr__(self) -> str:
        if not self.yours:
            after = f"The cells below run {self.name} until you write yours."
        elif self.result.passed:
            after = f"The cells below run {self.name}."
        else:
            after = (
                f"The cells below run {self.name}, which its check found wrong: what they "
                "print is what your function gives, and their assertions may fail."
            )
        return f"{self.result!r}\n{after}"


def yours_or_library(result: CheckResult, yours: Callable, library: Callable) -> Chosen:
    """The function later cells of a lesson run for one exercise.

    The student's function once it is attempted (its check found it correct or wrong: a
    wrong one runs too, so that its effect on the lesson's results shows), the library's
    own while it is not (the stub as shipped), so the lesson runs top to bottom either way.

    Parameters
    ----------
    result : CheckResult
        ``check_...(yours)``, the check of the student's function.
    yours : callable
        The student's function.
    library : callable
        The library's function with the same signature (the reference the check compares
        with).

    Returns
    -------
    Chosen
        Callable; its ``repr`` shows the check and says which function runs.

    Explained in lessons 01 to 07 (their central exercise).
    """
    if result.status == NOT_ATTEMPTED:
        name = getattr(library, "__name__", repr(library))
        return Chosen(result, library, False, f"the library's {name}")
    name = getattr(yours, "__name__", repr(yours))
    return Chosen(result, yours, True, f"your {name}")
