"""Two real rigged characters from outside ``../shared``: Panda3D's sample pandas, as .glb.

    python tools/panda3d_rigs.py --dest DIR [--wheel panda3d-1.10.16-....whl]

The ``panda3d`` wheel on PyPI carries the engine's sample models, made with 3ds Max and Maya
and distributed under Panda3D's Modified BSD licence. Two of them are rigged characters:
``panda-model.egg`` (a walking panda bear on four legs, 1,339 vertices, a 3ds Max biped-style
rig) and ``panda.egg`` (a standing cartoon panda in a T pose, 5,252 vertices, a Maya rig of
IK chains). Without ``--wheel`` the script downloads the pinned wheel with pip (about 53 MB,
to a temporary folder), checks each model's sha256 and writes, in ``DIR``:

- ``Panda3D_panda_model.glb`` and ``Panda3D_panda.glb``: the mesh, the *deforming* skeleton
  (the joints that carry skin weights and their ancestors; helper joints with no weight and
  nothing weighted below them, such as IK effectors and foot dummies, are dropped, each one's
  children going to its nearest kept ancestor) and the artist's weights;
- ``all_joints/`` with every joint of the artist's hierarchy kept;
- ``LICENSE-panda3d.txt``, the wheel's licence.

Then ``autoconnect-lite evaluate-rig --real-rigs DIR/*.glb`` rigs their bare meshes and scores
them against the artists' skeletons. Nothing of them is copied into the repository.

The .egg reader handles what these two files use: vertex pools (positions), polygons (fanned
into triangles), nested ``<Joint>`` entries with ``<Transform>`` components (``<Matrix4>``,
``<Translate>``, ``<Scale>``, ``<RotX/Y/Z>``, ``<Rotate>``, composed in order with Panda3D's
row vectors) and ``<VertexRef>`` memberships; a ``Y-Up`` file is turned to z up as a glTF is
(DESIGN §1). Anything else in a transform is refused by name.
"""

from __future__ import annotations

import re
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import trimesh

from autoconnect_lite import Character, Skeleton
from autoconnect_lite.io import save_character

sys.path.insert(0, str(Path(__file__).resolve().parent))
import wheel_rigs  # the tools that read a wheel share it
from wheel_rigs import check_sha256, deforming

#: The wheel the models come from (any platform's wheel carries the same models).
WHEEL = "panda3d==1.10.16"

#: Member of the wheel, the name written, and the sha256 of the decompressed .egg text.
MODELS = (
    (
        "panda3d/models/panda-model.egg.pz",
        "Panda3D_panda_model",
        "7542b34923f1047c9715d1a62658329139cf48744c2cdc0b890aa0adebf9c9f5",
    ),
    (
        "panda3d/models/panda.egg.pz",
        "Panda3D_panda",
        "ad450bbc10bb40c0fa13ad0e7fb56fc3bb2290c76f9bb2fa0a263f01446ca289",
    ),
)

_TOKEN = re.compile(r'//[^\n]*|"(?:[^"\\]|\\.)*"|<[^>]+>|[{}]|[^\s{}<"]+')


def parse_egg(text: str) -> list[dict]:
    """The entries of an .egg file as nested dicts: ``tag``, ``name`` (or None), ``kids``
    (entries inside) and ``values`` (the bare words inside, in order)."""
    tokens = [t for t in _TOKEN.findall(text) if not t.startswith("//")]
    pos = 0

    def entry() -> dict:
        nonlocal pos
        if not tokens[pos].startswith("<"):
            raise ValueError(f"egg: expected an <Entry> at token {pos}, got {tokens[pos]!r}")
        tag = tokens[pos][1:-1]
        pos += 1
        name = None
        if tokens[pos] != "{":
            name = tokens[pos].strip('"')
            pos += 1
        if tokens[pos] != "{":
            raise ValueError(f"egg: <{tag}> {name or ''} is not followed by '{{'")
        pos += 1
        kids, values = [], []
        while True:
            if pos == len(tokens):
                raise ValueError(f"egg: the text ends inside <{tag}> {name or ''}")
            if tokens[pos] == "}":
                break
            if tokens[pos].startswith("<"):
                kids.append(entry())
            else:
                values.append(tokens[pos])
                pos += 1
        pos += 1
        return {"tag": tag, "name": name, "kids": kids, "values": values}

    out = []
    while pos < len(tokens):
        out.append(entry())
    return out


def _walk(entries, tag):
    for e in entries:
        if e["tag"] == tag:
            yield e
        yield from _walk(e["kids"], tag)


