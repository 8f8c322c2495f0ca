"""Humanoid and quadruped bone names found from a skeleton's shape (DESIGN §10).

The zoo names every joint it builds (``arm_l_1`` is the left upper arm), and the real
humanoids carry their artists' names (CesiumMan's ``leg_joint_L_2`` is the left knee, the
Knight's ``wrist.l`` its left hand); the map found from the tree and the joints' positions
must agree with them, whatever the order the joints come in.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from autoconnect_lite import Skeleton
from autoconnect_lite.io import load_character
from autoconnect_lite.paths import real_rigs_dir
from autoconnect_lite.rigging.naming import (
    HUMANOID_REQUIRED,
    QUADRUPED_REQUIRED,
    NamingError,
    find_bone_map,
    name_skeleton,
)
from autoconnect_lite.zoo import make_character

SIDES = {"l": "left", "r": "right"}


def zoo_biped_truth(names: tuple[str, ...]) -> dict[str, str]:
    """bone -> zoo joint name, from the names the zoo's biped builder gives."""
    spine = sorted((n for n in names if re.fullmatch(r"spine_\d+", n)), key=lambda n: int(n[6:]))
    truth = {"hips": "hips", "spine": spine[0], "head": "head", "neck": "neck_1"}
    if len(spine) >= 2:
        truth["upperChest" if len(spine) >= 3 else "chest"] = spine[-1]
    if len(spine) >= 3:
        truth["chest"] = spine[-2]
    for s, side in SIDES.items():
        truth.update(
            {
                f"{side}Shoulder": f"shoulder_{s}",
                f"{side}UpperArm": f"arm_{s}_1",
                f"{side}LowerArm": f"arm_{s}_2",
                f"{side}Hand": f"hand_{s}",
                f"{side}UpperLeg": f"leg_{s}_1",
                f"{side}LowerLeg": f"leg_{s}_2",
                f"{side}Foot": f"foot_{s}",
            }
        )
    return truth


def zoo_quadruped_truth(names: tuple[str, ...]) -> dict[str, str]:
    spine = sorted((n for n in names if re.fullmatch(r"spine_\d+", n)), key=lambda n: int(n[6:]))
    truth = {"hips": "hips", "chest": spine[-1], "spine": spine[0], "neck": "neck_1"}
    truth["head"] = "head"
    for s, side in SIDES.items():
        for where, end in (("f", "Front"), ("b", "Hind")):
            truth.update(
                {
                    f"{side}{end}UpperLeg": f"leg_{where}{s}_1",
                    f"{side}{end}LowerLeg": f"leg_{where}{s}_2",
                    f"{side}{end}Foot": f"leg_{where}{s}_3",
                    f"{side}{end}Toes": f"paw_{where}{s}",
                }
            )
    truth["tail"] = "tail_1"
    return truth


def shuffled(skeleton: Skeleton, seed: int) -> Skeleton:
    """The same skeleton with its joints in a random order (names travel with them)."""
    return skeleton.reordered(np.random.default_rng(seed).permutation(skeleton.n_joints))


def found_names(skeleton: Skeleton) -> dict[str, str]:
    """bone -> the skeleton's own name of the joint the map found for it."""
    bone_map = find_bone_map(skeleton, from_names=False)
    return {bone: skeleton.names[j] for bone, j in bone_map.bones.items()}


@pytest.mark.parametrize("seed", range(12))
def test_zoo_bipeds_get_the_humanoid_map_whatever_the_joint_order(seed):
    skeleton = shuffled(make_character("biped", seed).skeleton, seed)
    found = found_names(skeleton)
    truth = zoo_biped_truth(skeleton.names)
    assert set(HUMANOID_REQUIRED) <= set(found)
    for bone, name in truth.items():
        assert found.get(bone) == name, f"{bone}: found {found.get(bone)}, the zoo says {name}"
    # toes are the joint after the foot; nothing else gets a name
    assert {b for b in found if b not in truth} <= {"leftToes", "rightToes"}


