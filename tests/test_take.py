"""Take operations against known answers."""

from fractions import Fraction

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
    pos = np.array(_ramp_take(frames=12, fps=10).positions)
    pos[2, 0] = np.nan  # one missing sample: the frame landing on it stays missing, its neighbours
    pos[5:10, 1] = np.nan  # lie on the local line (exact on a ramp); a longer gap stays missing
    take = Take(joints=("a", "b"), positions=pos, fps=10)
    up = take.resample(20)  # new frame k at source row k / 2
    miss = np.isnan(up.positions[..., 0])
    assert np.flatnonzero(miss[:, 0]).tolist() == [4]
    # rows 9/2..19/2 fall in or next to the gap; 9 (row 4.5) and 19 (row 9.5) have a measured
    # neighbour and two present samples within 1.5 rows (3, 4 and 10, 11)
    assert np.flatnonzero(miss[:, 1]).tolist() == list(range(10, 19))
    ramp = _ramp_take(frames=12, fps=10).resample(20).positions
    np.testing.assert_allclose(up.positions[~miss], ramp[~miss], atol=1e-12)
    assert np.isnan(take.resample(5).positions[1, 0]).all()  # 2:1 copies row 2: missing


@pytest.mark.parametrize("fps, rate, first", [(120.0, 59.94, 3), (60.0, 59.94, 0), (50.0, 60.0, 7), (119.88, 59.94, 0)])
def test_resample_all_present_is_the_exact_linear_interpolation(fps, rate, first):
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(97, 2, 3)) * 100.0
    take = Take(joints=("a", "b"), positions=pos, fps=fps, first_frame=first)
    out = take.resample(rate)
    # the rule where both neighbours exist, in exact rational time: k / rate' = (first + s) / fps'
    old, new = exact_rate(fps), exact_rate(rate)
    k0 = -((-Fraction(first) * new / old) // 1)
    ks = range(int(k0), int(Fraction(first + 96) * new / old // 1) + 1)
    src = [Fraction(k) * old / new - first for k in ks]
    lo = np.array([int(s // 1) for s in src])
    f = np.array([float(s - (s // 1)) for s in src])[:, None, None]
    expect = pos[lo] * (1 - f) + pos[np.minimum(lo + 1, 96)] * f
    assert out.first_frame == int(k0) and out.n_frames == len(src)
    np.testing.assert_allclose(out.positions, expect, rtol=0, atol=1e-9)


def test_resample_gaps_in_a_sinusoid_within_the_curvature_bound():
    # x(t) = A sin(2π ν t) at 120 fps, 10 % of the samples missing; new frames at 59.94 fps
    fps, n, amp, nu = 120.0, 2400, 300.0, 1.3
    t = np.arange(n) / fps
    phase = np.arange(3)[None, :, None] + np.arange(3)[None, None, :]
    pos = amp * np.sin(2 * np.pi * nu * t[:, None, None] + phase)
    holes = np.random.default_rng(5).random((n, 3)) < 0.10
    pos[holes] = np.nan
    out = Take(joints=("a", "b", "c"), positions=pos, fps=fps).resample(59.94)
    tk = (out.first_frame + np.arange(out.n_frames)) / exact_rate(59.94).__float__()
    truth = amp * np.sin(2 * np.pi * nu * tk[:, None, None] + phase)
    ok = out.valid
    # neighbours-only interpolation would lose 1 - 0.9² = 19 % of the new frames (less the 2:1-ish landings)
    assert 1.0 - ok.mean() < 0.04
    curvature = amp * (2 * np.pi * nu / fps) ** 2  # max |x''| in mm per source frame²
    err = np.abs(out.positions - truth)[ok]
    assert err.max() <= 45 / 56 * curvature + 1e-9  # the rule's worst case (matching.rate docstring)
    assert err.max() > curvature / 8  # some new samples came from the local line, not two neighbours


def test_resample_spreads_filled_marks_through_the_local_line():
    x = np.arange(12, dtype=float)[:, None, None] * np.ones((1, 1, 3))
    x[5] = np.nan
    fill = np.zeros((12, 1), bool)
    fill[3] = True  # a filled sample two rows before the missing one
    up = Take(joints=("a",), positions=x, fps=10, filled=fill).resample(20)
    # new frame 9 (row 4.5) draws on rows 3, 4 and 6: filled; 11 (row 5.5) on rows 4, 6, 7: measured
    assert np.flatnonzero(up.filled_mask[:, 0]).tolist() == [5, 6, 7, 9]
    assert np.isnan(up.positions[10]).all() and up.positions[9, 0, 0] == pytest.approx(4.5)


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
