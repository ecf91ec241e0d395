"""matching.rate.resample: the one resampling to the matching rate, with masked (missing) samples.

Known answers: a linear motion is reproduced exactly whatever is missing (the local line is the
motion itself); a smooth motion with missing samples stays within the curvature bound of the
same motion resampled without them; the missing fraction at the matching rate stays about the
input's instead of doubling; too little support gives NaN, never a value from one sample.
"""

import numpy as np
import pytest

from matching.rate import PAPER_RATE, WINDOW, resample


def _holes(n: int, j: int, p: float, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((n, j)) < p


@pytest.mark.parametrize("fps", [120.0, 60.0, 100.0])
def test_linear_motion_exact_with_missing_samples(fps):
    n, j = 400, 4
    x = np.arange(n, dtype=float)[:, None, None] * np.array([3.0, -2.0, 0.5]) + np.arange(j)[None, :, None] * 10.0
    full, k0 = resample(x, fps, 7, PAPER_RATE)
    m = x.copy()
    m[_holes(n, j, 0.15)] = np.nan
    out, k1 = resample(m, fps, 7, PAPER_RATE)
    assert k0 == k1 and out.shape == full.shape
    ok = ~np.isnan(out)
    assert ok.mean() > 0.9
    np.testing.assert_allclose(out[ok], full[ok], atol=1e-9)


def test_missing_fraction_not_doubled_and_error_within_curvature_bound():
    fps, n, j = 120.0, 1200, 5
    t = np.arange(n) / fps
    x = np.stack([200.0 * np.sin(2 * np.pi * 1.5 * t + k) for k in range(j)], axis=1)[:, :, None] * np.ones(3)
    full, _ = resample(x, fps, 0, PAPER_RATE)
    holes = _holes(n, j, 0.10, seed=3)
    m = x.copy()
    m[holes] = np.nan
    out, _ = resample(m, fps, 0, PAPER_RATE)
    miss = np.isnan(out[..., 0]).mean()
    # each output frame falls between two inputs: neighbours-only interpolation loses ~1-(0.9)^2 = 19 %;
    # the local line loses a frame only where the window holds fewer than two present samples
    assert miss < 0.05
    # |error| <= max|x''| (s - r)(s - r') / 2 with |s - r| <= WINDOW: x'' = A (2 pi f)^2 per s^2
    bound = 200.0 * (2 * np.pi * 1.5 / fps) ** 2 * WINDOW * (WINDOW + 1.0) / 2.0
    err = np.abs(out - full)
    assert np.nanmax(err) <= bound
    assert np.nanmax(err) > 0.0  # the holes were really filled by the line, not copied


def test_too_little_support_is_missing_and_exact_landing_copies():
    # 120 -> 59.94: output k sits at source row 2.002 k
    x = np.arange(20, dtype=float)[:, None, None] * np.ones((1, 1, 3))
    m = x.copy()
    m[[3, 4, 5, 6]] = np.nan  # output 2 (row 4.004) has no present neighbour; output 3 (row 6.006) only row 7 within 1.5
    out, k0 = resample(m, 120.0, 0, PAPER_RATE)
    assert k0 == 0
    assert np.isnan(out[2]).all() and np.isnan(out[3]).all()
    assert out[0, 0, 0] == 0.0  # lands on sample 0: copied
    np.testing.assert_allclose(out[1, 0], 2.002 * np.ones(3) * (1000 / 1000), rtol=1e-9)
    m2 = x.copy()
    m2[0] = np.nan
    assert np.isnan(resample(m2, 120.0, 0, PAPER_RATE)[0][0]).all()  # a missing sample it lands on stays missing
    # the same rate: the input itself, missing samples untouched
    same, f0 = resample(m, PAPER_RATE, 5, PAPER_RATE)
    assert f0 == 5 and np.array_equal(np.isnan(same), np.isnan(m))