def test_a_limb_whose_tip_is_misplaced_still_pairs_with_its_mirror():
    """Predicted skeletons place the tips worst: a tip pulled far back along its bone (one
    hand's last bone at a tenth of its length, one foot's at three times) leaves the pairs
    and the humanoid map, since limbs are compared up to their last joint."""
    truth = make_character("biped", 3).skeleton
    joints = truth.joints.copy()
    shape = find_bone_map(truth, from_names=False)
    assert shape.kind == "humanoid"
    for tip_of, scale in (("leftHand", 0.1), ("rightFoot", 3.0)):
        j = shape.bones[tip_of]
        for leaf in truth.subtree(j)[1:]:
            joints[leaf] = joints[j] + scale * (joints[leaf] - joints[j])
    moved = truth.with_joints(joints)
    assert find_bone_map(moved, from_names=False).kind == "humanoid"


@pytest.mark.parametrize("seed", [1, 2])
def test_dense_zoo_bipeds_name_the_fingers(seed):
    skeleton = shuffled(make_character("biped", seed, detail="dense").skeleton, seed)
    found = found_names(skeleton)
    for bone, name in zoo_biped_truth(skeleton.names).items():
        assert found.get(bone) == name
    for side, s in SIDES.items():
        assert found[f"{s}ThumbMetacarpal"] == f"thumb_{side}1_1"
        assert found[f"{s}ThumbProximal"] == f"thumb_{side}1_2"
        fingers = [found[f"{s}{f}Proximal"] for f in ("Index", "Middle", "Ring", "Little")]
        assert sorted(fingers) == [f"finger_{side}{k}_1" for k in (1, 2, 3, 4)]
        # index to little walk away from the thumb: neighbours are one finger apart
        numbers = [int(name[len(f"finger_{side}")]) for name in fingers]
        assert numbers in ([1, 2, 3, 4], [4, 3, 2, 1])
        assert found[f"{s}IndexIntermediate"] == fingers[0][:-1] + "2"


@pytest.mark.parametrize("family", ["quadruped", "dragon"])
@pytest.mark.parametrize("seed", range(6))
def test_zoo_quadrupeds_get_the_quadruped_map(family, seed):
    skeleton = shuffled(make_character(family, seed).skeleton, seed)
    bone_map = find_bone_map(skeleton, from_names=False)
    assert bone_map.kind == "quadruped"
    found = {bone: skeleton.names[j] for bone, j in bone_map.bones.items()}
    assert set(QUADRUPED_REQUIRED) <= set(found)
    for bone, name in zoo_quadruped_truth(skeleton.names).items():
        assert found.get(bone) == name, f"{bone}: found {found.get(bone)}, the zoo says {name}"


@pytest.mark.parametrize("family", ["fish", "snake", "spider", "octopus", "bird"])
def test_other_families_get_generic_names_and_a_note(family):
    skeleton = make_character(family, 0).skeleton
    naming = name_skeleton(skeleton)
    assert naming.bone_map is None
    assert naming.skeleton.names == tuple(f"joint_{i}" for i in range(skeleton.n_joints))
    assert "\n" not in naming.note and "generic joint names" in naming.note
    with pytest.raises(NamingError):
        find_bone_map(skeleton)


def test_generic_scheme_and_unknown_scheme():
    skeleton = make_character("biped", 0).skeleton
    naming = name_skeleton(skeleton, "generic")
    assert naming.bone_map is None and naming.note is None
    assert naming.skeleton.names[3] == "joint_3"
    assert naming.skeleton.allclose(skeleton)
    with pytest.raises(ValueError, match="humanoid, generic"):
        name_skeleton(skeleton, "mixamo")


def test_named_skeleton_keeps_the_tree_and_names_unmapped_joints_generically():
    skeleton = make_character("biped", 4).skeleton
    naming = name_skeleton(skeleton)
    assert naming.skeleton.allclose(skeleton)
    names = naming.skeleton.names
    assert names[skeleton.index("arm_l_1")] == "leftUpperArm"
    assert names[skeleton.index("head_end")] == f"joint_{skeleton.index('head_end')}"
    # a file that already carries the map's names is read by them
    again = find_bone_map(naming.skeleton)
    assert again.facing_from == "names"
    assert again.bones == naming.bone_map.bones


def test_a_lying_biped_is_not_named():
    skeleton = make_character("biped", 0).skeleton
    lying = skeleton.with_joints(skeleton.joints[:, [0, 2, 1]] * [1, -1, 1])  # z up -> y
    assert name_skeleton(lying).bone_map is None


