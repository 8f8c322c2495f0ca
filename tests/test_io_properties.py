"""Property tests of the file round trips (DESIGN §8): any small skinned character saved
as glTF (``.glb``, ``.gltf``), RigNet ``rig_info`` text or Articulation-XL ``.npz`` loads back
as the same character, within each format's precision. Drawn by hypothesis
(``strategies.skinned_characters``): random trees numbered in any order, joint names, a
triangle soup, one to six influences a vertex."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from strategies import skinned_characters

from autoconnect_lite import Character
from autoconnect_lite.io import load_character, save_character

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _round_trip(character: Character, name: str) -> Character:
    with tempfile.TemporaryDirectory() as folder:
        return load_character(save_character(character, Path(folder) / name))


def _same_tree_and_faces(a: Character, b: Character) -> None:
    np.testing.assert_array_equal(b.skeleton.parents, a.skeleton.parents)
    assert b.skeleton.names == a.skeleton.names
    np.testing.assert_array_equal(np.asarray(b.mesh.faces), np.asarray(a.mesh.faces))
    assert b.n_vertices == a.n_vertices


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
@SETTINGS
@given(character=skinned_characters())
def test_gltf_round_trip_keeps_any_skinned_character(suffix, character):
    # float32 in the file: positions within 1e-5 (joints are chained local translations),
    # weights renormalized within 1e-6
    back = _round_trip(character, f"c{suffix}")
    _same_tree_and_faces(character, back)
    np.testing.assert_allclose(back.vertices, character.vertices, atol=1e-5, rtol=0)
    np.testing.assert_allclose(back.skeleton.joints, character.skeleton.joints, atol=1e-5, rtol=0)
    np.testing.assert_allclose(back.weights, character.weights, atol=1e-6, rtol=0)
    assert back.family == character.family


@SETTINGS
@given(character=skinned_characters())
def test_rignet_round_trip_keeps_any_skinned_character(character):
    # text written at full precision: positions exact, weights to 1e-12
    back = _round_trip(character, "rig/c.txt")
    _same_tree_and_faces(character, back)
    np.testing.assert_array_equal(back.vertices, character.vertices)
    np.testing.assert_array_equal(back.skeleton.joints, character.skeleton.joints)
    np.testing.assert_allclose(back.weights, character.weights, atol=1e-12, rtol=0)


@SETTINGS
@given(character=skinned_characters())
def test_npz_round_trip_keeps_any_skinned_character(character):
    back = _round_trip(character, "c.npz")
    _same_tree_and_faces(character, back)
    np.testing.assert_array_equal(back.vertices, character.vertices)
    np.testing.assert_array_equal(back.skeleton.joints, character.skeleton.joints)
    np.testing.assert_allclose(back.weights, character.weights, atol=1e-12, rtol=0)
    assert back.family == character.family
