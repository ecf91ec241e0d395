"""Mirror partners from joint names (wasou_ik.sides): one rule for every naming style."""

from __future__ import annotations

import pytest

from wasou_ik.sides import lateral_pairs, side_stem


@pytest.mark.parametrize("left,right,stem", [
    ("left_wrist", "right_wrist", "wrist"), ("LeftHand", "RightHand", "hand"), ("HandL", "HandR", "hand"),
    ("L_Hand", "R_Hand", "hand"), ("hand.l", "hand.r", "hand"), ("lHand", "rHand", "hand"),
    ("J_Bip_L_Hand", "J_Bip_R_Hand", "j_bip_hand"), ("mixamorig:LeftToe_End", "mixamorig:RightToe_End", "toe_end"),
    ("LHipJoint", "RHipJoint", "hip_joint"), ("left_toe_base", "right_toe_base", "toe_base"),
])
def test_styles_pair_by_stem(left, right, stem):
    assert side_stem(left) == side_stem(right) == stem
    assert lateral_pairs(["Hips", right, left, "Spine1"]) == ((left, right),)


def test_pairs_follow_the_left_order_and_skip_the_unsure():
    names = ["head", "FootR", "HandL", "FootL", "HandR", "lowerback", "LeftRightThing", "EyeL", "EyeR", "eye_r"]
    # EyeL has two right candidates (EyeR, eye_r): no pair rather than a guess; "both sides" is no side
    assert lateral_pairs(names) == (("HandL", "HandR"), ("FootL", "FootR"))
    assert lateral_pairs(names, among=["HandL", "FootL", "FootR"]) == (("FootL", "FootR"),)
