"""Unit plausibility and T-pose detection against constructed known answers."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wasou_ik.errors import UnitError
from wasou_ik.io import load_take, save_take
from wasou_ik.io.plausibility import check_unit, femur_median_mm, is_tpose, tpose_frames
from wasou_ik.rig import load_rig
from wasou_ik.take import Take
from wasou_ik.units import to_mm

RIG = load_rig()


def _tpose_take() -> Take:
    """A standing figure, Z up, arms straight out to the sides (a T-pose), 1.7 m tall."""
    p = {j: np.zeros(3) for j in RIG.joints}
    p.update(hip=[0, 0, 950], left_pelvis=[90, 0, 900], right_pelvis=[-90, 0, 900], left_knee=[90, 0, 480],
             right_knee=[-90, 0, 480], left_ankle=[90, 0, 80], right_ankle=[-90, 0, 80],
             left_toe_base=[90, 120, 20], right_toe_base=[-90, 120, 20], left_toe_end=[90, 180, 10],
             right_toe_end=[-90, 180, 10], lower_spine=[0, 0, 1050], middle_spine=[0, 0, 1200],
             upper_spine=[0, 0, 1350], neck=[0, 0, 1450], head=[0, 0, 1560], head_top=[0, 0, 1700],
             left_clavicle=[40, 0, 1400], right_clavicle=[-40, 0, 1400], left_shoulder=[180, 0, 1420],
             right_shoulder=[-180, 0, 1420], left_elbow=[470, 0, 1420], right_elbow=[-470, 0, 1420],
             left_wrist=[720, 0, 1425], right_wrist=[-720, 0, 1425])
    pos = np.array([[p[j] for j in RIG.joints]], dtype=float)
    return Take(RIG.joints, pos, 30.0, "tpose", rig=RIG.name)


def test_tpose_detected_and_arms_down_not():
    take = _tpose_take()
    assert is_tpose(take, 0) and tpose_frames(take) == [0]
    pos = np.array(take.positions)
    for side, sx in (("left", 1), ("right", -1)):  # arms hanging: elbows and wrists below the shoulders
        pos[0, RIG.index(f"{side}_elbow")] = [sx * 190, 0, 1130]
        pos[0, RIG.index(f"{side}_wrist")] = [sx * 195, 30, 880]
    assert not is_tpose(replace(take, positions=pos), 0)
    # one arm up, one out: not a T-pose either
    pos = np.array(take.positions)
    pos[0, RIG.index("left_elbow")] = [200, 0, 1710]
    pos[0, RIG.index("left_wrist")] = [210, 0, 1960]
    assert not is_tpose(replace(take, positions=pos), 0)


def test_tpose_detected_in_any_up_axis(tmp_path):
    take = _tpose_take()
    y_up = take.with_up_axis("y")
    assert is_tpose(y_up, 0)
    # recorded by load_take when a file starts with one (here a CSV written in Y-up numbers)
    moving = Take(take.joints, np.concatenate([take.positions, take.positions + [0, 0, -300]]), 30.0, "t", rig="paper25")
    path = save_take(moving, tmp_path / "t.csv")
    assert load_take(path, rig="paper25").meta.tpose_frames == (0,)


def test_femur_check_and_unit_suggestion():
    take = _tpose_take()
    assert femur_median_mm(take) == pytest.approx(420.0)
    check_unit(take, "mm")  # plausible: no error
    metres = replace(take, positions=take.positions / 1000.0)  # numbers in m declared as mm
    with pytest.raises(UnitError, match=r"femur \(left_pelvis->left_knee, right_pelvis->right_knee\) median is "
                                        r"0\.42 mm, outside the plausible 250-650 mm; "
                                        r"the file is probably in m \(pass unit=m\)"):
        check_unit(metres, "mm")
    inches = replace(take, positions=take.positions / 25.4 * 10.0)  # inches read as cm
    with pytest.raises(UnitError, match=r"probably in in"):
        check_unit(inches, "cm")
    tiny = replace(take, positions=take.positions * 1e-9)
    with pytest.raises(UnitError, match="no known unit makes it plausible"):
        check_unit(tiny, "mm")


def test_declared_metres_csv_loads_to_mm(tmp_path):
    take = _tpose_take()
    path = tmp_path / "m.csv"
    body = ["# fps: 30", "# unit: m", "frame," + ",".join(f"{j}_{a}" for j in take.joints for a in "xyz")]
    body.append("0," + ",".join(repr(float(v)) for v in (take.positions[0] / 1000.0).ravel()))
    path.write_text("\n".join(body) + "\n")
    back = load_take(path, rig="paper25")
    np.testing.assert_allclose(back.positions, to_mm(take.positions / 1000.0, "m"))
    assert back.meta.unit == "m"
