"""Body roles from the rig, not from paper25's names (wasou_ik.roles), and the rig's [sides] table.

Known answers: a renamed copy of paper25 whose ``[parents]`` table is also reordered (arms before
legs, children in reverse) finds the same limbs under the new names, and on the shared take
``cmu_131/131_01`` gives the same femur, bone-range verdicts, T-pose verdict and report body axes
as paper25. A rig whose names say the wrong side (a studio naming them from the camera's view) is
put right by its ``[sides]`` table: without it every left/right answer flips.
"""

from __future__ import annotations

import dataclasses
import logging
import tomllib

import numpy as np
import pytest
from test_io_plausibility import _tpose_take
from test_rig_ik_data import REORDER, _paper25_text, _renamed_copy, _renamed_rig_text

from wasou_ik.errors import InputError, UnitError
from wasou_ik.io import load_take
from wasou_ik.io.plausibility import BONE_RANGES_MM, check_bones, check_unit, femur_median_mm, is_tpose
from wasou_ik.report import _body_axes
from wasou_ik.rig import Rig, load_rig, parse_rig
from wasou_ik.roles import FEMUR, FOREARM, TIBIA, UPPER_ARM, Limb, body_roles, find_roles

PAPER = load_rig("paper25")
#: paper25's names swapped left <-> right (what a camera-view naming gives).
MIRROR = {j: (j.replace("left_", "right_") if j.startswith("left_") else j.replace("right_", "left_"))
          for j in PAPER.joints}


def _reordered(rename: dict[str, str], extra: str = "") -> Rig:
    """paper25 renamed by ``rename``, its [parents] table written arms first, children reversed
    (a depth-first walk, so parents still precede children); ``extra`` TOML appended."""
    data = tomllib.loads(_renamed_rig_text(rename=rename) + extra)
    parents = data["parents"]
    kids: dict[str, list[str]] = {}
    for j, p in parents.items():
        kids.setdefault(p, []).append(j)
    order: list[str] = []
    stack = [kids[""][0]]
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(kids.get(j, []))  # popped last-first: the last child is walked first
    assert order != list(parents) and sorted(order) == sorted(parents)
    data["parents"] = {j: parents[j] for j in order}
    return parse_rig(data, "studio.toml")


STUDIO = _reordered(REORDER)


def test_renamed_reordered_rig_finds_paper25_limbs():
    assert STUDIO.joints.index("LeftArm") < STUDIO.joints.index("LeftUpLeg")  # really reordered
    paper = body_roles(PAPER)
    assert paper.legs == (Limb("left_pelvis", "left_knee", "left_ankle"),
                          Limb("right_pelvis", "right_knee", "right_ankle"))
    assert paper.arms == (Limb("left_shoulder", "left_elbow", "left_wrist"),
                          Limb("right_shoulder", "right_elbow", "right_wrist"))
    assert paper.missing == ()
    studio = body_roles(STUDIO)
    assert studio.legs == (Limb("LeftUpLeg", "LeftLeg", "LeftFoot"), Limb("RightUpLeg", "RightLeg", "RightFoot"))
    # the clavicle is "LeftShoulder" here: the arm's top is found from the wrist up, not by name
    assert studio.arms == (Limb("LeftArm", "LeftForeArm", "LeftHand"), Limb("RightArm", "RightForeArm", "RightHand"))
    assert studio.bone_roles() == {REORDER[j]: r for j, r in paper.bone_roles().items()}
    side = {"pelvis": "pelvis", "knee": FEMUR, "ankle": TIBIA, "toe_base": "foot", "toe_end": "toe",
            "clavicle": "clavicle", "shoulder": "clavicle", "elbow": UPPER_ARM, "wrist": FOREARM}
    assert paper.bone_roles() == {**{f"{s}_{j}": r for s in ("left", "right") for j, r in side.items()},
                                  "lower_spine": "spine", "middle_spine": "spine", "upper_spine": "spine",
                                  "neck": "neck", "head": "head", "head_top": "crown"}
    assert studio.across() == (("LeftArm", "RightArm"), ("LeftUpLeg", "RightUpLeg"))


@pytest.fixture(scope="module")
def walk_pair(shared_data, tmp_path_factory):
    """131_01 on paper25 and the same take written with the studio rig's names, read on it."""
    take = load_take(shared_data / "cmu_131" / "131_01.bvh", rig=PAPER)
    path = _renamed_copy(take, tmp_path_factory.mktemp("roles") / "walk.npz", "studio25", REORDER)
    studio = load_take(path, rig=STUDIO)
    assert studio.joints == STUDIO.joints
    return take, studio


