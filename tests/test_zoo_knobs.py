"""Tests of the zoo's knobs (issue 18): ``detail="dense"`` and ``pose="contact"``."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from autoconnect_lite import lbs
from autoconnect_lite.zoo import FAMILIES, make_character
from autoconnect_lite.zoo.contact import (
    handle_distances,
    mass_outside_nearest,
    mass_outside_nearest_share,
)

#: Digests of the default characters computed on main before the knobs existed
#: (vertices, faces, joints, parents, weights, joint names).
MAIN_DIGESTS = {
    ("biped", 0): "3357a27aa84798c3",
    ("biped", 7): "f71eebc204ead596",
    ("quadruped", 0): "d83a278fa2fec8a4",
    ("quadruped", 7): "0dd31cfadb13e37b",
    ("bird", 0): "4abf93a20285ba06",
    ("bird", 7): "1dd949ccd37d1be9",
    ("fish", 0): "1ba7c11418ee3f11",
    ("fish", 7): "5801c550b5c54624",
    ("snake", 0): "321df5325097adcb",
    ("snake", 7): "25698078668649f7",
    ("spider", 0): "f9c723088bf02ec9",
    ("spider", 7): "5049dfca55fe1bf1",
    ("octopus", 0): "54263f66d0e3b85e",
    ("octopus", 7): "398ffb93c7aa4c34",
    ("dragon", 0): "8309c1a5128cf965",
    ("dragon", 7): "a7534a6a70cb7de3",
}


def digest(c) -> str:
    h = hashlib.sha256()
    for a in (c.vertices, np.asarray(c.mesh.faces), c.skeleton.joints, c.skeleton.parents,
              c.weights):
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    h.update(repr(c.skeleton.names).encode())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("family,seed", sorted(MAIN_DIGESTS))
def test_defaults_are_the_characters_of_main(family, seed):
    expected = MAIN_DIGESTS[(family, seed)]
    assert digest(make_character(family, seed)) == expected
    assert digest(make_character(family, seed, pose="rest", detail="base")) == expected
