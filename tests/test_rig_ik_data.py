"""Rigs carry their IK data (posture weights, joint limits, feet, rest pose) in the rig TOML.

The decisive check: a rig TOML with its own joint names and its own copy of the IK tables, on a
copy of a shared pair whose joints carry those names, gives the same evaluation figures as
``paper25`` on the original pair. Before the data moved into the rig file, every such rig got
weight 1, ±2π limits, measured rest directions and no re-orientation.
"""

from __future__ import annotations

import dataclasses
import logging
import re
from importlib import resources

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.evaluation import evaluate_pair
from wasou_ik.ik.posture import PostureWeights
from wasou_ik.io import load_take
from wasou_ik.io.npz_format import write_npz
from wasou_ik.rig import load_rig, parse_rig

#: paper25 joint -> the studio rig's name (Mixamo-like; note the clavicle is "Shoulder" here and
#: paper25's shoulder is "Arm": a name-keyed table in code would silently mix them up). These names
#: happen to sort among siblings as paper25's do; :data:`REORDER` sorts differently.
RENAME = {
    "hip": "Hips", "right_pelvis": "RightUpLeg", "right_knee": "RightLeg", "right_ankle": "RightFoot",
    "right_toe_base": "RightToeBase", "right_toe_end": "RightToe_End", "left_pelvis": "LeftUpLeg",
    "left_knee": "LeftLeg", "left_ankle": "LeftFoot", "left_toe_base": "LeftToeBase",
    "left_toe_end": "LeftToe_End", "lower_spine": "LowerBack", "middle_spine": "Spine1", "upper_spine": "Spine2",
    "right_clavicle": "RightShoulder", "right_shoulder": "RightArm", "right_elbow": "RightForeArm",
    "right_wrist": "RightHand", "left_clavicle": "LeftShoulder", "left_shoulder": "LeftArm",
    "left_elbow": "LeftForeArm", "left_wrist": "LeftHand", "neck": "Neck", "head": "Head",
    "head_top": "HeadTop_End",
}


#: The studio names with the spine and the neck renamed so that Pinocchio's name order differs from
#: paper25's among siblings (hip: Abdomen < LeftUpLeg < RightUpLeg, paper25: left_pelvis <
#: lower_spine < right_pelvis; upper spine: LeftShoulder < RightShoulder < UpperNeck, paper25:
#: left_clavicle < neck < right_clavicle). Before the actor handed its joints to Pinocchio in rig
#: order, this rig solved a permuted problem, and the suit fit (a damped Gauss-Newton started from
#: the previous frame, restarted from a closed-form pose when it slid into a limit) chose other
#: branches of the unobservable twists on some frames: on cmu_slowwalk copy poses up to 73 mm apart,
#: the IK's joints up to 32 mm (0.04 mm median, 202 of 259 frames beyond 0.01 mm), occluded MPJPE
#: 12.624 vs 12.617 mm.
REORDER = {**RENAME, "lower_spine": "Abdomen", "neck": "UpperNeck"}

def _paper25_text() -> str:
    return (resources.files("wasou_ik") / "data" / "rigs" / "paper25.toml").read_text(encoding="utf-8")


def _renamed_rig_text(keep_ik: bool = True, rename: dict[str, str] = RENAME) -> str:
    """paper25.toml with every joint renamed (and, ``keep_ik=False``, without its IK tables)."""
    text = _paper25_text()
    if not keep_ik:
        text = text[:text.index("# IK data")] + text[text.index("[parents]"):text.index("# ------")]
    pattern = re.compile(r"\b(" + "|".join(sorted(rename, key=len, reverse=True)) + r")\b")
    text = pattern.sub(lambda m: rename[m.group(1)], text)
    return text.replace('name = "paper25"', 'name = "studio25"')


def _renamed_copy(take, path, rig_name, rename: dict[str, str] = RENAME):
    """The project's NPZ writer on ``take`` with the studio rig's joint names."""
    copy = dataclasses.replace(take, joints=tuple(rename[j] for j in take.joints), rig=rig_name)
    return write_npz(copy, path)