def test_plausibility_verdicts_and_bone_ranges_match_paper25(walk_pair):
    take, studio = walk_pair
    femur = femur_median_mm(take, PAPER)
    assert 397.0 <= femur <= 417.0  # CMU: |LeftKnee OFFSET| x cmu unit, both legs
    assert femur_median_mm(studio, STUDIO) == pytest.approx(femur, abs=1e-9)
    check_unit(studio, "mm", STUDIO)
    check_bones(studio, STUDIO)
    assert not is_tpose(take, 0, PAPER) and not is_tpose(studio, 0, STUDIO)  # 131_01 starts walking
    # the same bone refused on both rigs, with the forearm's range
    for t, rig, wrist, elbow in ((take, PAPER, "left_wrist", "left_elbow"),
                                 (studio, STUDIO, "LeftHand", "LeftForeArm")):
        pos = np.array(t.positions)
        e, w = t.index(elbow), t.index(wrist)
        pos[:, w] = pos[:, e] + 2.2 * (pos[:, w] - pos[:, e])  # a forearm of ~550 mm: beyond 120-400
        lo, hi = BONE_RANGES_MM[FOREARM]
        with pytest.raises(InputError, match=rf"bone {elbow}->{wrist}: median length .* outside the plausible "
                                             rf"{lo:.0f}-{hi:.0f} mm"):
            check_bones(dataclasses.replace(t, positions=pos), rig)
    # metres read as mm: the same verdict and suggestion, naming each rig's femurs
    for t, rig, names in ((take, PAPER, "left_pelvis->left_knee, right_pelvis->right_knee"),
                          (studio, STUDIO, "LeftUpLeg->LeftLeg, RightUpLeg->RightLeg")):
        with pytest.raises(UnitError, match=rf"femur \({names}\) median is 0\.4\d+ mm.* probably in m"):
            check_unit(dataclasses.replace(t, positions=t.positions / 1000.0), "mm", rig)


def test_tpose_found_on_the_renamed_rig():
    take = _tpose_take()
    cols = [take.index({v: k for k, v in REORDER.items()}[j]) for j in STUDIO.joints]
    studio = dataclasses.replace(take, joints=STUDIO.joints, positions=take.positions[:, cols], rig="studio25")
    assert is_tpose(take, 0, PAPER) and is_tpose(studio, 0, STUDIO)
    assert femur_median_mm(studio, STUDIO) == pytest.approx(420.0)


def test_report_body_axes_match_paper25(walk_pair):
    take, studio = walk_pair
    across_p, across_s = body_roles(PAPER).across(), body_roles(STUDIO).across()
    for row in (0, 100, take.n_frames - 1):
        lat_p, fwd_p = _body_axes(take.positions[row], take.joints, across_p)
        lat_s, fwd_s = _body_axes(studio.positions[row], studio.joints, across_s)
        np.testing.assert_allclose(lat_s, lat_p, atol=1e-12)
        np.testing.assert_allclose(fwd_s, fwd_p, atol=1e-12)
        x = take.positions[row]
        v = x[take.index("left_shoulder")] - x[take.index("right_shoulder")]
        v[2] = 0.0
        np.testing.assert_allclose(lat_p, v / np.linalg.norm(v), atol=1e-12)  # the shoulders, Z removed
        np.testing.assert_allclose(fwd_p, np.cross(lat_p, [0.0, 0.0, 1.0]), atol=1e-12)
    # shoulders missing: the hip sockets take over; neither: world X
    x = np.array(take.positions[0])
    x[[take.index("left_shoulder"), take.index("right_shoulder")]] = np.nan
    v = x[take.index("left_pelvis")] - x[take.index("right_pelvis")]
    v[2] = 0.0
    np.testing.assert_allclose(_body_axes(x, take.joints, across_p)[0], v / np.linalg.norm(v), atol=1e-12)
    np.testing.assert_allclose(_body_axes(x, take.joints, ())[0], [1.0, 0.0, 0.0])


MIRROR_SIDES = "\n[sides]\n" + "".join(f'{MIRROR[left]} = "{MIRROR[right]}"\n' for left, right in PAPER.lateral_pairs())


def test_sides_table_overrides_misleading_names(walk_pair):
    take, _ = walk_pair
    fixed = _reordered(MIRROR, MIRROR_SIDES)
    wrong = _reordered(MIRROR)
    assert len(fixed.sides) == 9 and fixed.sides[0] == ("right_pelvis", "left_pelvis")
    # the table: the joint named right_* is the left one; the name rule alone says the opposite
    assert set(fixed.lateral_pairs()) == {(MIRROR[a], MIRROR[b]) for a, b in PAPER.lateral_pairs()}
    assert set(wrong.lateral_pairs()) == {(b, a) for a, b in fixed.lateral_pairs()}
    assert [a for a, _ in fixed.lateral_pairs()] == [j for j in fixed.joints if j in dict(fixed.sides)]  # rig order
    assert fixed.side("right_knee") == 1 and wrong.side("right_knee") == -1
    assert body_roles(fixed).legs[0] == Limb("right_pelvis", "right_knee", "right_ankle")  # the true left leg
    mirrored = dataclasses.replace(take, joints=tuple(MIRROR[j] for j in take.joints))
    lat_p, _ = _body_axes(take.positions[50], take.joints, body_roles(PAPER).across())
    lat_f, _ = _body_axes(mirrored.positions[50], mirrored.joints, body_roles(fixed).across())
    lat_w, _ = _body_axes(mirrored.positions[50], mirrored.joints, body_roles(wrong).across())
    np.testing.assert_allclose(lat_f, lat_p, atol=1e-12)
    np.testing.assert_allclose(lat_w, -lat_p, atol=1e-12)  # without the table: the body faces backwards


