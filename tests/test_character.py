"""Character validation and the normalized frame (DESIGN §1)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from autoconnect_lite import Character, CharacterError, Skeleton, normalize


def test_normalize_fits_the_unit_cube_and_maps_joints_alike(tube_character):
    c = tube_character
    mesh = c.mesh.copy()
    mesh.apply_scale([3.0, 2.0, 5.0])
    mesh.apply_translation([10, -4, 2])
    skeleton = c.skeleton.with_joints(c.skeleton.joints * [3.0, 2.0, 5.0] + [10, -4, 2])
    out, sk, transform = normalize(mesh, skeleton)
    lo, hi = out.vertices.min(0), out.vertices.max(0)
    assert np.isclose((hi - lo).max(), 1.0)
    assert np.allclose((hi + lo) / 2, 0)
    assert np.all(lo >= -0.5 - 1e-12) and np.all(hi <= 0.5 + 1e-12)
    assert np.allclose(sk.joints, transform.apply(skeleton.joints))
    assert np.allclose(transform.invert(sk.joints), skeleton.joints)
    assert np.allclose(transform.invert(out.vertices), mesh.vertices)
    assert np.isclose(transform.scale, 1 / 5.0)
    # the input is not modified
    assert np.isclose(mesh.vertices[:, 2].max() - mesh.vertices[:, 2].min(), 5.0)


def test_normalize_without_skeleton(tube_character):
    out, sk, _ = normalize(tube_character.mesh)
    assert sk is None and len(out.vertices) == tube_character.n_vertices


def test_normalized_character_keeps_weights(tube_character):
    norm, transform = tube_character.normalized()
    assert np.array_equal(norm.weights, tube_character.weights)
    assert np.allclose(transform.invert(norm.skeleton.joints), tube_character.skeleton.joints)


def test_degenerate_meshes_are_refused():
    flat = trimesh.Trimesh(np.zeros((3, 3)), [[0, 1, 2]], process=False)
    with pytest.raises(CharacterError, match="zero extent"):
        normalize(flat)
    nan = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], [[0, 1, 2]], process=False)
    with pytest.raises(CharacterError, match="vertex 2 has a non-finite"):
        normalize(nan)


@pytest.fixture
def parts(tube_character):
    return tube_character.mesh, tube_character.skeleton, tube_character.weights


def test_weights_that_do_not_sum_to_one_are_named(parts):
    mesh, sk, w = parts
    bad = w.copy()
    bad[7] *= 0.5
    with pytest.raises(CharacterError, match=r"vertex 7 sum to 0\.5"):
        Character(mesh, sk, bad)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda w: w[:, :3], r"shape \(V, J\)"),
        (
            lambda w: np.where(np.arange(w.shape[0])[:, None] == 3, np.nan, w),
            "vertex 3 are not finite",
        ),
        (lambda w: w - 0.1 * (np.arange(w.shape[1]) == 0), "negative"),
    ],
)
def test_bad_weights(parts, edit, match):
    mesh, sk, w = parts
    with pytest.raises(CharacterError, match=match):
        Character(mesh, sk, edit(w.copy()))


def test_wrong_types(parts):
    mesh, sk, w = parts
    with pytest.raises(CharacterError, match=r"trimesh\.Trimesh"):
        Character(mesh.vertices, sk, w)
    with pytest.raises(CharacterError, match="Skeleton"):
        Character(mesh, sk.joints, w)


def test_weights_are_renormalized_exactly(parts):
    mesh, sk, w = parts
    noisy = w * (1 + 1e-4)
    c = Character(mesh, sk, noisy)
    assert np.allclose(c.weights.sum(1), 1, atol=1e-12)
    assert c.influences().shape == w.shape


def test_character_errors_are_value_errors():
    assert issubclass(CharacterError, ValueError)
    with pytest.raises(ValueError):
        Character(trimesh.Trimesh(), Skeleton([[0, 0, 0]], [-1]), np.ones((0, 1)))


@pytest.mark.parametrize("family", ["biped", "spider", "snake"])
def test_without_end_joints_drops_the_weightless_tips_only(family):
    from autoconnect_lite.zoo import make_character

    ch = make_character(family, 3)
    bare = ch.without_end_joints()
    tips = [j for j in ch.skeleton.leaves if ch.weights[:, j].max() == 0]
    assert tips, "zoo chains end in tip joints that carry no weight"
    assert ch.end_joints == sorted(int(j) for j in tips) and bare.end_joints == []
    assert bare.skeleton.n_joints == ch.skeleton.n_joints - len(tips)
    kept = [j for j in range(ch.skeleton.n_joints) if j not in tips]
    np.testing.assert_allclose(bare.weights, ch.weights[:, kept], atol=1e-12)
    np.testing.assert_array_equal(bare.skeleton.joints, ch.skeleton.joints[kept])
    # the leaves now carry weight: each moves the part beyond it, as in an artist's rig
    assert (bare.weights[:, bare.skeleton.leaves].sum(axis=0) > 0).all()
    assert bare.without_end_joints().skeleton == bare.skeleton  # nothing left to drop
