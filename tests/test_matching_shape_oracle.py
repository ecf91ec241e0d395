"""The shape distance, the posture map, the DISAGREE flag and the whole-body oracle (issue 11).

Known answers: turned and shifted copies (distance 0), a brute-force search over the turn, and
kimono takes made from ``131_01`` with a known warp that slide across the floor (cover different
ground: no rigid alignment makes the same moments coincide) or start with one second of another
act (``131_03``, hopping), which has no counterpart in the suit take.
"""

import numpy as np
import pytest

from matching import match
from matching.alignment import turn
from matching.diagnostics import DISAGREE, diagnose
from matching.posture_map import posture_map
from matching.shape_map import shape_distance, shape_pairs
from matching.warp import smooth_warp, warp_take
from matching_data import RATE, VISIBLE, real_all, small_copy
from wasou_ik.evaluation.match_oracle import Placement, agreement, copy_error, held_runs, oracle, oracle_agreement


def test_shape_distance_of_a_turned_shifted_copy_is_zero_and_matches_brute_force():
    rng = np.random.default_rng(0)
    a = rng.normal(0, 300, (6, 5, 3))
    b = rng.normal(0, 300, (4, 5, 3))
    moved = turn(a, 73.0, 2) + np.array([400.0, -900.0, 55.0])
    assert np.allclose(np.diag(shape_distance(a, moved)), 0.0, atol=1e-3)
    assert np.allclose(shape_pairs(a, moved), 0.0, atol=1e-3)
    d = shape_distance(a, b)
    for i in range(a.shape[0]):
        for k in range(b.shape[0]):
            best = np.inf
            for psi in np.arange(0.0, 360.0, 0.05):
                t = turn(a[i], psi, 2)
                t = t - t.mean(axis=0) + b[k].mean(axis=0)  # the best shift for a given turn
                best = min(best, float(np.sqrt((np.linalg.norm(t - b[k], axis=1) ** 2).mean())))
            assert d[i, k] == pytest.approx(best, rel=1e-5)
    assert np.allclose(shape_pairs(a[:4], b), np.diag(d[:4]))


def _sliding_copy(suit: np.ndarray, w: np.ndarray, seed: int) -> np.ndarray:
    """The suit resampled at ``w``, 2 mm noise, turned 40°, sliding 0.7 m across the floor over the take."""
    kim = warp_take(suit, w, noise_mm=2.0, drop=0.0, rng=np.random.default_rng(seed))
    slide = np.linspace(0.0, 700.0, len(w))[:, None, None] * np.array([1.0, 0.3, 0.0])
    return turn(kim, 40.0, 2) + slide + np.array([300.0, -500.0, 0.0])


@pytest.mark.parametrize("kind", ["head", "shape"])
def test_oracle_recovers_a_known_warp_on_a_take_that_covers_other_ground(shared_data, kind):
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, phase=0.5)
    orc = oracle(suit, _sliding_copy(suit, w, 0), placement=Placement(kind, 2, 40.0, reference=joints.index("head")))
    e = np.abs(orc.tau - w)
    assert np.median(e) <= 0.5 and np.mean(e <= 2.0) >= 0.99
    assert orc.unmatched.mean() <= 0.05
    agree = oracle_agreement(w, orc.tau, np.zeros(len(w), bool), RATE, unmatched=orc.unmatched)
    assert agree.far_fraction == 0.0 and agree.near_flagged == 0.0


def test_world_oracle_follows_the_floor_on_a_sliding_take(shared_data):
    """Why the oracle is not a DTW on world positions: one rigid fit cannot follow a take that slides."""
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, phase=0.5)
    kim = _sliding_copy(suit, w, 0)
    world = oracle(suit, kim, placement=Placement("world", 2, 40.0, (300.0 + 350.0, -500.0 + 105.0, 0.0)))
    head = oracle(suit, kim, placement=Placement("head", 2, 40.0, reference=joints.index("head")))
    assert np.median(np.abs(world.tau - w)) > 3 * np.median(np.abs(head.tau - w))


def test_posture_map_follows_a_sliding_take_and_disagree_stays_quiet_on_the_right_map(shared_data):
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    vis = [joints.index(j) for j in VISIBLE]
    ref = list(VISIBLE).index("head")
    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, phase=0.5)
    kim = turn(_sliding_copy(suit, w, 1)[:, vis], -40.0, 2)  # in the suit's heading, as diagnose gets it
    pm = posture_map(kim, suit[:, vis], ref)
    assert np.median(np.abs(pm - w)) <= 2.0 and np.abs(pm - w).max() <= 0.5 * RATE
    d = diagnose(suit[:, vis], kim, w, RATE, reference=ref)
    assert not (d.flags & DISAGREE).any()
    wrong = np.array(w)
    wrong[100:160] = np.maximum(w[100:160] - 60.0, 0.0)  # one second behind for one second
    d = diagnose(suit[:, vis], kim, wrong, RATE, reference=ref)
    flagged = (d.flags & DISAGREE) != 0
    assert flagged[105:155].all() and not flagged[:95].any() and not flagged[165:].any()


