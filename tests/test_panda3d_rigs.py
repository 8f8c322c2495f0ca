"""``tools/panda3d_rigs.py``: the .egg reader behind the two real pandas from outside
``../shared`` (a small .egg written here; the wheel itself is a 53 MB download, not made in
the tests)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load_tool


@pytest.fixture(scope="module")
def tool():
    return load_tool("panda3d_rigs")


# A y-up character: a quad (two triangles) bound to a hip joint and a leg joint below a
# rotated, translated frame; an IK effector with no weight hangs below the leg.
EGG = """<CoordinateSystem> { Y-Up }
<Comment> { "a test" }
<Group> character {
  <Dart> { 1 }
  <Group> mesh {
    <VertexPool> pool {
      // a comment line, as exporters write them
      <Vertex> 0 { 0 0 0 }
      <Vertex> 1 { 1 0 0 }
      <Vertex> 2 { 1 1 0 }
      <Vertex> 3 { 0 1 0 }
    }
    <Polygon> { <VertexRef> { 0 1 2 3 <Ref> { pool } } }
  }
  <Joint> hip {
    <Transform> { <Translate> { 0 2 0 } }
    <VertexRef> { 0 1 <Scalar> membership { 1 } <Ref> { pool } }
    <VertexRef> { 2 <Scalar> membership { 0.25 } <Ref> { pool } }
    <Joint> leg {
      <Transform> { <RotZ> { 90 } <Translate> { 1 0 0 } }
      <VertexRef> { 2 <Scalar> membership { 0.75 } <Ref> { pool } }
      <Joint> effector {
        <Transform> { <Translate> { 1 0 0 } }
      }
    }
  }
}
"""


def test_an_egg_character_reads_its_mesh_joints_and_weights(tool):
    character = tool.egg_character(EGG)
    sk = character.skeleton
    assert sk.names == ("hip", "leg", "effector")
    assert list(sk.parents) == [-1, 0, 1]
    assert len(character.mesh.faces) == 2  # the quad, fanned
    # y up -> z up: (x, y, z) -> (x, -z, y)
    assert np.allclose(character.vertices[2], [1, 0, 1])
    # hip at (0, 2, 0); the leg rotates 90 degrees about z, then moves 1 along x; row vectors
    # compose local then parent, so the rotation acts on the effector's offset only
    assert np.allclose(sk.joints[0], [0, 0, 2])
    assert np.allclose(sk.joints[1], [1, 0, 2])
    assert np.allclose(sk.joints[2], [1, 0, 3])  # (1, 0, 0) turned to (0, 1, 0) in y up
    assert np.allclose(character.weights[2], [0.25, 0.75, 0])
    assert np.allclose(character.weights[3], [1, 0, 0])  # claimed by no joint: the root


def test_the_deforming_skeleton_drops_joints_with_nothing_weighted_below(tool):
    kept = tool.deforming(tool.egg_character(EGG))
    assert kept.skeleton.names == ("hip", "leg")
    assert np.allclose(kept.weights.sum(1), 1)


def test_an_unread_transform_is_refused_by_name(tool):
    with pytest.raises(ValueError, match="<Shear> is not read"):
        tool.egg_character(EGG.replace("<RotZ> { 90 }", "<Shear> { 1 0 0 }"))
    with pytest.raises(ValueError, match="ends inside <Group> character"):
        tool.egg_character(EGG[: EGG.rindex("}")])
    with pytest.raises(ValueError, match="has no <Joint>"):
        tool.egg_character(EGG[: EGG.index("  <Joint> hip")] + "}\n")
