"""FBX for game engines, written by Blender's own exporter (``rig``/``skin``/``animate -o
out.fbx``, ``save_character(..., "x.fbx")``), and read back by Blender's FBX importer:
one bone per joint with its name, parent and position, the weights within 1e-4, the
animation present when there is one and posing the bones as the glTF file does. Without
``.venv-blender`` the writers say in one line how to make it; the Blender tests skip.
"""

from __future__ import annotations

import numpy as np
import pytest

from autoconnect_lite.cli import main
from autoconnect_lite.io import blender as blender_module
from autoconnect_lite.io import load_character, save_character
from autoconnect_lite.io.blender import (
    BlenderUnavailable,
    blender_available,
    inspect_many_in_blender,
)
from autoconnect_lite.lbs import swing_animation
from autoconnect_lite.rigging.naming import HUMANOID_REQUIRED
from autoconnect_lite.zoo import make_character

#: Weights and positions Blender gives back (float32 in the file).
ATOL = 1e-4
#: The animated export: its frames and rate, and the scene frames compared. Blender's FBX
#: importer starts an action at frame 1 (its ``anim_offset``, 1 by default), the glTF
#: importer at 0: the glb's frame f is the FBX's f + 1.
N_FRAMES, FPS, GLB_FRAMES = 8, 12.0, [0, 6, 14]
SCENE_FRAMES = sorted({f + d for f in GLB_FRAMES for d in (0, 1)})


def _require_blender() -> None:
    reason = blender_available()
    if reason is not None:
        pytest.skip(f"FBX tests need .venv-blender: {reason}")


def _weights(report: dict, names: tuple[str, ...]) -> np.ndarray:
    (mesh,) = report["meshes"]
    weights = np.zeros((mesh["vertex_count"], len(names)))
    for group in mesh["vertex_groups"]:
        weights[group["indices"], names.index(group["name"])] = group["weights"]
    return weights


def _assert_same_rig(report: dict, character) -> None:
    sk = character.skeleton
    (armature,) = report["armatures"]
    bones = {b["name"]: b for b in armature["bones"]}
    assert sorted(bones) == sorted(sk.names)
    assert [bones[n]["parent"] for n in sk.names] == [
        sk.names[p] if p >= 0 else None for p in sk.parents
    ]
    heads = np.array([bones[n]["head"] for n in sk.names])
    np.testing.assert_allclose(heads, sk.joints, atol=ATOL * max(1.0, np.abs(sk.joints).max()))
    np.testing.assert_allclose(_weights(report, sk.names), character.weights, atol=ATOL)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A zoo biped saved as .fbx with an animation and root motion, and as .glb, and
    a rig and a skin run writing .fbx and .glb, all read back by one Blender process."""
    _require_blender()
    folder = tmp_path_factory.mktemp("fbx")
    character = make_character("biped", 3)
    animation = swing_animation(character.skeleton, n_frames=N_FRAMES, seed=0)
    root = character.skeleton.joints[character.skeleton.root] + np.outer(
        np.linspace(0, 0.3, N_FRAMES), [0, -1, 0]
    )
    files = {}
    for suffix in (".fbx", ".glb"):
        files[f"save{suffix}"] = save_character(
            character, folder / f"biped{suffix}", animation=animation, fps=FPS, root_positions=root
        )
    mesh = folder / "biped.obj"
    character.mesh.export(mesh)
    zoo = save_character(make_character("fish", 3), folder / "fish.glb")
    for suffix in (".fbx", ".glb"):
        out = folder / f"rigged{suffix}"
        assert main(["rig", str(mesh), "-o", str(out), "--candidates", "1", "--quiet"]) == 0
        files[f"rig{suffix}"] = out
        out = folder / f"skinned{suffix}"
        assert main(["skin", str(zoo), "-o", str(out), "--quiet"]) == 0
        files[f"skin{suffix}"] = out
    keys = list(files)
    reports = inspect_many_in_blender(
        [files[k] for k in keys], geometry=True, pose_frames=SCENE_FRAMES
    )
    return character, files, dict(zip(keys, reports, strict=True))


def test_saved_fbx_is_the_character(exported):
    character, _, reports = exported
    _assert_same_rig(reports["save.fbx"], character)
    (mesh,) = reports["save.fbx"]["meshes"]
    np.testing.assert_allclose(mesh["vertices"], character.vertices, atol=ATOL)


def test_saved_fbx_plays_the_animation_as_the_glb_does(exported):
    _, _, reports = exported
    fbx, glb = reports["save.fbx"], reports["save.glb"]
    (armature,) = fbx["armatures"]
    assert armature["action"] is not None
    poses_fbx = {p["frame"]: p for p in fbx["poses"]}
    poses_glb = {p["frame"]: p for p in glb["poses"]}
    assert armature["action"]["frame_range"] == [1.0, 1.0 + (N_FRAMES - 1) * 24 / FPS]
    for f in GLB_FRAMES:
        (heads_fbx,) = poses_fbx[f + 1]["bone_heads"].values()
        (heads_glb,) = poses_glb[f]["bone_heads"].values()
        for name, head in heads_glb.items():
            np.testing.assert_allclose(heads_fbx[name], head, atol=ATOL)
    # root motion: the hips travel 0.3 forward by the last key
    first, last = (next(iter(poses_fbx[f + 1]["bone_heads"].values())) for f in (0, 14))
    assert np.linalg.norm(np.subtract(last["hips"], first["hips"])) > 0.25


def test_rig_and_skin_write_fbx_with_the_glbs_rig(exported):
    _, files, reports = exported
    for what in ("rig", "skin"):
        character = load_character(files[f"{what}.glb"])
        _assert_same_rig(reports[f"{what}.fbx"], character)
        assert reports[f"{what}.fbx"]["armatures"][0]["action"] is None
    names = load_character(files["rig.glb"]).skeleton.names
    assert set(HUMANOID_REQUIRED) <= set(names)  # rig names the bones by default


def test_without_blender_fbx_says_how_to_make_it(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv(blender_module.BLENDER_PYTHON_VAR, raising=False)
    monkeypatch.setattr(blender_module, "BLENDER_ENV", tmp_path / ".venv-blender")
    character = make_character("fish", 0)
    with pytest.raises(BlenderUnavailable, match="make blender-env"):
        save_character(character, tmp_path / "fish.fbx")
    mesh = tmp_path / "fish.obj"
    character.mesh.export(mesh)
    assert main(["rig", str(mesh), "-o", str(tmp_path / "fish.fbx")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "make blender-env" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fish.obj"]
