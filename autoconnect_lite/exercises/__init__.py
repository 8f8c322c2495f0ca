"""The course's exercises: one check per function a student writes in a lesson.

Each lesson's notebook holds its exercises as stubs, code cells tagged ``exercise`` (in the
cell metadata ``tags``) that define a function whose body the student writes; the cell
below calls its check, e.g. ``check_levels(my_levels)``. A check tries the function on
random and edge cases against the library's own implementation of the definition and
returns a :class:`~.checking.CheckResult`: *not attempted* for the stub as shipped, *wrong*
naming the failing case with what was expected and what came back, or *correct*. It never
raises, so every lesson still runs top to bottom. The solutions are in
``notebooks/solutions/NN_<lesson>.py``, one function per exercise.

- :mod:`.checking`: the result type and the runner every check uses;
- :mod:`.cases`: skeletons the checks try answers on;
- one module per lesson: :mod:`.tour` (00), :mod:`.tokenization` (01), :mod:`.rigformer`
  (02), :mod:`.reward_design` (03), :mod:`.dpo` (04), :mod:`.skinning` (05),
  :mod:`.end_to_end` (06), :mod:`.statistics` (07).

:func:`all_exercises` lists every exercise of the course by the name of its function.
A notebook imports its lesson's checks, e.g.
``from autoconnect_lite.exercises.tour import check_levels``.

A lesson's central exercise is one of the paper's pieces, and the cells after it run the
student's version: :func:`~.checking.yours_or_library` takes the check's result, the
student's function and the library's, and returns the one later cells call (the student's
once attempted, the library's while it is the stub), saying which.

Explained in every lesson (its exercises section).
"""

from importlib import import_module

from .checking import CORRECT, NOT_ATTEMPTED, WRONG, CheckResult, Chosen, Exercise, yours_or_library

#: The lesson modules, in lesson order.
LESSON_MODULES = (
    "tour",
    "tokenization",
    "rigformer",
    "reward_design",
    "dpo",
    "skinning",
    "end_to_end",
    "statistics",
)


def all_exercises() -> dict[str, Exercise]:
    """Every exercise of the course, keyed by the function the student writes.

    The lesson modules are imported here, not with the package, so a notebook that
    imports one lesson's checks does not pay for the others' imports (torch, the models).
    """
    out: dict[str, Exercise] = {}
    for name in LESSON_MODULES:
        for exercise in import_module(f"{__name__}.{name}").EXERCISES:
            out[exercise.function] = exercise
    return out


__all__ = [
    "CORRECT",
    "LESSON_MODULES",
    "NOT_ATTEMPTED",
    "WRONG",
    "CheckResult",
    "Chosen",
    "Exercise",
    "all_exercises",
    "yours_or_library",
]
