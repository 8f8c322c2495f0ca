"""The ``>>>`` examples in the library's docstrings run and print what they say."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import autoconnect_lite

MODULES = sorted(
    m.name for m in pkgutil.walk_packages(autoconnect_lite.__path__, "autoconnect_lite.")
)


def test_the_examples_are_found():
    finder = doctest.DocTestFinder()
    found = sum(
        len(t.examples) for name in MODULES for t in finder.find(importlib.import_module(name))
    )
    assert found >= 20


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
