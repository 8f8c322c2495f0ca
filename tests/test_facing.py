"""``rig --facing search``: a mesh turned about the vertical is rigged in the quarter turn the
model reads best, and the rig comes back in the mesh's own orientation."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from autoconnect_lite.cli import main
from autoconnect_lite.metrics import cd_j2j
from autoconnect_lite.rigging import RigOptions, rig_mesh
from autoconnect_lite.rigging.facing import (
    check_facing,
    turn_matrix,
    turn_points,
    turn_skeleton,
)
from autoconnect_lite.zoo import make_character


def turned(character, k):
    """The character's mesh and skeleton turned by k quarter turns about z."""
    r = turn_matrix(k)
    mesh = trimesh.Trimesh(character.mesh.vertices @ r.T, character.mesh.faces, process=False)
    return mesh, turn_skeleton(character.skeleton, k)


def test_quarter_turns_are_exact_and_undo_each_other():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(50, 6))
    assert np.array_equal(turn_matrix(1) @ [1, 0, 0], [0, 1, 0])  # +x to +y: counter-clockwise
    assert np.array_equal(turn_matrix(4), np.eye(3))
    np.testing.assert_allclose(turn_points(turn_points(points, 1), 3), points, atol=1e-12)
    assert np.allclose(turn_points(points, 2)[:, [2, 5]], points[:, [2, 5]])  # z is kept
    with pytest.raises(ValueError, match="facing must be one of"):
        check_facing("north")
    with pytest.raises(ValueError, match="facing must be one of"):
        RigOptions(facing="north")


def test_a_turned_quadruped_is_found_and_rigged_in_its_own_orientation():
    character = make_character("quadruped", 1_000_001)  # a test character, facing -y
    mesh, truth = turned(character, 1)  # now facing +x
    given = rig_mesh(mesh, candidates=1, progress=False)
    search = rig_mesh(mesh, candidates=1, facing="search", progress=False)
    # the search turns it back to face -y (three more quarter turns) to rig it ...
    assert search.notes[-1].startswith("rigged turned 270 degrees about z")
    # ... and hands the rig back in the mesh's own orientation, much closer to the truth
    assert cd_j2j(search.skeleton, truth) < 0.5 * cd_j2j(given.skeleton, truth)
    candidate = search.candidates[search.chosen]  # the candidates come back turned too
    assert cd_j2j(candidate, search.normalized.skeleton) < 0.05
    np.testing.assert_allclose(search.character.vertices, mesh.vertices, atol=1e-9)
    # facing as the zoo does, the search keeps the mesh as it is: the same rig as given's
    own = rig_mesh(character.mesh, candidates=1, progress=False)
    kept = rig_mesh(character.mesh, candidates=1, facing="search", progress=False)
    assert not any("turned" in n for n in kept.notes)
    assert kept.skeleton == own.skeleton
    np.testing.assert_array_equal(kept.character.weights, own.character.weights)


def test_evaluate_rig_takes_facing_only_with_real_rigs(capsys):
    assert main(["evaluate-rig", "--facing", "search", "--count", "1"]) == 2
    err = capsys.readouterr().err
    assert "give it with --real-rigs" in err and len(err.strip().splitlines()) == 1


def test_the_rig_command_searches_when_asked(tmp_path, capsys):
    mesh, _ = turned(make_character("quadruped", 1_000_001), 1)
    source = tmp_path / "turned.obj"
    mesh.export(source)
    out = tmp_path / "rigged.glb"
    argv = ["rig", str(source), "-o", str(out), "--candidates", "1", "--facing", "search"]
    assert main(argv) == 0 and out.is_file()
    assert "rigged turned 270 degrees about z" in capsys.readouterr().out