def test_paper25_tables_are_complete_and_the_shipped_values():
    rig = load_rig("paper25")
    assert rig.ik_defaults() == () and rig.ik_defaults_warning() is None
    assert rig.feet == ("left_ankle", "right_ankle")
    w = PostureWeights.for_rig(rig)
    assert w.root_rotation == 50.0
    assert [w.angle_weight(j) for j in ("lower_spine", "right_clavicle", "neck", "head", "right_knee",
                                        "left_elbow", "right_toe_base")] == [20.0, 50.0, 20.0, 5.0, 0.5, 1.0, 1.0]
    lo, hi = rig.joint_limit("right_knee", "y")
    assert (np.degrees(lo), np.degrees(hi)) == pytest.approx((-10.0, 160.0), abs=1e-12)
    assert rig.joint_limit("left_elbow", "z") == pytest.approx((np.radians(-160.0), np.radians(10.0)), abs=1e-15)
    assert rig.joint_limit("neck", "x") == pytest.approx((-2 * np.pi, 2 * np.pi))
    np.testing.assert_allclose(rig.rest_direction("right_pelvis"), [0.0, -0.6, -0.8], atol=1e-15)
    assert rig.typical_length_mm("right_knee") == 430.0


def test_rig_without_ik_tables_names_joints_and_defaults(tmp_path):
    p = tmp_path / "bare.toml"
    p.write_text(_renamed_rig_text(keep_ik=False), encoding="utf-8")
    rig = load_rig(p)
    msg = rig.ik_defaults_warning()
    assert msg is not None and "\n" not in msg and str(p) in msg
    assert "posture weight 1/rad² for RightUpLeg, RightLeg, RightFoot, RightToeBase" in msg
    assert "root rotation weight 50/rad² for Hips" in msg
    assert "joint limits ±360° for the same joints" in msg
    assert "no re-orientation of the reference pose (no feet)" in msg
    assert PostureWeights.for_rig(rig).angle_weight("LowerBack") == 1.0


def test_partial_tables_name_only_the_missing_joints(tmp_path):
    text = _renamed_rig_text().replace("Neck = 20.0\n", "").replace("Hips = 50.0\n", "")
    p = tmp_path / "partial.toml"
    p.write_text(text, encoding="utf-8")
    parts = load_rig(p).ik_defaults()
    assert parts == ("posture weight 1/rad² for Neck", "root rotation weight 50/rad² for Hips")


@pytest.mark.parametrize("edit, field, problem", [
    (('feet = ["LeftFoot", "RightFoot"]', 'feet = ["LeftFoot", "LeftLeg"]'), "feet", "visible joint"),
    (("LowerBack = 20.0", "LowerBack = -1.0"), "posture.LowerBack", "finite number >= 0"),
    (("Neck = 20.0", "HeadTop_End = 2.0"), "posture.HeadTop_End", "leaf joint"),
    (("y = [-10, 160]", "y = [160, -10]"), "limits.RightLeg.y", "lower <= upper"),
    (("y = [-10, 160]", "w = [-10, 160]"), "limits.RightLeg.w", "axis must be x, y or z"),
    (("[limits]\n", "[limits]\nRightHand = { x = [0, 1] }\n"), "limits.RightHand", "not a rotating joint"),
    (("direction = [0.0, 0.0, -1.0], length_mm = 430.0", "direction = [0.0, 0.0, 0.0], length_mm = 430.0"),
     "rest.RightLeg.direction", "non-zero"),
])
def test_bad_ik_tables_name_the_field(tmp_path, edit, field, problem):
    text = _renamed_rig_text()
    assert edit[0] in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(edit[0], edit[1], 1), encoding="utf-8")
    with pytest.raises(InputError) as e:
        load_rig(p)
    assert e.value.field == field and problem in e.value.problem and str(p) in str(e.value)


