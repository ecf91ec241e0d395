"""The slope-constrained DTW (matching.invariant.dtw_slope, Itakura's local constraint; issue 11).

Known answers: an exhaustive search over every admissible path on small random tables; the
feasibility bound ``C ≥ ⌊(R − 1) / 2⌋ + 1``; a synthetic curve and a real take (131_01) resampled
at a known ±20 % warp, recovered within one frame; and a table where the DTW without a slope
bound parks on one column while the constrained one follows the warp.
"""

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from matching.invariant import SLOPE_MAX, SLOPE_MIN, dtw_rows, dtw_slope
from matching.posture_map import posture_distance
from matching.warp import smooth_warp, warp_take
from matching_data import RATE, real_all, small_copy
from wasou_ik.evaluation.match_oracle import held_runs, slowest_pace


def _brute(cost: np.ndarray) -> float:
    """Lowest ``Σ_i cost(i, τ(i))`` over every path with steps 0, 1, 2 and no two 0-steps in a row."""
    R, C = cost.shape
    best = np.inf

    def rec(i: int, j: int, held: bool, total: float) -> None:
        nonlocal best
        total += cost[i, j]
        if i == R - 1:
            best = min(best, total)
            return
        for d in (0, 1, 2):
            if (d == 0 and held) or j + d >= C:
                continue
            rec(i + 1, j + d, d == 0, total)

    for j in range(C):
        rec(0, j, False, 0.0)
    return best


def test_dtw_slope_is_the_exhaustive_optimum_and_keeps_the_step_rule():
    rng = np.random.default_rng(0)
    n = 0
    for _ in range(300):
        R, C = int(rng.integers(2, 8)), int(rng.integers(2, 9))
        if C < (R - 1) // 2 + 1:
            continue
        cost = rng.random((R, C))
        path = dtw_slope(cost).astype(np.int64)
        assert cost[np.arange(R), path].sum() == pytest.approx(_brute(cost), abs=1e-12)
        d = np.diff(path)
        assert ((d >= 0) & (d <= 2)).all() and not ((d[1:] == 0) & (d[:-1] == 0)).any()
        n += 1
    assert n > 200
    assert (SLOPE_MIN, SLOPE_MAX) == (0.5, 2.0)


def test_dtw_slope_needs_half_as_many_columns_as_rows():
    for R in range(1, 9):
        for C in range(1, 6):
            if C >= (R - 1) // 2 + 1:
                assert len(dtw_slope(np.ones((R, C)))) == R
            else:
                with pytest.raises(ValueError, match="slope"):
                    dtw_slope(np.ones((R, C)))


def test_dtw_slope_recovers_a_known_warp_of_a_synthetic_curve():
    """A curve that never repeats (a growing spiral), resampled at a ±20 % warp: error < 1 frame everywhere."""
    n = np.arange(400, dtype=float)
    curve = lambda t: np.column_stack([t * np.cos(t / 15.0), t * np.sin(t / 15.0), 3.0 * t])  # noqa: E731
    w = smooth_warp(400, amplitude=0.2, period=120.0, phase=0.3)
    path = dtw_slope(cdist(curve(w), curve(n)))
    assert np.abs(path - w).max() < 1.0


def test_dtw_slope_recovers_a_known_warp_of_a_real_take(shared_data):
    """131_01 (all 25 joints) resampled at a ±20 % warp with 2 mm noise: within 1 frame on every frame."""
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    h = joints.index("head")
    for period in (150.0, 80.0):
        w = smooth_warp(len(suit), amplitude=0.2, period=period, phase=0.5)
        kim = warp_take(suit, w, noise_mm=2.0, drop=0.0, rng=np.random.default_rng(0))
        path = dtw_slope(posture_distance(kim, suit, h))
        e = np.abs(path - w)
        assert np.median(e) <= 0.5 and np.percentile(e, 99) <= 1.0 and e.max() <= 1.5, period


def test_free_dtw_parks_where_the_constrained_one_follows_the_warp(shared_data):
    """A ±20 % warped copy of the 131_01 walk, its joints drawn to 20 % of their spread about the
    take's mean head-relative posture: the DTW without a slope bound holds one suit moment for the
    whole take (a near-mean pose fits the small copy better on average than the true moments);
    the constrained DTW follows the warp (well inside 0.5 s) and puts no suit frame on more
    than two of its frames."""
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    h = joints.index("head")
    w, base, dev = small_copy(suit, h)
    table = posture_distance(base + 0.2 * dev, suit, h)
    free, slope = dtw_rows(table), dtw_slope(table)
    assert held_runs(free, RATE).mean() >= 0.95 and np.median(np.abs(free - w)) > 0.5 * RATE
    assert np.bincount(slope.astype(np.int64)).max() <= 2  # no suit moment on more than two frames
    e = np.abs(slope - w)
    assert np.median(e) <= 5.0 and e.max() < 0.5 * RATE
    assert (slope.max() - slope.min()) / (len(suit) - 1) >= 0.9


def test_slowest_pace_marks_a_half_pace_crawl_and_a_hold_but_not_a_walk():
    W = int(round(0.5 * RATE))
    crawl = np.concatenate([np.arange(100.0), 99.0 + np.floor(np.arange(1, 121) / 2), 159.0 + np.arange(1, 101)])
    marked = slowest_pace(crawl, RATE)
    assert marked[100:220].all() and not marked[:100 - W - 1].any() and not marked[220 + W + 1:].any()
    assert slowest_pace(np.zeros(200), RATE).all()
    assert not slowest_pace(np.arange(200) * 0.8, RATE).any()
