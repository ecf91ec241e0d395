"""Marker formulas against hand-computed geometry."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.markers import Context, chord, evaluate, joints_from_points, parameter_value, rigid_fill


def _rot(axis: np.ndarray, deg: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation
    return Rotation.from_rotvec(np.deg2rad(deg) * axis / np.linalg.norm(axis)).as_matrix()


def test_chord_right_angle_and_distance():
    # knee marker at origin, hip 400 mm up, wand on +x: the joint centre is on the -x side
    m = np.array([[0.0, 0.0, 0.0]])
    a = np.array([[0.0, 0.0, 400.0]])
    w = np.array([[80.0, 0.0, 200.0]])
    j = chord(a, w, m, 50.0)
    # closed form: along e by delta^2/d, away from the wand by delta*sqrt(d^2-delta^2)/d
    np.testing.assert_allclose(j, [[-50 * np.sqrt(400 ** 2 - 50 ** 2) / 400, 0.0, 50 ** 2 / 400]])
    assert np.linalg.norm(j - m) == pytest.approx(50.0)
    assert np.dot((a - j)[0], (m - j)[0]) == pytest.approx(0.0, abs=1e-9)


def test_chord_is_rotation_equivariant():
    rng = np.random.default_rng(3)
    a, w, m = rng.normal(size=(3, 5, 3)) * 200
    rot = _rot(np.array([0.3, -1.0, 0.4]), 77.0)
    j = chord(a, w, m, 40.0)
    j_rot = chord(a @ rot.T, w @ rot.T, m @ rot.T, 40.0)
    np.testing.assert_allclose(j_rot, j @ rot.T, atol=1e-9)


def test_davis_hjc_matches_hand_computation():
    # pelvis frame equal to the world frame: ASIS on the y axis, sacrum behind on -x
    lasi = np.array([[0.0, 100.0, 0.0]])
    rasi = np.array([[0.0, -100.0, 0.0]])
    sacrum = np.array([[-150.0, 0.0, 0.0]])
    params = {"LegLength": 800.0, "InterAsisDistance": 200.0, "LAsisTrocanterDistance": 50.0, "MarkerRadius": 7.0}
    ctx = Context({"LASI": lasi, "RASI": rasi, "S": sacrum}, params, {})
    hjc = evaluate({"davis_hjc": "left", "asis": ["LASI", "RASI"], "sacrum": "S"}, ctx)
    c = 0.115 * 800 - 15.3
    x = c * np.cos(0.5) * np.sin(0.314) - 57.0 * np.cos(0.314)
    y = 100.0 - c * np.sin(0.5)
    z = -c * np.cos(0.5) * np.cos(0.314) - 57.0 * np.sin(0.314)
    np.testing.assert_allclose(hjc, [[x, y, z]], atol=1e-9)
    # right side mirrors y; AsisTrocanterDistance falls back to 0.1288 L - 48.56
    ctx = Context({"LASI": lasi, "RASI": rasi, "S": sacrum}, {"LegLength": 800.0, "MarkerRadius": 7.0}, {})
    hjc_r = evaluate({"davis_hjc": "right", "asis": ["LASI", "RASI"], "sacrum": "S"}, ctx)
    t = 0.1288 * 800 - 48.56
    np.testing.assert_allclose(hjc_r[0, 1], -(100.0 - c * np.sin(0.5)))
    np.testing.assert_allclose(hjc_r[0, 0], c * np.cos(0.5) * np.sin(0.314) - (t + 7.0) * np.cos(0.314))


def test_first_of_fills_per_frame_and_centroid_propagates_nan():
    a = np.array([[0.0, 0, 0], [np.nan, np.nan, np.nan], [2.0, 0, 0]])
    b = np.array([[10.0, 0, 0], [10.0, 0, 0], [np.nan, np.nan, np.nan]])
    ctx = Context({"A": a, "B": b}, {}, {})
    mid = evaluate({"centroid": ["A", "B"]}, ctx)
    assert np.isnan(mid[1]).all() and np.isnan(mid[2]).all()
    filled = evaluate({"first_of": [{"centroid": ["A", "B"]}, "B", "A"]}, ctx)
    np.testing.assert_allclose(filled, [[5.0, 0, 0], [10.0, 0, 0], [2.0, 0, 0]])


def test_shift_along_and_normal():
    pts = {"A": np.array([[0.0, 0, 0]]), "B": np.array([[0.0, 0, 10.0]]), "C": np.array([[5.0, 0, 0]])}
    ctx = Context(pts, {"Off": 30.0, "MarkerRadius": 7.0}, {})
    np.testing.assert_allclose(evaluate({"shift": "C", "along": ["A", "B"], "mm": "-Off - MarkerRadius"}, ctx),
                               [[5.0, 0, -37.0]])
    np.testing.assert_allclose(evaluate({"along": ["A", "B"], "t": 1.5}, ctx), [[0, 0, 15.0]])
    # normal of plane (A; B, C): (B-A) x (C-A) = z x x = +y
    np.testing.assert_allclose(evaluate({"normal": ["A", "B", "C"], "mm": 4}, ctx), [[0, 4.0, 0]])


def test_rigid_fill_recovers_a_moving_marker():
    rng = np.random.default_rng(0)
    local = np.array([[0.0, 0, 0], [100.0, 0, 0], [0.0, 80, 0], [40.0, 30, 60]])
    frames = []
    for k in range(40):
        rot = _rot(rng.normal(size=3), rng.uniform(0, 180))
        frames.append(local @ rot.T + rng.normal(size=3) * 500)
    pts = np.array(frames)  # (40, 4, 3)
    target = pts[:, 3].copy()
    target[10:20] = np.nan
    out = rigid_fill(target, pts[:, 0], pts[:, 1], pts[:, 2])
    np.testing.assert_allclose(out, pts[:, 3], atol=1e-9)


def test_references_and_parameters():
    pts = {"A": np.array([[0.0, 0, 0]]), "B": np.array([[0.0, 0, 10.0]])}
    defs = {"mid": {"centroid": ["A", "B"]}, "top": {"shift": "@mid", "along": ["A", "B"], "mm": "2*W"}}
    out = joints_from_points(defs, pts, {"W": 1.5})
    np.testing.assert_allclose(out["top"], [[0, 0, 8.0]])
    ctx = Context(pts, {"W": 2.0}, {})
    assert parameter_value("0.5*W + 3 - W", ctx) == pytest.approx(2.0)
    with pytest.raises(InputError, match="parameter 'Q' is neither in the file"):
        parameter_value("Q + 1", ctx)
    with pytest.raises(InputError, match="circular"):
        joints_from_points({"a": "@b", "b": "@a"}, pts, {})
    with pytest.raises(InputError, match="point 'Z' is not in the file"):
        joints_from_points({"a": "Z"}, pts, {})


def test_orthogonal_axis_point():
    pts = {"A": np.array([[1.0, 1, 1]]), "B": np.array([[4.0, 1, 5.0]]), "C": np.zeros((1, 3)), "D": np.array([[0, 0, 2.0]])}
    ctx = Context(pts, {}, {})
    # b - a = (3, 0, 4); its part perpendicular to z is (3, 0, 0) -> unit x
    np.testing.assert_allclose(evaluate({"orthogonal": ["A", "B"], "to": ["C", "D"]}, ctx), [[2.0, 1, 1]])