def test_renamed_rig_reaches_paper25_figures_on_a_renamed_pair(shared_data, tmp_path, caplog):
    """cmu_slowwalk 007_04 -> 007_05 (258 frames): the studio rig's figures equal paper25's (to
    1e-6 mm). Without the tables the same rig is worse: the failure this fixes (with the pose
    model fused into the IK, by less)."""
    rig_path = tmp_path / "studio25.toml"
    rig_path.write_text(_renamed_rig_text(), encoding="utf-8")
    studio = load_rig(rig_path)
    assert studio.ik_defaults_warning() is None
    paper = load_rig("paper25")
    suit = load_take(shared_data / "cmu_slowwalk" / "007_04.bvh", rig=paper)
    second = load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=paper)
    s_copy = load_take(_renamed_copy(suit, tmp_path / "suit.npz", "studio25"), rig=rig_path)
    k_copy = load_take(_renamed_copy(second, tmp_path / "second.npz", "studio25"), rig=rig_path)
    assert s_copy.joints == studio.joints

    ev_paper, _, _ = evaluate_pair(suit, second, paper)
    ev_studio, _, _ = evaluate_pair(s_copy, k_copy, studio)
    a, b = ev_paper.ik, ev_studio.ik
    assert b.frames == a.frames and ev_studio.status_counts == ev_paper.status_counts
    assert b.occluded_mpjpe_mm == pytest.approx(a.occluded_mpjpe_mm, abs=1e-6)
    for j, v in a.per_joint_mm.items():
        assert b.per_joint_mm[RENAME[j]] == pytest.approx(v, abs=1e-6), j
    assert b.within_d_fraction == a.within_d_fraction == 1.0
    assert ev_studio.baselines["copy"].occluded_mpjpe_mm == pytest.approx(
        ev_paper.baselines["copy"].occluded_mpjpe_mm, abs=1e-6)
    assert ev_studio.warnings == () and ev_paper.warnings == ()

    bare_path = tmp_path / "bare.toml"
    bare_path.write_text(_renamed_rig_text(keep_ik=False), encoding="utf-8")
    bare = load_rig(bare_path)
    s_bare = dataclasses.replace(s_copy, rig=bare.name)
    k_bare = dataclasses.replace(k_copy, rig=bare.name)
    with caplog.at_level(logging.WARNING, logger="wasou_ik"):
        ev_bare, _, _ = evaluate_pair(s_bare, k_bare, bare)
    lines = [r.getMessage() for r in caplog.records if "lacks IK data" in r.getMessage()]
    assert len(lines) == 1 and ev_bare.warnings == (lines[0],)
    # with the pose model of issue 10 in the IK the tables matter less (12.83 vs 13.37 mm here; the
    # matched pose alone: more than 1 mm apart), but the bare rig is still worse
    assert ev_bare.ik.occluded_mpjpe_mm > a.occluded_mpjpe_mm + 0.1


def test_actor_q_layout_follows_the_rig_not_the_names(tmp_path):
    """The URDF writer's actor of a rig renamed so that its names sort otherwise among siblings has
    paper25's q layout joint for joint (same limits at the same index), in the rig's order."""
    from wasou_ik.actor.generate import default_actor_urdf
    from wasou_ik.actor.model import load_actor
    from wasou_ik.ik.layout import q_layout

    rig_path = tmp_path / "studio25.toml"
    rig_path.write_text(_renamed_rig_text(rename=REORDER), encoding="utf-8")
    studio, paper = load_rig(rig_path), load_rig("paper25")
    a_paper = load_actor(None, paper, text=default_actor_urdf(paper))
    a_studio = load_actor(None, studio, text=default_actor_urdf(studio))
    lp, ls = q_layout(a_paper.model), q_layout(a_studio.model)
    assert [t.joint for t in lp.triplets] == list(paper.rotating)
    assert [REORDER[t.joint] for t in lp.triplets] == [t.joint for t in ls.triplets]
    assert [t.q_index for t in lp.triplets] == [t.q_index for t in ls.triplets]
    np.testing.assert_array_equal(lp.lower, ls.lower)
    np.testing.assert_array_equal(lp.upper, ls.upper)
    assert a_studio.q_index("RightLeg_ry") == a_paper.q_index("right_knee_ry")
    lo = np.degrees(a_studio.lower[a_studio.q_index("RightLeg_ry")])
    assert lo == pytest.approx(-10.0)  # the knee's limit, at the knee
    # names are restored after the build (the rig-order prefixes never leak)
    assert all("." not in n for n in a_studio.model.names)
    assert all("." not in f.name for f in a_studio.model.frames)
    q = a_paper.neutral()
    q[7:] = np.linspace(-0.3, 0.4, len(q) - 7)
    np.testing.assert_allclose(a_studio.positions_mm(q), a_paper.positions_mm(q), atol=1e-9)


