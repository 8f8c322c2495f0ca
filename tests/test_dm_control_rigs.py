"""``tools/dm_control_rigs.py``: the MuJoCo skin reader behind the dog and the rat from outside
``../shared`` (a small model and skin written here; the wheel itself is a 56 MB download, not
made in the tests)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from conftest import load_tool


@pytest.fixture(scope="module")
def tool():
    return load_tool("dm_control_rigs")


# A torso with a leg below it through an unskinned helper body, and a weightless tail tip.
XML = """<mujoco model="test">
  <worldbody>
    <light name="sun"/>
    <body name="torso" pos="0 0 1">
      <body name="helper">
        <body name="leg" pos="0 0 -1"/>
      </body>
      <body name="tail" pos="-1 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def skin(bones, vertices, faces, n_tex=0) -> bytes:
    out = struct.pack("<4i", len(vertices), n_tex, len(faces), len(bones))
    out += np.asarray(vertices, "<f4").tobytes() + np.zeros(2 * n_tex, "<f4").tobytes()
    out += np.asarray(faces, "<i4").tobytes()
    for name, position, claim in bones:
        out += name.encode().ljust(40, b"\0") + np.asarray(position, "<f4").tobytes()
        out += np.asarray([1, 0, 0, 0], "<f4").tobytes() + struct.pack("<i", len(claim))
        out += np.asarray(list(claim), "<i4").tobytes()
        out += np.asarray(list(claim.values()), "<f4").tobytes()
    return out


VERTICES = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 2]]
FACES = [[0, 1, 2], [0, 2, 3]]
BONES = [
    ("torso", [0, 0, 1], {0: 0.5, 3: 1.0}),
    ("leg", [0, 0, 0], {0: 0.5, 1: 1.0}),  # vertex 2: claimed by no bone
    ("tail", [-1, 0, 1], {}),
]


def test_a_skin_reads_its_mesh_bones_and_weights(tool):
    data = skin(BONES, VERTICES, FACES, n_tex=4)
    vertices, faces, bones = tool.read_skin(data)
    assert np.allclose(vertices, VERTICES) and faces.tolist() == FACES
    assert [b[0] for b in bones] == ["torso", "leg", "tail"]
    assert np.allclose(bones[2][1], [-1, 0, 1]) and bones[1][2] == {0: 0.5, 1: 1.0}


def test_the_skeleton_follows_the_body_tree_over_unskinned_bodies(tool):
    character = tool.skinned_character(XML, skin(BONES, VERTICES, FACES))
    sk = character.skeleton
    assert sk.names == ("torso", "leg", "tail")
    assert list(sk.parents) == [-1, 0, 0]  # the leg's helper body is not a bone: skipped
    assert np.allclose(sk.joints, [[0, 0, 1], [0, 0, 0], [-1, 0, 1]])  # the bind positions
    assert np.allclose(character.weights[0], [0.5, 0.5, 0])
    assert np.allclose(character.weights[2], [1, 0, 0])  # claimed by no bone: the root
    # the weightless tail tip goes as the artist's game rigs go (panda3d_rigs.deforming)
    assert tool.deforming(character).skeleton.names == ("torso", "leg")


def test_a_broken_skin_or_model_is_refused_by_name(tool):
    data = skin(BONES, VERTICES, FACES)
    with pytest.raises(ValueError, match="inside its data"):
        tool.read_skin(data[:-3])
    with pytest.raises(ValueError, match="bytes left after the last bone"):
        tool.read_skin(data + b"\0\0\0\0")
    with pytest.raises(ValueError, match=r"bones \['paw'\] are not bodies"):
        tool.skinned_character(XML, skin([*BONES, ("paw", [0, 0, 0], {})], VERTICES, FACES))
    with pytest.raises(ValueError, match="no <worldbody>"):
        tool.skinned_character("<mujoco/>", data)
    two_roots = XML.replace(
        '<body name="tail" pos="-1 0 0"/>\n    </body>', '</body>\n    <body name="tail"/>'
    )
    with pytest.raises(ValueError, match="2 bones have no bone above them"):
        tool.skinned_character(two_roots, data)
