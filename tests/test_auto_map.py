"""Humanoid name maps for any studio: shipped Mixamo / VRM / Second Life maps and the automatic
mapping of :mod:`wasou_ik.auto_map`, against known answers.

Known answers: the shipped ``cmu`` map on CMU 131_01 (copies renamed by the project's own BVH
writer keep the topology and every position, so each rig joint must land where the ``cmu`` map
puts it), and the shipped ``iclone`` map on a real iClone skeleton (100 joints with twist, share,
facial and finger bones, whose rest pose is not a T-pose).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wasou_ik.auto_map import PLACED, Skeleton, infer_map
from wasou_ik.errors import RigMismatchError
from wasou_ik.io import load_take, read_points
from wasou_ik.io.bvh import BvhMotion, read_bvh, write_bvh_motion
from wasou_ik.name_map import load_name_map, strip_namespace
from wasou_ik.sides import name_side

WALK = "cmu_131/131_01.bvh"
CHECKED = ("head", "left_wrist", "right_wrist", "left_elbow", "right_elbow", "left_ankle", "right_ankle",
           "left_knee", "right_knee")


def _side(prefix_l: str, prefix_r: str, names: dict[str, str]) -> dict[str, str]:
    out = {}
    for cmu, new in names.items():
        out["Left" + cmu if cmu[0].isupper() else "l" + cmu] = new.format(s=prefix_l)
        out["Right" + cmu if cmu[0].isupper() else "r" + cmu] = new.format(s=prefix_r)
    return out


def _cmu_renaming(centre: dict[str, str], side_l: str, side_r: str, limbs: dict[str, str]) -> dict[str, str]:
    table = dict(centre)
    table.update(_side(side_l, side_r, limbs))
    table["LHipJoint"], table["RHipJoint"] = table.pop("LeftHipJoint"), table.pop("RightHipJoint")
    table["LFingers"], table["RFingers"] = table.pop("LeftFingers"), table.pop("RightFingers")
    table["LThumb"], table["RThumb"] = table.pop("LeftThumb"), table.pop("RightThumb")
    return table


_LIMBS = ("HipJoint", "Hip", "Knee", "Ankle", "Toe", "Collar", "Shoulder", "Elbow", "Wrist", "hand", "Fingers", "Thumb")

MIXAMO = _cmu_renaming(
    {"Hips": "mixamorig:Hips", "lowerback": "mixamorig:Spine", "Chest": "mixamorig:Spine1", "Chest2": "mixamorig:Spine2",
     "lowerneck": "mixamorig:LowerNeck", "Neck": "mixamorig:Neck", "Head": "mixamorig:Head"}, "Left", "Right",
    dict(zip(_LIMBS, ("mixamorig:{s}HipJoint", "mixamorig:{s}UpLeg", "mixamorig:{s}Leg", "mixamorig:{s}Foot",
                      "mixamorig:{s}ToeBase", "mixamorig:{s}Shoulder", "mixamorig:{s}Arm", "mixamorig:{s}ForeArm",
                      "mixamorig:{s}Hand", "mixamorig:{s}HandRoot", "mixamorig:{s}HandMiddle1",
                      "mixamorig:{s}HandThumb1"))))
VRM = _cmu_renaming(
    {"Hips": "J_Bip_C_Hips", "lowerback": "J_Bip_C_Spine", "Chest": "J_Bip_C_Chest", "Chest2": "J_Bip_C_UpperChest",
     "lowerneck": "J_Bip_C_LowerNeck", "Neck": "J_Bip_C_Neck", "Head": "J_Bip_C_Head"}, "L", "R",
    dict(zip(_LIMBS, ("J_Bip_{s}_HipJoint", "J_Bip_{s}_UpperLeg", "J_Bip_{s}_LowerLeg", "J_Bip_{s}_Foot",
                      "J_Bip_{s}_ToeBase", "J_Bip_{s}_Shoulder", "J_Bip_{s}_UpperArm", "J_Bip_{s}_LowerArm",
                      "J_Bip_{s}_Hand", "J_Bip_{s}_HandRoot", "J_Bip_{s}_Middle1", "J_Bip_{s}_Thumb1"))))
# Second Life / DAZ names as in the Poser-friendly CMU conversions (DAZ's lToe; CMU's third spine
# joint has no SL name and gets one of its own)
SECOND_LIFE = _cmu_renaming(
    {"Hips": "hip", "lowerback": "abdomen", "Chest": "abdomen2", "Chest2": "chest", "lowerneck": "neckBase",
     "Neck": "neck", "Head": "head"}, "l", "r",
    dict(zip(_LIMBS, ("{s}Buttock", "{s}Thigh", "{s}Shin", "{s}Foot", "{s}Toe", "{s}Collar", "{s}Shldr", "{s}ForeArm",
                      "{s}Hand", "{s}Palm", "{s}Mid1", "{s}Thumb1"))))
# Blender / Rigify-style names: no shipped map knows them, the sides are ".L" / ".R" suffixes
RIGIFY = _cmu_renaming(
    {"Hips": "pelvis", "lowerback": "spine", "Chest": "spine.001", "Chest2": "chest", "lowerneck": "neck.000",
     "Neck": "neck", "Head": "head"}, "L", "R",
    dict(zip(_LIMBS, ("hipjoint.{s}", "thigh.{s}", "shin.{s}", "foot.{s}", "toe.{s}", "shoulder.{s}", "upper_arm.{s}",
                      "forearm.{s}", "hand.{s}", "palm.{s}", "f_middle.{s}", "thumb.{s}"))))


@pytest.fixture(scope="module")
def walk(shared_data):
    return read_bvh(shared_data / WALK), load_take(shared_data / WALK).crop(0, 400)


def _copy(tmp_path, motion: BvhMotion, table: dict[str, str], name: str):
    renamed = replace(motion, values=motion.values[:400]).renamed(table)
    return write_bvh_motion(renamed, tmp_path / f"{name}.bvh")


def _assert_same_joints(take, ref, joints=CHECKED, tol=1.0):
    assert take.joints == ref.joints  # every paper25 joint
    assert np.isfinite(take.positions).all()
    for j in joints:
        err = np.linalg.norm(take.positions[:, take.joints.index(j)] - ref.positions[:, ref.joints.index(j)], axis=1)
        assert err.max() <= tol, (j, err.max())


@pytest.mark.parametrize("table,shipped", [(MIXAMO, "mixamo"), (VRM, "vrm")])
def test_renamed_copies_load_with_only_the_unit(walk, tmp_path, table, shipped):
    motion, ref = walk
    path = _copy(tmp_path, motion, table, shipped)
    take = load_take(path, unit="cmu")
    assert take.meta.map == shipped and not take.meta.map_guessed
    _assert_same_joints(take, ref, joints=take.joints, tol=1e-9)  # the same joints exactly
    # the automatic mapping on the same skeleton (the shipped map set aside) agrees within 1 mm
    guess = infer_map(read_points(path).skeleton)
    auto = load_take(path, name_map=guess.map, unit="cmu")
    _assert_same_joints(auto, ref)


def test_second_life_copy_loads_with_the_shipped_map(walk, tmp_path):
    motion, ref = walk
    take = load_take(_copy(tmp_path, motion, SECOND_LIFE, "sl"), unit="cmu")
    assert take.meta.map == "second-life"
    # every joint as the cmu map but the middle spine, halfway abdomen -> chest in this naming
    _assert_same_joints(take, ref, joints=[j for j in take.joints if j != "middle_spine"], tol=1e-9)
    mid = 0.5 * (ref.joint("lower_spine") + ref.joint("upper_spine"))
    np.testing.assert_allclose(take.joint("middle_spine"), mid, atol=1e-9)


def test_unknown_naming_is_guessed_and_says_so(walk, tmp_path, capsys):
    from wasou_ik.cli import main

    motion, ref = walk
    path = _copy(tmp_path, motion, RIGIFY, "rigify")
    take = load_take(path, unit="cmu")
    assert take.meta.map == "auto" and take.meta.map_guessed is True
    assert take.meta.map_reason.startswith("GUESSED: no shipped name map fits")
    assert "thigh.L: name tokens" in take.meta.map_note("left_leg")
    _assert_same_joints(take, ref)
    out = tmp_path / "guessed.toml"
    assert main(["inspect", str(path), "--unit", "cmu", "--write-map", str(out)]) == 0
    text = capsys.readouterr().out
    assert "GUESSED" in text and "thigh.L" in text
    written = out.read_text()
    assert written.startswith("# Name map GUESSED for") and 'left_knee = "shin.L"  # ' in written
    again = load_take(path, name_map=out, unit="cmu")  # the saved map reads back and gives the same take
    np.testing.assert_array_equal(again.positions, take.positions)
    assert again.meta.map == "auto" and not again.meta.map_guessed and again.map_warning() == ""
    assert "name map GUESSED" in take.map_warning() and take.crop(10, 20).resample(60).map_warning()


def test_guessed_map_is_a_warning_of_the_evaluation(walk, tmp_path, shared_data):
    from wasou_ik.evaluation import evaluate_pair
    from wasou_ik.rig import load_rig

    motion, _ = walk
    suit = load_take(_copy(tmp_path, motion, RIGIFY, "rigify"), unit="cmu").crop(0, 200)
    second = load_take(shared_data / "cmu_131/131_02.bvh").crop(200, 260)
    ev, _, _ = evaluate_pair(suit, second, load_rig())
    assert any("name map GUESSED" in w for w in ev.warnings) and "warnings" in ev.to_dict()


def test_sides_from_geometry_when_names_say_nothing(walk, tmp_path):
    motion, ref = walk
    plain = {n: f"bone{k:02d}" for k, n in enumerate(n for n, e in zip(motion.hierarchy.names,
                                                                     motion.hierarchy.end_site) if not e)}
    take = load_take(_copy(tmp_path, motion, plain, "plain"), unit="cmu")
    assert take.meta.map_note("left_leg").startswith(f"{plain['LeftHip']}: geometry")
    assert take.meta.map_note("left_arm").startswith(f"{plain['LeftShoulder']}: geometry")
    _assert_same_joints(take, ref)


def test_iclone_skeleton_matches_the_shipped_map(shared_data):
    """A real 100-joint iClone skeleton: the guess puts every joint where the shipped map does,
    except the toe tips (another toe) and the head top (extrapolated, the map shifts 180 mm)."""
    path = shared_data / "cmu_sword/002_08.bvh"
    guess = infer_map(read_points(path).skeleton)
    shipped = load_name_map("iclone")
    differ = {j for j in PLACED if guess.map.joints[j] != shipped.joints[j]}
    assert differ == {"left_toe_end", "right_toe_end", "head_top"}
    a = load_take(path, name_map=guess.map, unit="cm")
    b = load_take(path)
    _assert_same_joints(a, b, joints=[j for j in PLACED if j not in differ], tol=1e-9)
    err = {j: np.median(np.linalg.norm(a.positions[:, a.joints.index(j)] - b.positions[:, b.joints.index(j)], axis=1))
           for j in differ}
    assert err["left_toe_end"] < 40.0 and err["right_toe_end"] < 40.0  # big toe instead of the middle toe
    # the map shifts the head top 180 mm above the skull base; the guess adds one neck length (79 mm)
    assert 90.0 < err["head_top"] < 110.0
    assert guess.reasons["head_top"].startswith("GUESSED") and "CC_Base_L_Eye" in guess.reasons["head_top"]


def _without(motion: BvhMotion, joint: str) -> BvhMotion:
    """``motion`` with the subtree of ``joint`` removed (joints and channel columns)."""
    h = motion.hierarchy
    drop = {h.names.index(joint)}
    for j, p in enumerate(h.parents):
        if p in drop:
            drop.add(j)
    keep = [j for j in range(len(h.names)) if j not in drop]
    new_index = {j: k for k, j in enumerate(keep)}
    cols = np.concatenate([np.arange(h.channel_start[j], h.channel_start[j] + len(h.channels[j])) for j in keep])
    chans = [h.channels[j] for j in keep]
    starts = tuple(int(x) for x in np.cumsum([0] + [len(c) for c in chans[:-1]]))
    hier = replace(h, names=tuple(h.names[j] for j in keep),
                   parents=tuple(new_index.get(h.parents[j], -1) for j in keep), offsets=h.offsets[keep],
                   channels=tuple(chans), channel_start=starts, end_site=tuple(h.end_site[j] for j in keep))
    return replace(motion, hierarchy=hier, values=motion.values[:, cols])


def test_no_map_fits_says_which_chain_is_missing(walk, tmp_path):
    motion, _ = walk
    one_arm = _without(motion, "LeftCollar").renamed(RIGIFY)
    path = write_bvh_motion(replace(one_arm, values=one_arm.values[:50]), tmp_path / "one_arm.bvh")
    with pytest.raises(RigMismatchError, match=r"automatic mapping failed: found no chest: up the spine from "
                                               r"spine\.001, chest splits into 2 significant branch\(es\) \(neck, upper_arm\.R\)"):
        load_take(path, unit="cmu")
    no_foot = _without(_without(motion, "LeftToe"), "RightToe").renamed(RIGIFY)
    path = write_bvh_motion(replace(no_foot, values=no_foot.values[:50]), tmp_path / "no_foot.bvh")
    with pytest.raises(RigMismatchError, match=r"the right leg \(thigh\.R, shin\.R, foot\.R\) has no foot"):
        load_take(path, unit="cmu")


@pytest.mark.parametrize("name,side", [
    ("LeftArm", 1), ("RightUpLeg", -1), ("mixamorig:LeftHand", 1), ("J_Bip_L_Hand", 1), ("J_Bip_R_Foot", -1),
    ("thigh_l", 1), ("calf_r", -1), ("hand.L", 1), ("foot.R", -1), ("lShldr", 1), ("rThigh", -1),
    ("LHipJoint", 1), ("RThumb", -1), ("CC_Base_L_Clavicle", 1), ("lowerback", 0), ("Hips", 0), ("Head", 0),
    ("lhand", 0), ("J_Bip_C_Chest", 0), ("Spine1", 0), ("Lower", 0),
])
def test_name_side_tokens(name, side):
    assert name_side(name) == side


def test_namespace_is_stripped():
    assert strip_namespace(["mixamorig:Hips", "mixamorig:Head_End"]) == ("mixamorig:", ("Hips", "Head_End"))
    assert strip_namespace(["a:Hips", "b:Head"]) == ("", ("a:Hips", "b:Head"))
    assert strip_namespace(["Hips", "x:Head"]) == ("", ("Hips", "x:Head"))


def test_skeleton_without_branches_is_not_a_humanoid():
    sk = Skeleton(("a", "b", "c"), (-1, 0, 1), np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0]], float), source="line.bvh")
    with pytest.raises(RigMismatchError, match=r"line\.bvh: joints: .*found no pelvis"):
        infer_map(sk)


def test_biped_names_on_the_actors_own_export(shared_data, tmp_path):
    """The project's BVH export of a fitted actor (non-zero clavicles, hands without fingers, leaf
    joints with End Sites), renamed to 3ds Max Biped names: the guess is the rig, joint for joint."""
    from wasou_ik.actor import fit_suit, generate_urdf_for_take, load_actor
    from wasou_ik.actor.bvh_export import write_bvh
    from wasou_ik.rig import load_rig

    rig = load_rig()
    take = load_take(shared_data / WALK, rig=rig).crop(300, 340)
    actor = load_actor(text=generate_urdf_for_take(take, rig), rig=rig)
    own = write_bvh(tmp_path / "fit.bvh", actor, fit_suit(actor, take))
    biped = {"hip": "Bip01_Pelvis", "lower_spine": "Bip01_Spine", "middle_spine": "Bip01_Spine1",
             "upper_spine": "Bip01_Spine2", "neck": "Bip01_Neck", "head": "Bip01_Head", "head_top": "Bip01_HeadNub"}
    for side, s in (("left", "L"), ("right", "R")):
        biped.update({f"{side}_{j}": f"Bip01_{s}_{b}" for j, b in (
            ("pelvis", "Thigh"), ("knee", "Calf"), ("ankle", "Foot"), ("toe_base", "Toe0"), ("toe_end", "Toe0Nub"),
            ("clavicle", "Clavicle"), ("shoulder", "UpperArm"), ("elbow", "Forearm"), ("wrist", "Hand"))})
    path = write_bvh_motion(read_bvh(own).renamed(biped), tmp_path / "biped.bvh")
    guess = infer_map(read_points(path).skeleton)
    assert guess.map.joints == {j: biped[j] for j in PLACED}
    got = load_take(path)  # no options: the unit is stated, the map is guessed
    assert got.meta.map == "auto" and got.meta.unit == "m"
    np.testing.assert_allclose(got.positions, load_take(own).positions, atol=1e-9)