def test_renamed_rig_with_another_name_order_reconstructs_as_paper25(shared_data, tmp_path):
    """cmu_slowwalk 007_04 -> 007_05 with :data:`REORDER`'s names: every reconstructed joint of
    every frame within 0.01 mm of paper25's (was up to 32 mm apart, see :data:`REORDER`)."""
    rig_path = tmp_path / "reorder25.toml"
    rig_path.write_text(_renamed_rig_text(rename=REORDER), encoding="utf-8")
    studio, paper = load_rig(rig_path), load_rig("paper25")
    suit = load_take(shared_data / "cmu_slowwalk" / "007_04.bvh", rig=paper)
    second = load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=paper)
    s_copy = load_take(_renamed_copy(suit, tmp_path / "suit.npz", "studio25", REORDER), rig=rig_path)
    k_copy = load_take(_renamed_copy(second, tmp_path / "second.npz", "studio25", REORDER), rig=rig_path)
    ev_paper, rec_paper, _ = evaluate_pair(suit, second, paper)
    ev_studio, rec_studio, _ = evaluate_pair(s_copy, k_copy, studio)
    assert rec_studio.positions.shape == rec_paper.positions.shape
    gap = np.linalg.norm(rec_studio.positions - rec_paper.positions, axis=-1)
    assert np.isfinite(gap).all() and gap.max() <= 0.01
    assert ev_studio.ik.occluded_mpjpe_mm == pytest.approx(ev_paper.ik.occluded_mpjpe_mm, abs=1e-3)


#: paper25 joint -> a name that says its side only by a trailing ``L``/``R`` token (``ThighL``):
#: no ``left``/``Left`` anywhere, so before :mod:`wasou_ik.sides` owned the rule the IK's body
#: frame found no wrist/ankle pair and no heading pair (cmu_slowwalk: 14.33 mm occluded MPJPE
#: against paper25's 12.62).
SUFFIX = {
    "hip": "Hips", "lower_spine": "Spine", "middle_spine": "Chest", "upper_spine": "UpperChest",
    "neck": "Neck", "head": "Head", "head_top": "HeadTop",
    **{f"{side}_{j}": f"{n}{side[0].upper()}" for side in ("left", "right") for j, n in (
        ("pelvis", "Thigh"), ("knee", "Shin"), ("ankle", "Foot"), ("toe_base", "Toe"), ("toe_end", "ToeTip"),
        ("clavicle", "Clavicle"), ("shoulder", "UpperArm"), ("elbow", "ForeArm"), ("wrist", "Hand"))},
}
#: The same with the side as a ``l_``/``r_`` prefix (``l_thigh``).
PREFIX = {j: (f"{n[-1].lower()}_{n[:-1].lower()}" if j.startswith(("left_", "right_")) else n.lower())
          for j, n in SUFFIX.items()}


@pytest.fixture(scope="module")
def slowwalk_paper25(shared_data):
    paper = load_rig("paper25")
    suit = load_take(shared_data / "cmu_slowwalk" / "007_04.bvh", rig=paper)
    second = load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=paper)
    ev, rec, _ = evaluate_pair(suit, second, paper)
    return suit, second, ev, rec


#: The same with no side in the names at all (``Thigh1``/``Thigh2``): only a ``[sides]`` table can
#: tell the rig's left from its right (:data:`NUMBERED_SIDES`); without it the name rule pairs
#: nothing and the IK has no body frame for its pose model.
NUMBERED = {j: (n[:-1] + ("1" if n[-1] == "L" else "2") if j.startswith(("left_", "right_")) else n)
            for j, n in SUFFIX.items()}
