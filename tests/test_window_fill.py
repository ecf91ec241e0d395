"""Window fill (wasou_ik.window_fill): the turn-and-shift search against a direct least-squares fit,
and a gap recovered exactly from a turned, shifted copy of the same motion in the library."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.gap_filling import GapLimits, fill_gaps, pattern_fill, spline_fill
from wasou_ik.take import Take
from wasou_ik.window_fill import MotionLibrary, _aligned_distances, search_stride, window_donor_fn

JOINTS = ("head", "right_wrist", "left_wrist", "right_ankle", "left_ankle")


def _rz(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _motion(n: int, seed: int = 0) -> np.ndarray:
    """(n, 5, 3) mm: five joints on non-repeating, non-polynomial paths (a sum of sines of
    incommensurate periods), so no interpolant can follow a long gap."""
    rng = np.random.default_rng(seed)
    t = np.arange(n, dtype=float)[:, None, None]
    amp = rng.uniform(50, 250, (1, 5, 3, 3))
    per = rng.uniform(20, 70, (1, 5, 3, 3))
    ph = rng.uniform(0, 2 * np.pi, (1, 5, 3, 3))
    base = np.array([[0, 0, 1600], [-300, 0, 1000], [300, 0, 1000], [-100, 0, 100], [100, 0, 100]], float)
    return base + np.sum(amp * np.sin(2 * np.pi * t[..., None] / per + ph), axis=3)


def test_aligned_distances_match_a_direct_least_squares_fit():
    """Per window: the residual, turn and shift of the closed form (FFT sums) equal those of a
    direct fit: the turn minimising the horizontal residual found on a fine grid and refined,
    with the optimal shift (centroid difference) for that turn; some points missing."""
    rng = np.random.default_rng(3)
    lib = rng.normal(0, 300, (40, 3, 3)) + np.array([2000.0, -500.0, 800.0])
    query = rng.normal(0, 300, (9, 3, 3))
    lib_ok = rng.random((40, 3)) > 0.1
    q_ok = rng.random((9, 3)) > 0.1
    d, theta, shift = _aligned_distances(np.where(lib_ok[..., None], lib, np.nan), lib_ok, query, q_ok)
    for s in (0, 7, 31):
        m = lib_ok[s:s + 9] & q_ok
        a, b = lib[s:s + 9][m], query[m]

        def resid(th: float) -> tuple[float, np.ndarray]:
            ra = a @ _rz(th).T
            t = b.mean(axis=0) - ra.mean(axis=0)
            return float(np.mean(np.sum((ra + t - b) ** 2, axis=1))), t

        grid = np.linspace(-np.pi, np.pi, 20001)
        best = grid[np.argmin([resid(g)[0] for g in grid])]
        fine = np.linspace(best - 1e-3, best + 1e-3, 2001)
        th = fine[np.argmin([resid(g)[0] for g in fine])]
        r, t = resid(th)
        assert d[s] == pytest.approx(r, rel=1e-6)
        assert np.angle(np.exp(1j * (theta[s] - th))) == pytest.approx(0.0, abs=1e-5)
        np.testing.assert_allclose(shift[s], t, atol=1e-2)


def test_a_gap_is_copied_exactly_from_a_turned_shifted_repeat_in_the_library():
    """The library holds the same 300 frames turned by 40° and shifted by 1.5 m: a 50-frame gap of
    the right wrist is filled with the truth (within 1e-6 mm), where the spline is metres off; and
    fill_gaps picks the window fill by cross-validation, marks it and gives it σ ≈ 0 (every artificial
    gap has its exact repeat too)."""
    x = _motion(300)
    lib = x @ _rz(np.radians(40)).T + np.array([1500.0, -700.0, 0.0])
    g = np.array(x)
    g[120:170, 1] = np.nan
    for stride in (1, 4):  # compared on every 4th frame: the repeat starts on such a frame, still exact
        donor = window_donor_fn(g, JOINTS, 1, MotionLibrary(JOINTS, (lib,)), context=8, neighbours=1, stride=stride)
        got = pattern_fill(g[:, 1], donor(g[:, 1], 120, 170), 120, 170)
        np.testing.assert_allclose(got, x[120:170, 1], atol=1e-6)
    assert np.abs(spline_fill(g[:, 1], 120, 170) - x[120:170, 1]).max() > 100.0
    take = Take(joints=JOINTS, positions=g, fps=30.0, source="synthetic")  # compared on every frame at 30 Hz
    out = fill_gaps(take, ("right_wrist",), GapLimits(60, 0), library=MotionLibrary(JOINTS, (lib,)))
    (gap,) = out.gaps
    assert gap.method == "window" and out.summary()["window_samples"] == 50
    assert out.take.filled[120:170, 1].all()
    np.testing.assert_allclose(out.take.positions[120:170, 1], x[120:170, 1], atol=1e-3)
    assert np.nanmax(out.sigma_mm) < 1e-3


def test_library_of_a_take_holds_it_at_each_tempo():
    """MotionLibrary.of_take: tempo 1 is the take itself, tempo 2 doubles the frames (every second
    one exactly a source frame), tempo 0.5 keeps every second frame; the search stride at 120 Hz is 4."""
    x = _motion(101)
    take = Take(joints=JOINTS, positions=x, fps=60.0, source="synthetic")
    lib = MotionLibrary.of_take(take, JOINTS, 60.0, tempi=(0.5, 1.0, 2.0))
    half, same, double = lib.takes
    np.testing.assert_array_equal(same, x)
    np.testing.assert_allclose(half, x[::2], atol=1e-9)
    assert len(double) == 201
    np.testing.assert_allclose(double[::2], x, atol=1e-9)
    np.testing.assert_allclose(double[1::2], 0.5 * (x[:-1] + x[1:]), atol=1e-9)
    assert search_stride(120.0) == 4 and search_stride(60.0) == 2 and search_stride(24.0) == 1


def test_library_joints_must_fit():
    with pytest.raises(InputError, match="library"):
        MotionLibrary(JOINTS, (np.zeros((10, 4, 3)),))
    with pytest.raises(InputError, match="library"):
        window_donor_fn(np.zeros((10, 5, 3)), JOINTS[::-1], 0, MotionLibrary(JOINTS, ()), context=8)


def test_a_gap_at_the_start_of_the_take_is_filled_by_copied_motion():
    """A 40-frame gap of the right wrist at the take's first frame: no interpolant can fill it, the
    window fill (a turned, shifted repeat in the library) does, exactly, cross-validated as an edge gap
    (its σ ~0); without a library it stays missing and is counted so, also after ``then``."""
    x = _motion(300)
    lib = x @ _rz(np.radians(40)).T + np.array([1500.0, -700.0, 0.0])
    g = np.array(x)
    g[:40, 1] = np.nan
    take = Take(joints=JOINTS, positions=g, fps=30.0, source="synthetic")
    out = fill_gaps(take, ("right_wrist",), GapLimits(60, 0), library=MotionLibrary(JOINTS, (lib,)))
    (gap,) = out.gaps
    assert gap.method == "window" and gap.filled == 40 and out.take.filled[:40, 1].all()
    np.testing.assert_allclose(out.take.positions[:40, 1], x[:40, 1], atol=1e-3)
    assert np.nanmax(out.sigma_mm) < 1e-3
    bare = fill_gaps(take, ("right_wrist",), GapLimits(60, 0))
    assert bare.summary()["missing_samples"] == 40
    g2 = np.array(g)
    g2[100:110, 2] = np.nan
    later = fill_gaps(Take(joints=JOINTS, positions=g2, fps=30.0, source="s"), ("left_wrist",), GapLimits(60, 0))
    both = bare.then(later)
    assert both.summary()["missing_samples"] == 40 and both.summary()["spline_samples"] == 10