@pytest.mark.parametrize("table,field,problem", [
    ('left_knee = "nose"', "sides.left_knee", "'nose' is not a joint of the rig"),
    ('elbow_x = "right_knee"', "sides.elbow_x", "'elbow_x' is not a joint of the rig"),
    ('left_knee = "left_knee"', "sides.left_knee", "a joint cannot be its own mirror partner"),
    ('left_knee = "right_knee"\nleft_ankle = "right_knee"', "sides.left_ankle",
     "'right_knee' is already in the pair left_knee = 'right_knee'; pairs must be disjoint"),
    ('left_knee = 3', "sides.left_knee", "must name the right partner as a string, got 3"),
])
def test_bad_sides_table_is_one_line_naming_file_and_field(tmp_path, table, field, problem):
    path = tmp_path / "bad.toml"
    path.write_text(_paper25_text().replace("[parents]", f"[sides]\n{table}\n\n[parents]"), encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_rig(path)
    assert str(err.value) == f"{path}: {field}: {problem}"
    assert "\n" not in str(err.value)


def test_rig_without_roles_says_so_once(caplog):
    """Only the head and wrists visible, no feet: legs cannot be told from arms; one warning line
    naming the rig, the checks that need the roles skipped (not guessed)."""
    rig = dataclasses.replace(PAPER, name="handsonly", visible=("head", "left_wrist", "right_wrist"), feet=None,
                              source="handsonly.toml")
    roles = find_roles(rig)
    assert roles.legs is None and roles.arms is None
    assert roles.missing[0].startswith("legs: 1 left/right pair(s) among the visible joints")
    with caplog.at_level(logging.WARNING, logger="wasou_ik.roles"):
        body_roles(rig)
        body_roles(rig)
    lines = [r.getMessage() for r in caplog.records if r.name == "wasou_ik.roles"]
    assert len(lines) == 1 and lines[0].startswith("rig handsonly (handsonly.toml): cannot find legs: ")
    take = _tpose_take()
    assert femur_median_mm(take, rig) is None and not is_tpose(take, 0, rig)
    check_unit(dataclasses.replace(take, positions=take.positions / 1000.0), "mm", rig)  # skipped, not guessed
    # feet that are no left/right pair: named
    odd = dataclasses.replace(PAPER, name="odd", feet=("left_ankle", "left_wrist"))
    assert find_roles(odd).missing[0] == "legs: the feet ['left_ankle', 'left_wrist'] are not a left/right pair"


def test_capsule_radii_match_paper25_on_the_renamed_rig():
    """The self-occlusion proxy's radii: paper25's anthropometric table (as it was keyed by
    paper25 names before the roles) on paper25, the same radii under the studio rig's names."""
    from wasou_ik.camera.self_occlusion import capsule_radii

    lengths = {c: 100.0 + 7.0 * k for k, (_p, c) in enumerate(PAPER.bones)}
    span = sum(lengths[f"{s}_{j}"] for s in ("left", "right") for j in ("clavicle", "shoulder"))
    head = lengths["neck"] + lengths["head"]
    table = {"pelvis": (0.9, "own"), "knee": (0.14, "own"), "ankle": (0.10, "own"), "toe_base": (0.25, "own"),
             "toe_end": (0.30, "own"), "clavicle": (0.15, "span"), "shoulder": (0.15, "span"), "elbow": (0.14, "own"),
             "wrist": (0.11, "own")}
    want = {f"{s}_{j}": (r, ref) for s in ("left", "right") for j, (r, ref) in table.items()}
    want.update({j: (0.30, "span") for j in ("lower_spine", "middle_spine", "upper_spine")})
    want.update(neck=(0.35, "own"), head=(0.25, "head"), head_top=(0.50, "head"))
    expect = {c: max(r * {"own": lengths[c], "span": span, "head": head}[ref], 5.0) for c, (r, ref) in want.items()}
    got = capsule_radii(PAPER, lengths)
    assert got == pytest.approx(expect, rel=1e-12)
    renamed = capsule_radii(STUDIO, {REORDER[c]: v for c, v in lengths.items()})
    assert renamed == pytest.approx({REORDER[c]: v for c, v in expect.items()}, rel=1e-12)