NUMBERED_SIDES = "\n[sides]\n" + "".join(f'{NUMBERED[f"left_{j}"]} = "{NUMBERED[f"right_{j}"]}"\n' for j in (
    "pelvis", "knee", "ankle", "toe_base", "toe_end", "clavicle", "shoulder", "elbow", "wrist"))


@pytest.mark.parametrize("rename,sides", [(SUFFIX, ""), (PREFIX, ""), (NUMBERED, NUMBERED_SIDES)],
                         ids=["ThighL", "l_thigh", "Thigh1+[sides]"])
def test_rig_naming_its_sides_otherwise_reconstructs_as_paper25(slowwalk_paper25, tmp_path, rename, sides):
    """cmu_slowwalk 007_04 -> 007_05 on a rig whose joints say their side as ``ThighL`` or
    ``l_thigh``, or not at all (``Thigh1``) with a ``[sides]`` table: every reconstructed joint of
    every frame within 0.01 mm of paper25's (``ThighL`` was 14.33 vs 12.62 mm occluded MPJPE: no
    left/right pair for the body frame's heading)."""
    from wasou_ik.sides import lateral_pairs

    suit, second, ev_paper, rec_paper = slowwalk_paper25
    rig_path = tmp_path / "sides25.toml"
    rig_path.write_text(_renamed_rig_text(rename=rename) + sides, encoding="utf-8")
    studio = load_rig(rig_path)
    paper = load_rig("paper25")
    assert studio.lateral_pairs() == tuple((rename[a], rename[b]) for a, b in paper.lateral_pairs())
    assert paper.lateral_pairs() == lateral_pairs(paper.joints) and len(paper.lateral_pairs()) == 9
    assert bool(sides) == (lateral_pairs(studio.joints) == ())  # the names alone pair nothing here
    s_copy = load_take(_renamed_copy(suit, tmp_path / "suit.npz", "studio25", rename), rig=rig_path)
    k_copy = load_take(_renamed_copy(second, tmp_path / "second.npz", "studio25", rename), rig=rig_path)
    ev_studio, rec_studio, _ = evaluate_pair(s_copy, k_copy, studio)
    assert rec_studio.positions.shape == rec_paper.positions.shape
    gap = np.linalg.norm(rec_studio.positions - rec_paper.positions, axis=-1)
    assert np.isfinite(gap).all() and gap.max() <= 0.01
    assert ev_studio.ik.occluded_mpjpe_mm == pytest.approx(ev_paper.ik.occluded_mpjpe_mm, abs=1e-3)
    assert ev_studio.warnings == ev_paper.warnings == ()


def test_pose_model_learns_the_act_not_the_suit_takes_t_pose(shared_data):
    """cmu_slowwalk 007_04 read without its T-pose crop: the one T-pose frame the reader marks
    (``meta.tpose_frames`` (0,)) is left out of the pose model's training, so its prior is the
    cropped take's to the bit. Before, that frame's held-out error (250-740 mm, against a median
    of 15) moved the cross-validation from the lag set (0.1 s) to none and raised the mean σ
    from 16.2 to 24.5 mm."""
    from wasou_ik.evaluation.evaluate import prepare_pair
    from wasou_ik.io.plausibility import drop_leading_tpose

    paper = load_rig("paper25")
    suit = load_take(shared_data / "cmu_slowwalk" / "007_04.bvh", rig=paper)
    second = drop_leading_tpose(load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=paper))
    assert suit.meta.tpose_frames == (suit.first_frame,)
    raw = prepare_pair(suit, second, paper).ik.prior
    cropped = prepare_pair(drop_leading_tpose(suit), second, paper).ik.prior
    assert raw.model.features.lags_s == cropped.model.features.lags_s == (0.1,)
    assert raw.model.ridge == cropped.model.ridge == 0.1
    np.testing.assert_array_equal(raw.model.sigma_mm, cropped.model.sigma_mm)
    assert float(np.mean(raw.model.sigma_mm)) == pytest.approx(16.2, abs=0.05)
    np.testing.assert_array_equal(raw.mean_mm, cropped.mean_mm)