#: The artists' names of the real humanoids' joints, per bone (left is the character's own).
REAL_HUMANOIDS = {
    "CesiumMan.glb": {
        "hips": "Skeleton_torso_joint_1",
        "spine": "Skeleton_torso_joint_2",
        "chest": "torso_joint_3",
        "neck": "Skeleton_neck_joint_1",
        "head": "Skeleton_neck_joint_2",
        "leftUpperLeg": "leg_joint_L_1",
        "leftLowerLeg": "leg_joint_L_2",
        "leftFoot": "leg_joint_L_3",
        "leftToes": "leg_joint_L_5",
        "rightUpperLeg": "leg_joint_R_1",
        "rightFoot": "leg_joint_R_3",
        "leftUpperArm": "Skeleton_arm_joint_L__4_",
        "leftLowerArm": "Skeleton_arm_joint_L__3_",
        "leftHand": "Skeleton_arm_joint_L__2_",
        "rightUpperArm": "Skeleton_arm_joint_R",
        "rightHand": "Skeleton_arm_joint_R__3_",
    },
    "RiggedFigure/RiggedFigure.gltf": {
        "hips": "torso_joint_1",
        "spine": "torso_joint_2",
        "chest": "torso_joint_3",
        "neck": "neck_joint_1",
        "head": "neck_joint_2",
        "leftUpperLeg": "leg_joint_L_1",
        "leftLowerLeg": "leg_joint_L_2",
        "rightFoot": "leg_joint_R_3",
        "leftUpperArm": "arm_joint_L_1",
        "leftLowerArm": "arm_joint_L_2",
        "leftHand": "arm_joint_L_3",
        "rightHand": "arm_joint_R_3",
    },
    "KayKit_Knight.glb": {
        "hips": "hips",
        "spine": "spine",
        "chest": "chest",
        "head": "head",
        "leftUpperLeg": "upperleg.l",
        "leftLowerLeg": "lowerleg.l",
        "leftFoot": "foot.l",
        "leftToes": "toes.l",
        "rightUpperLeg": "upperleg.r",
        "rightToes": "toes.r",
        "leftUpperArm": "upperarm.l",
        "leftLowerArm": "lowerarm.l",
        "leftHand": "wrist.l",
        "rightUpperArm": "upperarm.r",
        "rightHand": "wrist.r",
    },
}


def _real(name: str) -> Skeleton:
    folder = real_rigs_dir()
    if folder is None or not (folder / name).is_file():
        pytest.skip(f"{name} not found: run `autoconnect-lite fetch-real-rigs`")
    return load_character(folder / name).skeleton


@pytest.mark.parametrize("name", sorted(REAL_HUMANOIDS))
def test_real_humanoids_get_their_artists_bones(name):
    skeleton = shuffled(_real(name), 0)
    bone_map = find_bone_map(skeleton, from_names=False)
    assert bone_map.kind == "humanoid"
    found = {bone: skeleton.names[j] for bone, j in bone_map.bones.items()}
    for bone, artist in REAL_HUMANOIDS[name].items():
        assert found.get(bone) == artist, f"{bone}: found {found.get(bone)}, artist {artist}"


def test_the_fox_gets_the_quadruped_map():
    skeleton = _real("Fox.glb")
    found = {b: skeleton.names[j] for b, j in find_bone_map(skeleton).bones.items()}
    assert found["hips"] == "b_Hip_01" and found["chest"] == "b_Spine02_03"
    assert found["leftFrontUpperLeg"] == "b_LeftUpperArm_09"
    assert found["rightHindFoot"] == "b_RightFoot01_021"
    assert found["head"] == "b_Head_05" and found["tail"] == "b_Tail01_012"


def _zoo_part(name: str) -> str:
    """The body part of a zoo biped joint: ``leg_l``, ``arm_r``, ``head`` or ``trunk``."""
    for side in SIDES:
        if name in (f"foot_{side}", f"toe_{side}") or name.startswith(f"leg_{side}_"):
            return f"leg_{side}"
        if name.startswith((f"arm_{side}_", f"hand_{side}", f"shoulder_{side}")):
            return f"arm_{side}"
    return "head" if name.startswith(("neck_", "head")) else "trunk"


