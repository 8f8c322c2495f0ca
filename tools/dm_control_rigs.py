"""Two more real rigged characters from outside ``../shared``: dm_control's dog and rat, as .glb.

    python tools/dm_control_rigs.py --dest DIR [--wheel dm_control-1.0.54-py3-none-any.whl]

The ``dm_control`` wheel on PyPI (DeepMind's MuJoCo models, Apache License 2.0) carries two
skinned animals: ``dog_v2`` (a dog standing on four legs, 24,065 vertices) and the rodent
walker (a rat, 6,880 vertices). Each is a MuJoCo model (MJCF XML) whose bodies form the
skeleton, and a skin file (``.skn``) that binds a mesh to those bodies, as a game rig binds a
mesh to its bones. Their skeletons are anatomical: a joint per lumbar, cervical and tail
vertebra (61 and 65 joints, of which the dog's tail has 21 and the rat's 30). Without
``--wheel`` the script downloads the pinned wheel with pip (about 56 MB, to a temporary
folder), checks each file's sha256 and writes, in ``DIR``:

- ``dm_control_dog.glb`` and ``dm_control_rat.glb``: the skin's mesh, one joint per body the
  skin binds (at its bind position) with the body tree of the XML as the hierarchy, and the
  skin's weights; joints with no weight and nothing weighted below them are dropped, as in
  ``panda3d_rigs.py`` (``wheel_rigs.deforming``);
- ``LICENSE-dm_control.txt``, the wheel's licence.

Then ``autoconnect-lite evaluate-rig --real-rigs DIR/*.glb`` rigs their bare meshes and scores
them against these skeletons. Nothing of them is copied into the repository.

The ``.skn`` reader follows MuJoCo's binary skin format: four int32 counts (vertices, texture
coordinates, faces, bones), float32 vertex positions, float32 texture coordinates (skipped),
int32 faces, then per bone a 40-byte body name, float32 bind position (3) and quaternion (4),
an int32 vertex count, the int32 vertex ids and their float32 weights. MuJoCo is z up, as the
course is (DESIGN §1), and its lengths are metres.
"""

from __future__ import annotations

import struct
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import trimesh

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.io import save_character

sys.path.insert(0, str(Path(__file__).resolve().parent))
import wheel_rigs  # the tools that read a wheel share it
from wheel_rigs import check_sha256, deforming

#: The wheel the models come from.
WHEEL = "dm_control==1.0.54"

_ASSETS = "dm_control/locomotion/walkers/assets/"

#: The name written, then (member, sha256) of the model's XML and of its skin.
MODELS = (
    (
        "dm_control_dog",
        (
            _ASSETS + "dog_v2/dog.xml",
            "69981931c12f71295b7c8dee74364be0c2da703dfb936b9b6c9ba48e6ef0e315",
        ),
        (
            _ASSETS + "dog_v2/dog_skin.skn",
            "65956b2fa6ae29974bd417699bf1a24adc70c7f37c1811fd4c6a1afcb0bd43cc",
        ),
    ),
    (
        "dm_control_rat",
        (
            _ASSETS + "rodent.xml",
            "91e3e89292ef01b49f385512a1bda7684c78cb1e23b6f4dcec438d61fafff512",
        ),
        (
            _ASSETS + "rodent_walker_skin.skn",
            "aeba2035e0344a91d6061e20fb84838b3ba27f2b71c92db352cbd272f004dd3e",
        ),
    ),
)


