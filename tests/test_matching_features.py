"""Velocity (eq. 2), speed (eq. 5) and curvature (eq. 3-8) against closed-form answers."""

import numpy as np

from matching.features import curvature, speed, velocity


def circle(radius: float, omega: float, n: int) -> np.ndarray:
    t = np.arange(n)
    return np.column_stack([radius * np.cos(omega * t), radius * np.sin(omega * t), np.full(n, 7.0)])


def test_circle_speed_is_r_sin_omega_and_curvature_is_one_over_r():
    # central differences of r(n) = R (cos ωn, sin ωn): |v| = R sin ω, |dT| = sin ω, χ = 1/R exactly
    R, w = 350.0, 0.07
    c = circle(R, w, 200)
    s = speed(c)
    assert np.allclose(s[1:-1], R * np.sin(w), rtol=1e-12)
    chi = curvature(c)
    assert np.allclose(chi[2:-2], 1.0 / R, rtol=1e-9)


def test_end_frames_use_one_sided_differences():
    x = np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0], [6, 0, 0]])
    v = velocity(x)
    assert np.allclose(v[:, 0], [1.0, 1.5, 2.5, 3.0])  # forward, central, central, backward


def test_missing_neighbour_falls_back_and_missing_sample_stays_missing():
    x = np.array([[0.0, 0, 0], [1, 0, 0], [np.nan] * 3, [6, 0, 0], [10, 0, 0]])
    v = velocity(x)
    assert v[1, 0] == 1.0  # backward difference (next sample missing)
    assert np.isnan(v[2]).all()  # the sample itself is missing: no velocity is invented
    assert v[3, 0] == 4.0  # forward difference (previous missing)


def test_zero_speed_has_no_curvature():
    x = np.zeros((6, 3))
    assert np.isnan(curvature(x)).all()
    assert np.allclose(speed(x), 0.0)