def _rotation(axis, degrees: float) -> np.ndarray:
    """4x4 row-vector matrix of a right-handed rotation about ``axis``."""
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    a = np.radians(degrees)
    c, s, t = np.cos(a), np.sin(a), 1 - np.cos(a)
    column = np.array(
        [
            [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = column.T  # row vectors: v' = v R^T
    return m


def _component(entry: dict) -> np.ndarray:
    """One transform component as a 4x4 row-vector matrix."""
    v = [float(x) for x in entry["values"]]
    m = np.eye(4)
    tag = entry["tag"]
    if tag == "Matrix4":
        return np.array(v).reshape(4, 4)
    if tag == "Translate":
        m[3, :3] = v
    elif tag == "Scale":
        m[[0, 1, 2], [0, 1, 2]] = v * 3 if len(v) == 1 else v
    elif tag in ("RotX", "RotY", "RotZ"):
        m = _rotation(np.eye(3)["XYZ".index(tag[-1])], v[0])
    elif tag == "Rotate":
        m = _rotation(v[1:], v[0])
    else:
        raise ValueError(f"egg: transform component <{tag}> is not read by this tool")
    return m


def _ref(entry: dict) -> str:
    return next(k for k in entry["kids"] if k["tag"] == "Ref")["values"][0]


def egg_character(text: str) -> Character:
    """The rigged character of an .egg text: mesh, every joint of its hierarchy, weights.

    Several top-level joints get a common root at the origin (named ``root``). A vertex
    no joint claims is bound to the root.
    """
    entries = parse_egg(text)
    index, vertices = {}, []
    for pool in _walk(entries, "VertexPool"):
        for v in pool["kids"]:
            if v["tag"] == "Vertex":
                index[(pool["name"], v["name"])] = len(vertices)
                vertices.append([float(x) for x in v["values"][:3]])
    faces = []
    for polygon in _walk(entries, "Polygon"):
        for ref in polygon["kids"]:
            if ref["tag"] == "VertexRef":
                ids = [index[(_ref(ref), i)] for i in ref["values"]]
                faces += [[ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1)]
    joints, parents, names, claims = [], [], [], []

    def visit(joint: dict, parent: int, parent_world: np.ndarray) -> None:
        local = np.eye(4)
        for t in joint["kids"]:
            if t["tag"] == "Transform":
                for component in t["kids"]:  # in order: M = C1 C2 ... (row vectors)
                    local = local @ _component(component)
        world = local @ parent_world
        me = len(joints)
        joints.append(world[3, :3])
        parents.append(parent)
        names.append(joint["name"])
        claim: dict[int, float] = {}
        for ref in joint["kids"]:
            if ref["tag"] == "VertexRef":
                scalars = [k for k in ref["kids"] if k["tag"] == "Scalar"]
                w = next((float(k["values"][0]) for k in scalars if k["name"] == "membership"), 1)
                for i in ref["values"]:
                    key = index[(_ref(ref), i)]
                    claim[key] = claim.get(key, 0.0) + w
        claims.append(claim)
        for child in joint["kids"]:
            if child["tag"] == "Joint":
                visit(child, me, world)

    character = next(
        g for g in _walk(entries, "Group") if any(k["tag"] == "Dart" for k in g["kids"])
    )
    tops = [e for e in character["kids"] if e["tag"] == "Joint"]
    tops += [j for g in _walk(character["kids"], "Group") for j in g["kids"] if j["tag"] == "Joint"]
    if not tops:
        raise ValueError("egg: the character (the <Dart> group) has no <Joint>")
    if len(tops) > 1:
        joints.append(np.zeros(3))
        parents.append(-1)
        names.append("root")
        claims.append({})
    for top in tops:
        visit(top, 0 if len(tops) > 1 else -1, np.eye(4))
    weights = np.zeros((len(vertices), len(joints)))
    for j, claim in enumerate(claims):
        for i, w in claim.items():
            weights[i, j] += w
    weights[weights.sum(1) == 0, parents.index(-1)] = 1.0
    weights /= weights.sum(1, keepdims=True)
    vertices_a, joints_a = np.array(vertices), np.array(joints)
    if re.search(r"<CoordinateSystem>\s*{\s*Y-Up", text):  # y up -> z up, as a glTF loads
        vertices_a, joints_a = (a[:, [0, 2, 1]] * [1, -1, 1] for a in (vertices_a, joints_a))
    mesh = trimesh.Trimesh(vertices_a, np.array(faces), process=False)
    return Character(mesh, Skeleton(joints_a, np.array(parents), names), weights)


def write_characters(wheel: Path, dest: Path) -> list[Path]:
    """Convert the two pandas of ``wheel`` into ``dest`` (see the module's docstring)."""
    written = []
    with zipfile.ZipFile(wheel) as z:
        for member, name, sha256 in MODELS:
            text = zlib.decompress(z.read(member))
            text = check_sha256(text, sha256, f"{member} in {wheel.name}").decode()
            full = egg_character(text)
            save_character(full, dest / "all_joints" / f"{name}.glb")
            kept = deforming(full)
            written.append(save_character(kept, dest / f"{name}.glb"))
            print(f"{name}: {full.skeleton.n_joints} joints, {kept.skeleton.n_joints} deforming")
        licence = next(n for n in z.namelist() if n.endswith(".dist-info/LICENSE.txt"))
        (dest / "LICENSE-panda3d.txt").write_bytes(z.read(licence))
    return written


def main(argv=None) -> int:
    return wheel_rigs.main(argv, __doc__.splitlines()[0], WHEEL, write_characters)


if __name__ == "__main__":
    sys.exit(main())