def read_skin(data: bytes) -> tuple[np.ndarray, np.ndarray, list[tuple[str, np.ndarray, dict]]]:
    """A MuJoCo ``.skn`` file: (V, 3) vertices, (F, 3) faces and, per bone, its body's name,
    its (3,) bind position and its ``{vertex: weight}``."""
    if len(data) < 16:
        raise ValueError(f"skn: {len(data)} bytes, too short for the four counts")
    n_vert, n_tex, n_face, n_bone = struct.unpack("<4i", data[:16])
    offset = 16

    def take(dtype, count):
        nonlocal offset
        size = np.dtype(dtype).itemsize * count
        if offset + size > len(data):
            raise ValueError(f"skn: the file ends at byte {len(data)}, inside its data")
        out = np.frombuffer(data, dtype, count, offset)
        offset += size
        return out

    vertices = take("<f4", 3 * n_vert).reshape(-1, 3).astype(np.float64)
    take("<f4", 2 * n_tex)
    faces = take("<i4", 3 * n_face).reshape(-1, 3).astype(np.int64)
    bones = []
    for _ in range(n_bone):
        name = take("u1", 40).tobytes().split(b"\0")[0].decode()
        position = take("<f4", 3).astype(np.float64)
        take("<f4", 4)  # the bind quaternion: positions are all a skeleton needs
        (count,) = take("<i4", 1)
        ids, weights = take("<i4", int(count)), take("<f4", int(count))
        bones.append((name, position, dict(zip(ids.tolist(), weights.tolist(), strict=True))))
    if offset != len(data):
        raise ValueError(f"skn: {len(data) - offset} bytes left after the last bone")
    return vertices, faces, bones


def body_parents(xml_text: str) -> dict[str, str | None]:
    """Each named body of an MJCF model and the body it is nested in (None under worldbody)."""
    world = ET.fromstring(xml_text).find("worldbody")
    if world is None:
        raise ValueError("mjcf: the model has no <worldbody>")
    parents: dict[str, str | None] = {}

    def visit(element, parent):
        for body in element.findall("body"):
            name = body.get("name")
            parents[name] = parent
            visit(body, name if name is not None else parent)

    visit(world, None)
    return parents


def skinned_character(xml_text: str, skin: bytes) -> Character:
    """The character a skin makes of its model: one joint per bone at its bind position, each
    parented to the nearest enclosing body that is a bone too, and the skin's weights."""
    vertices, faces, bones = read_skin(skin)
    parents = body_parents(xml_text)
    names = [name for name, _, _ in bones]
    unknown = [n for n in names if n not in parents]
    if unknown:
        raise ValueError(f"skn: bones {unknown} are not bodies of the model")
    index = {n: j for j, n in enumerate(names)}

    def bone_parent(name):
        up = parents[name]
        while up is not None and up not in index:
            up = parents[up]
        return -1 if up is None else index[up]

    joint_parents = [bone_parent(n) for n in names]
    if joint_parents.count(-1) != 1:
        raise ValueError(f"skn: {joint_parents.count(-1)} bones have no bone above them, not 1")
    weights = np.zeros((len(vertices), len(bones)))
    for j, (_, _, claim) in enumerate(bones):
        for i, w in claim.items():
            weights[i, j] += w
    root = joint_parents.index(-1)
    weights[weights.sum(1) <= 0, root] = 1.0
    weights /= weights.sum(1, keepdims=True)
    skeleton = Skeleton(np.stack([p for _, p, _ in bones]), np.array(joint_parents), names)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return Character(mesh, skeleton, weights, family="quadruped")


def write_characters(wheel: Path, dest: Path) -> list[Path]:
    """Convert the dog and the rat of ``wheel`` into ``dest`` (see the module's docstring)."""
    written = []
    with zipfile.ZipFile(wheel) as z:
        for name, (xml_member, xml_sha), (skin_member, skin_sha) in MODELS:
            xml_text = check_sha256(z.read(xml_member), xml_sha, xml_member).decode()
            full = skinned_character(
                xml_text, check_sha256(z.read(skin_member), skin_sha, skin_member)
            )
            kept = deforming(full)
            written.append(save_character(kept, dest / f"{name}.glb"))
            print(f"{name}: {full.skeleton.n_joints} joints, {kept.skeleton.n_joints} deforming")
        licence = next(n for n in z.namelist() if n.endswith(".dist-info/licenses/LICENSE"))
        (dest / "LICENSE-dm_control.txt").write_bytes(z.read(licence))
    return written


def main(argv=None) -> int:
    return wheel_rigs.main(argv, __doc__.splitlines()[0], WHEEL, write_characters)


if __name__ == "__main__":
    sys.exit(main())
