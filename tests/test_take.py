"""Take operations against known answers."""

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.rig import load_rig
from wasou_ik.take import Take, exact_rate, up_axis_rotation


def _ramp_take(frames: int = 21, fps: float = 119.88) -> Take:
    t = np.arange(frames, dtype=float)
    pos = np.stack([t, 2 * t, -t], axis=-1)[:, None, :].repeat(2, axis=1)
    pos[:, 1] += 100.0
    return Take(joints=("a", "b"), positions=pos, fps=fps, source="ramp")


def test_exact_ntsc_rates():
    assert exact_rate(119.88).numerator == 120000 and exact_rate(119.88).denominator == 1001
    assert exact_rate(59.94) * 2 == exact_rate(119.88)
    assert exact_rate(120) == 120


def test_resample_half_rate_copies_even_frames():
    take = _ramp_take()
    half = take.resample(59.94)
    assert half.n_frames == 11
    np.testing.assert_array_equal(half.positions, take.positions[::2])
    assert half.fps == pytest.approx(60000 / 1001)


def test_resample_interpolates_and_never_extrapolates():
    take = _ramp_take(frames=5, fps=10)
    up = take.resample(20)
    # ramp x = frame index at 10 fps -> at 20 fps x = k / 2
    np.testing.assert_allclose(up.positions[:, 0, 0], np.arange(9) / 2)


def test_resample_keeps_missing_missing():
    pos = np.array(_ramp_take(frames=5, fps=10).positions)
    pos[2, 0] = np.nan
    take = Take(joints=("a", "b"), positions=pos, fps=10)
    up = take.resample(20)
    # new frames 3, 4, 5 touch source frame 2
    assert np.isnan(up.positions[3:6, 0]).all()
    assert not np.isnan(up.positions[[0, 1, 2, 6, 7, 8], 0]).any()
    assert not np.isnan(up.positions[:, 1]).any()


def test_nan_is_all_or_nothing_and_masked():
    pos = np.zeros((3, 1, 3))
    pos[1, 0, 2] = np.nan
    take = Take(joints=("a",), positions=pos, fps=30)
    assert np.isnan(take.positions[1, 0]).all()
    assert take.valid.tolist() == [[True], [False], [True]]
    assert take.missing_fraction() == {"a": pytest.approx(1 / 3)}


def test_crop_uses_file_frame_numbers():
    take = _ramp_take().crop(5, 15)
    assert take.first_frame == 5 and take.n_frames == 10
    assert take.frames[0] == 5
    assert take.positions[0, 0, 0] == 5.0
    again = take.crop(7, 9)
    assert again.positions[0, 0, 0] == 7.0
    with pytest.raises(InputError, match="outside"):
        take.crop(0, 3)


def test_up_axis_rotation_is_proper_and_moves_y_to_z():
    for a in "xyz":
        for b in "xyz":
            r = up_axis_rotation(a, b)
            assert np.linalg.det(r) == pytest.approx(1.0)
            e = np.eye(3)["xyz".index(a)]
            np.testing.assert_allclose(r @ e, np.eye(3)["xyz".index(b)])
    take = Take(joints=("a",), positions=np.array([[[0.0, 1700.0, 0.0]]]), fps=30, up_axis="y")
    np.testing.assert_allclose(take.with_up_axis("z").positions[0, 0], [0, 0, 1700.0])


def test_unit_conversion():
    take = Take(joints=("a",), positions=np.ones((1, 1, 3)), fps=30).converted_from("cmu")
    np.testing.assert_allclose(take.positions, 56.444)
    with pytest.raises(InputError, match="unknown length unit"):
        take.converted_from("furlong")


def test_default_rig_is_the_papers_table_1():
    rig = load_rig()
    assert len(rig.joints) == 25 and rig.root == "hip" and rig.reference == "head"
    assert set(rig.visible) == {"head", "right_wrist", "left_wrist", "right_ankle", "left_ankle"}
    assert rig.parent("right_elbow") == "right_shoulder"
    assert len(rig.bones) == 24


def test_unknown_rig_is_one_clear_error():
    with pytest.raises(InputError, match="unknown rig 'nope'"):
        load_rig("nope")