def test_a_prefix_with_no_counterpart_is_unmatched_in_the_oracle_and_flagged_by_the_matching(shared_data):
    """One second of hopping (131_03) before a warped copy of the 131_01 walk: no suit moment shows it."""
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    hop, _ = real_all(str(shared_data / "cmu_131" / "131_03.bvh"), 200, 260)
    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, phase=0.5)
    body = warp_take(suit, w, noise_mm=2.0, drop=0.0, rng=np.random.default_rng(2))
    hop = hop - hop[-1:, :1] + body[:1, :1] * np.array([1.0, 1.0, 0.0])  # the hop ends where the walk starts
    kim = np.concatenate([hop, body])
    n = len(hop)
    orc = oracle(suit, kim, placement=Placement(reference=joints.index("head")))
    # the oracle (slope >= 1/2) cannot hold a suit moment through the prefix: it crosses 30 suit frames
    # during the 60 hop frames and starts the walk up to 30 frames ahead, back on the warp after
    # 60 frames at half pace; those frames are unmatched too (the fit is an outlier while it is held back)
    assert orc.unmatched[:n].mean() >= 0.8 and orc.unmatched[n + n:].mean() <= 0.05
    assert np.median(np.abs(orc.tau[n:] - w)) <= 0.5 and np.abs(orc.tau[n + n:] - w[n:]).max() <= 2.0
    vis = [joints.index(j) for j in VISIBLE]
    corr = match(suit[:, vis], kim[:, vis], joints=VISIBLE, fps=RATE, reference="head")
    fl = corr.flagged(corr.kimono_frames)
    assert fl[:n].mean() >= 0.8 and fl[n + 30:].mean() <= 0.05  # the flags' 0.5 s windows may reach past the prefix
    assert np.median(np.abs(corr.kimono_to_suit[n:] - w)) <= 0.5


def test_copy_error_is_zero_for_the_true_map_and_grows_off_it(shared_data):
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    hid = np.array([i for i, j in enumerate(joints) if j not in VISIBLE])
    slide = np.linspace(0.0, 700.0, len(suit))[:, None, None] * np.array([1.0, 0.3, 0.0])
    kim = turn(suit, 25.0, 2) + np.array([100.0, 200.0, 0.0]) + slide  # heads together: the slide does not matter
    t = np.arange(len(suit), dtype=float)
    pl = Placement("head", 2, 25.0, reference=joints.index("head"))
    assert copy_error(suit, kim, t, hid, pl).max() < 1e-4  # the table's Gram form rounds at ~1e-6 mm
    assert copy_error(suit, kim, t + 15.0, hid, pl)[:-15].mean() > 20.0
    assert copy_error(suit, kim, t, hid, Placement("head", 2, 0.0, reference=joints.index("head"))).mean() > 20.0


def test_held_runs_marks_only_holds_longer_than_half_a_second():
    """Known answer: 100 frames on one suit moment, then 1 frame per frame, then a 20-frame hold (0.33 s)."""
    tau = np.concatenate([np.zeros(100), np.arange(1.0, 201.0), np.full(20, 200.0), np.arange(201.0, 301.0)])
    held = held_runs(tau, RATE)  # W = round(0.5 * 59.94) = 30 frames
    assert held[:100].all() and not held[100:].any()
    # a map running at 0.4 suit frames per frame is below the plateau rule's half pace: held all along
    assert held_runs(np.arange(200) * 0.4, RATE).all()
    assert not held_runs(np.arange(200) * 0.6, RATE).any()


def test_oracle_follows_a_copy_of_small_amplitude(shared_data):
    """The oracle (slope-constrained DTW) follows the time of a copy of the act made small.

    The second take is the suit walk at a known ±20 % warp, its joints moved towards the take's
    mean head-relative posture: at 20 % of the amplitude the DTW without a slope bound held one
    suit pose for the whole take (held 100 %, span under 5 %: that pose fits the small copy
    better on average than the true moments do; tests/test_matching_slope_dtw.py); the oracle
    follows the warp at every amplitude, never 0.5 s off, and holds nothing."""
    suit, joints = real_all(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    h = joints.index("head")
    w, base, dev = small_copy(suit, h)
    pl = Placement("head", 2, 0.0, reference=h)
    none = np.zeros(len(w), bool)
    for f, median_at_most in ((1.0, 0.5), (0.5, 3.0), (0.2, 5.0)):
        orc = oracle(suit, base + f * dev, placement=pl)
        a = agreement(w, orc, none, RATE)
        assert a.oracle_held_fraction == 0.0 and a.oracle_span_fraction >= 0.9, f
        assert a.far_fraction == 0.0 and np.median(np.abs(orc.tau - w)) <= median_at_most, f
