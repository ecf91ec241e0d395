"""Clicked-point files: parsing CSV/JSON and validation against a take's joints and frames."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wasou_ik.camera.points_file import ClickedPoints, load_points, save_points, validate_points
from wasou_ik.errors import InputError

JOINTS = ("head", "left_wrist", "right_wrist")
FRAMES = np.arange(100, 110)
POS = np.arange(10 * 3 * 3, dtype=float).reshape(10, 3, 3)


def write(tmp_path, name: str, text: str):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_csv_and_json_give_the_same_points(tmp_path):
    csv_path = write(tmp_path, "p.csv", "frame,joint,x,y\n100,head,10.5,20\n103,left_wrist,-3,4.25\n")
    json_path = write(tmp_path, "p.json", json.dumps({"points": [
        {"frame": 100, "joint": "head", "x": 10.5, "y": 20},
        {"frame": 103, "joint": "left_wrist", "x": -3, "y": 4.25}]}))
    a, b = load_points(csv_path), load_points(json_path)
    assert a.joints == b.joints == ("head", "left_wrist")
    np.testing.assert_array_equal(a.frames, [100, 103])
    np.testing.assert_array_equal(a.xy, b.xy)
    xyz = validate_points(a, JOINTS, FRAMES, POS)
    np.testing.assert_array_equal(xyz, [POS[0, 0], POS[3, 1]])


def test_round_trip_through_save(tmp_path):
    pts = ClickedPoints(np.array([101, 109]), ("head", "right_wrist"), np.array([[1.25, 2.5], [3.0, 4.0]]))
    back = load_points(save_points(pts, tmp_path / "out.csv"))
    assert back.joints == pts.joints
    np.testing.assert_array_equal(back.xy, pts.xy)


@pytest.mark.parametrize("name, text, field", [
    ("a.csv", "frame,joint,x\n1,head,2\n", "header"),
    ("a.csv", "frame,joint,x,y\n", "points"),
    ("a.csv", "frame,joint,x,y\n1.5,head,2,3\n", "line 2 frame"),
    ("a.csv", "frame,joint,x,y\n1,head,abc,3\n", "line 2 x"),
    ("a.csv", "frame,joint,x,y\n1,head,nan,3\n", "line 2 x"),
    ("a.csv", "frame,joint,x,y\n1,head,1,3\n1,head,2,3\n", "points"),
    ("a.json", "[{\"frame\": 1, \"joint\": \"head\", \"x\": 1}]", "point 0 y"),
    ("a.json", "{\"pts\": []}", "points"),
    ("a.json", "[1, 2", "json"),
])
def test_bad_point_files(tmp_path, name, text, field):
    p = write(tmp_path, name, text)
    with pytest.raises(InputError) as err:
        load_points(p)
    assert str(err.value).startswith(f"{p}: {field}: ")


def test_unknown_joint_frame_or_missing_sample(tmp_path):
    p = write(tmp_path, "p.csv", "frame,joint,x,y\n100,nose,1,2\n")
    with pytest.raises(InputError, match=r"p.csv: joint: unknown joint\(s\) 'nose'"):
        validate_points(load_points(p), JOINTS, FRAMES, POS)
    p = write(tmp_path, "q.csv", "frame,joint,x,y\n110,head,1,2\n")
    with pytest.raises(InputError, match=r"q.csv: frame: frame\(s\) 110 not in take \(frames 100..109\)"):
        validate_points(load_points(p), JOINTS, FRAMES, POS)
    pos = POS.copy()
    pos[2, 1] = np.nan
    p = write(tmp_path, "r.csv", "frame,joint,x,y\n102,left_wrist,1,2\n")
    with pytest.raises(InputError, match="not measured in frame 102"):
        validate_points(load_points(p), JOINTS, FRAMES, pos)