def test_rigged_zoo_bipeds_get_their_bones_on_the_right_limbs():
    """The skeletons ``rig``'s model writes for the first 8 test-split biped meshes, named
    from their shape: for each one named as a humanoid, each limb's named joints (upper,
    lower, hand or foot) lie nearest that limb of the zoo skeleton (the left arm for the
    left arm's names, of the four limbs), and the head nearest a head joint; a skeleton the
    naming refuses (a predicted arm much longer than the other, say) keeps generic names and
    says why, and most are named. The model's own joints are named here (``refine="none"``):
    where on the limb they sit is the model's accuracy, not the naming's."""
    from autoconnect_lite.rigging import rig_mesh

    limbs = {
        f"{side}_{limb}": [f"{side}{bone}" for bone in bones]
        for side in SIDES.values()
        for limb, bones in (
            ("arm", ("UpperArm", "LowerArm", "Hand")),
            ("leg", ("UpperLeg", "LowerLeg", "Foot")),
        )
    }
    named = 0
    for seed in range(1_000_000, 1_000_008):
        character = make_character("biped", seed)
        rigged = rig_mesh(character.mesh, candidates=2, seed=0, progress=False, refine="none")
        naming = name_skeleton(rigged.character.skeleton)
        if naming.bone_map is None:
            assert "no humanoid or quadruped map fits" in naming.note
            continue
        assert naming.bone_map.kind == "humanoid", f"biped {seed} named {naming.bone_map.kind}"
        named += 1
        truth = zoo_biped_truth(character.skeleton.names)
        zoo = character.skeleton
        parts = np.array([_zoo_part(n) for n in zoo.names])
        joints = rigged.character.skeleton.joints
        four = {_zoo_part(truth[b]) for names in limbs.values() for b in names}  # the zoo's limbs
        for names in limbs.values():
            predicted = joints[[naming.bone_map.bones[b] for b in names]]
            distance = {  # mean over the named joints of the distance to the limb's nearest joint
                part: np.linalg.norm(predicted[:, None] - zoo.joints[parts == part], axis=2)
                .min(axis=1)
                .mean()
                for part in four
            }
            want = _zoo_part(truth[names[0]])
            assert min(distance, key=distance.get) == want, f"biped {seed}, {names}: {distance}"
        head = joints[naming.bone_map.bones["head"]]
        nearest = zoo.names[int(np.argmin(np.linalg.norm(zoo.joints - head, axis=1)))]
        assert _zoo_part(nearest) == "head", f"biped {seed}, head: nearest zoo {nearest}"
    assert named >= 4, f"only {named} of 8 rigged bipeds got humanoid names"


def test_every_name_the_shape_gives_is_a_name_of_its_map():
    from autoconnect_lite.rigging.naming import MAP_BONES

    for family, seed, detail in (("biped", 1, "dense"), ("quadruped", 2, "base")):
        bone_map = find_bone_map(make_character(family, seed, detail=detail).skeleton)
        extra = {b for b in bone_map.bones if b not in MAP_BONES[bone_map.kind]}
        assert {b for b in extra if not re.fullmatch(r"tail\d+", b)} == set()


def test_a_rig_is_named_from_the_models_own_joints():
    # the refinement moves each joint by itself: an upper arm pulled towards its shoulder breaks
    # the mirror symmetry the naming looks for, though not the tree; so the rig's names are
    # read from the chosen candidate as the model wrote it and given to the refined joints
    from autoconnect_lite import Character, Similarity
    from autoconnect_lite.rigging import RigResult

    zoo = make_character("biped", 0)
    own = zoo.skeleton
    arm = name_skeleton(own).bone_map.bones["leftUpperArm"]
    joints = own.joints.copy()
    joints[arm] = joints[own.parents[arm]] + 0.2 * (joints[arm] - joints[own.parents[arm]])
    refined = own.with_joints(joints)
    assert name_skeleton(refined).bone_map is None  # named by itself it loses its map
    rigged = Character(zoo.mesh, refined, zoo.weights)
    result = RigResult(
        rigged, rigged, Similarity(np.zeros(3), 1.0), 0, [own], [[]], np.zeros(1), {}
    )
    naming = result.named()
    assert naming.bone_map is not None and naming.bone_map.kind == "humanoid"
    assert naming.skeleton.names == name_skeleton(own).skeleton.names
    np.testing.assert_array_equal(naming.skeleton.joints, refined.joints)
    # a rig that dropped its end joints after the refinement is named on the same tree
    dropped = Character(zoo.mesh, refined, zoo.weights).without_end_joints()
    result = RigResult(
        dropped, dropped, Similarity(np.zeros(3), 1.0), 0, [own], [[]], np.zeros(1), {}
    )
    naming = result.named()
    assert naming.skeleton.names == name_skeleton(own.without_end_joints()).skeleton.names
    assert result.named("generic").skeleton.names[0] == "joint_0"
