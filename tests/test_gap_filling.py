"""Gap filling of visible joints: known trajectories are recovered, limits hold, marks survive."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.gap_filling import (GapLimits, fill_gaps, fill_sigma_mm, find_gaps, gap_surround, matched_suit_donor,
                                  pattern_fill, spline_fill)
from wasou_ik.take import Take


def _cubic(n: int) -> np.ndarray:
    t = np.arange(n, dtype=float)
    return np.stack([0.002 * t**3 - 0.3 * t**2 + 4 * t + 10, -0.001 * t**3 + 2 * t, 5.0 + 0 * t], axis=1)


def test_find_gaps():
    v = np.array([0, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0], bool)
    assert find_gaps(v) == [(0, 2), (4, 5), (6, 9), (10, 11)]
    assert find_gaps(np.ones(4, bool)) == []


def test_spline_recovers_a_cubic_exactly():
    x = _cubic(60)
    g = np.array(x)
    g[20:32] = np.nan
    np.testing.assert_allclose(spline_fill(g, 20, 32), x[20:32], atol=1e-8)


def _circle(n: int, period: float = 90.0, radius: float = 300.0) -> np.ndarray:
    t = np.arange(n, dtype=float)
    return np.stack([radius * np.cos(2 * np.pi * t / period), radius * np.sin(2 * np.pi * t / period), 0 * t + 900],
                    axis=1)


def test_fill_sigma_is_the_error_of_the_same_fill_on_the_same_take():
    """On uniform circular motion the spline's error of a gap does not depend on where the gap is
    (a time shift is a rotation, and the spline turns with its points): the cross-validated σ of
    a 30-frame gap is exactly the error of the real 30-frame gap at every position k, it grows
    from the edges to the middle, and a cubic trajectory gets σ = 0."""
    x = _circle(400)
    g = np.array(x)
    g[200:230] = np.nan
    err = np.linalg.norm(spline_fill(g, 200, 230) - x[200:230], axis=1)
    measured = np.isfinite(g).all(axis=1)
    sig = fill_sigma_mm(g, measured, 30, spline_fill)
    np.testing.assert_allclose(sig, err, rtol=1e-6, atol=1e-9)
    assert sig[15] > 5 * sig[0] > 0 and np.all(np.diff(sig[:15]) > 0)
    c = _cubic(200)
    assert np.nanmax(fill_sigma_mm(c, np.ones(200, bool), 20, spline_fill)) < 1e-6
    few = np.zeros(400, bool)
    few[190:226] = True  # room for 5 placements only (< CV_MIN_PLACEMENTS): σ unknown
    assert np.isnan(fill_sigma_mm(x, few, 30, spline_fill)).all()


def test_the_cross_validation_picks_the_fill_that_is_exact():
    """A cubic trajectory: the cubic spline is exact (σ 0) and chosen; a sine whose donor is the
    truth plus a constant: the pattern fill is exact and beats every interpolant; without a donor
    the best interpolant, with a σ > 0."""
    from wasou_ik.gap_filling import best_interpolant

    c = _cubic(200)
    kind, sig = best_interpolant(c, np.ones(200, bool), 20)
    assert kind == "cubic" and sig.max() < 1e-6
    t = np.arange(300, dtype=float)
    x = np.stack([300 * np.sin(t / 6.0), 100 * np.cos(t / 4.0), 900 + 0 * t], axis=1)
    kind, sig = best_interpolant(x, np.ones(300, bool), 25, donor=x - [40.0, -10.0, 5.0])
    assert kind == "pattern" and sig.max() < 1e-6
    kind, sig = best_interpolant(x, np.ones(300, bool), 25)
    assert kind in ("cubic", "akima", "pchip", "linear") and sig.min() > 0


def test_fill_gaps_gives_every_filled_sample_its_sigma():
    x = _circle(400)
    g = np.array(x)
    g[100:130] = np.nan
    g[250:258] = np.nan
    out = fill_gaps(_take({"w": g, "h": x + 1.0}), ("w",), GapLimits(60, 0))
    s = out.sigma_of(["w", "h"])
    f = out.take.filled_mask[:, 0]
    assert np.isfinite(s[f, 0]).all() and np.isnan(s[~f, 0]).all() and np.isnan(s[:, 1]).all()
    err = np.linalg.norm(out.take.joint("w") - x, axis=1)
    np.testing.assert_allclose(s[100:130, 0], err[100:130], rtol=1e-6, atol=1e-9)
    assert s[100:130, 0].max() > s[250:258, 0].max()  # longer gap, larger σ
    assert fill_gaps(_take({"w": x}), ("w",), GapLimits(60, 0)).sigma_mm is None


def test_pattern_fill_carries_a_smooth_misfit():
    """donor = truth + (constant + linear + quadratic drift): the fill is the truth exactly; the
    donor alone is off by up to 90 mm, a spline of the take alone by much more on a wiggle."""
    n = 200
    t = np.arange(n, dtype=float)
    truth = np.stack([300 * np.sin(t / 7.0), 200 * np.cos(t / 5.0), 1000 + 50 * np.sin(t / 3.0)], axis=1)
    drift = np.stack([40 + 0.3 * t, -20 + 0.001 * t**2, 0 * t + 15], axis=1)
    donor = truth - drift
    x = np.array(truth)
    x[80:140] = np.nan
    got = pattern_fill(x, donor, 80, 140)
    np.testing.assert_allclose(got, truth[80:140], atol=1e-6)
    assert np.abs(spline_fill(x, 80, 140) - truth[80:140]).max() > 100
    # an edge gap uses the misfit at its one edge
    x2 = np.array(truth)
    x2[:30] = np.nan
    np.testing.assert_allclose(pattern_fill(x2, donor, 0, 30), donor[:30] + drift[30], atol=1e-9)


def _take(x_by_joint: dict[str, np.ndarray], fps: float = 60.0) -> Take:
    names = tuple(x_by_joint)
    return Take(joints=names, positions=np.stack([x_by_joint[j] for j in names], axis=1), fps=fps, source="t")


def test_fill_gaps_limits_methods_and_marks():
    n = 300
    a = _cubic(n)
    b = a + 100.0
    x = np.array(a)
    x[10:18] = np.nan      # 8 frames: spline
    x[100:150] = np.nan    # 50 frames: pattern
    x[200:290] = np.nan    # 90 frames: longer than the pattern limit, stays missing
    take = _take({"w": x, "h": b})
    donor = np.stack([a, b], axis=1)
    out = fill_gaps(take, ("w",), GapLimits(spline_max_frames=10, pattern_max_frames=60), donor[:, :1])
    got = out.take
    np.testing.assert_allclose(got.joint("w")[10:18], a[10:18], atol=1e-8)
    np.testing.assert_allclose(got.joint("w")[100:150], a[100:150], atol=1e-8)
    assert np.isnan(got.joint("w")[200:290]).all()
    f = got.filled_mask
    assert f[10:18, 0].all() and f[100:150, 0].all() and not f[:, 1].any()
    assert f.sum() == 8 + 50 and (got.measured[:, 0] == np.isfinite(x[:, 0])).all()
    # the donor is the truth: the cross-validation picks it for the short gap too (σ 0, as the cubic's)
    assert [g.method for g in out.gaps] in (["spline", "pattern", ""], ["pattern", "pattern", ""])
    assert out.summary()["missing_samples"] == 90 and out.summary()["longest_unfilled_gap"] == 90
    assert np.nanmax(out.sigma_mm) < 1e-6
    # without a donor only the spline fills
    sp = fill_gaps(take, ("w",), GapLimits(10, 60))
    assert sp.summary()["spline_samples"] == 8 and sp.summary()["pattern_samples"] == 0


def test_a_gap_across_a_donor_break_is_not_offered_the_pattern():
    """The donor is the truth except across a jump of the time map (frames 120-130 marked as a break,
    where the matched suit motion would be discontinuous): the 50-frame gap over the break stays
    missing (only the pattern may fill it), the 8-frame gap elsewhere still takes the exact fill."""
    n = 300
    a = _cubic(n)
    x = np.array(a)
    x[10:18] = np.nan
    x[100:150] = np.nan
    take = _take({"w": x, "h": a + 100.0})
    breaks = np.zeros(n, bool)
    breaks[120:130] = True
    limits = GapLimits(spline_max_frames=10, pattern_max_frames=60)
    out = fill_gaps(take, ("w",), limits, a[:, None, :], donor_breaks=breaks)
    np.testing.assert_allclose(out.take.joint("w")[10:18], a[10:18], atol=1e-8)
    assert np.isnan(out.take.joint("w")[100:150]).all()
    assert [g.method for g in out.gaps][1] == "" and out.summary()["missing_samples"] == 50
    whole = fill_gaps(take, ("w",), limits, a[:, None, :])
    np.testing.assert_allclose(whole.take.joint("w")[100:150], a[100:150], atol=1e-8)


def test_filled_marks_survive_take_operations():
    n = 120
    x = _cubic(n)
    g = np.array(x)
    g[40:46] = np.nan
    take = fill_gaps(_take({"w": g, "h": x + 1}, fps=120.0), ("w",), GapLimits(10, 0)).take
    assert take.filled_mask[:, 0].sum() == 6
    assert take.select(["h", "w"]).filled_mask[:, 1].sum() == 6
    assert take.crop(42, 100).filled_mask[:, 0].sum() == 4
    half = take.resample(60.0)  # every second frame: rows 40, 42, 44 filled
    assert half.filled_mask[:, 0].sum() == 3
    third = take.resample(40.0)  # every third frame: 42, 45
    assert third.filled_mask[:, 0].sum() == 2
    odd = take.resample(50.0)  # interpolated frames that draw on a filled neighbour are filled
    src = np.arange(odd.n_frames) * 120.0 / 50.0
    expect = ((np.floor(src) >= 40) & (np.floor(src) <= 45)) | ((np.ceil(src) >= 40) & (np.ceil(src) <= 45))
    np.testing.assert_array_equal(odd.filled_mask[:, 0], expect)
    assert take.masked(["w"]).filled is None
    with pytest.raises(InputError, match="filled"):
        Take(joints=("a",), positions=np.zeros((3, 1, 3)), fps=30.0, filled=np.zeros((2, 1), bool))


def test_matched_suit_donor_carries_the_suit_motion_by_the_reference_joint():
    n = 50
    t = np.arange(n, dtype=float)
    head = np.stack([t, 0 * t, 1600 + 0 * t], axis=1)
    wrist = head + np.stack([200 * np.sin(t / 4), 300 + 0 * t, -400 + 0 * t], axis=1)
    suit = Take(joints=("head", "wrist"), positions=np.stack([head, wrist], axis=1), fps=60.0, first_frame=10)
    suit_time = 10 + np.clip(t * 0.8 + 3.5, 0, n - 1)  # fractional suit frames
    kim_head = np.stack([500 + t, 100 + 0 * t, 1650 + 0 * t], axis=1)
    kim_head[5] = np.nan
    d = matched_suit_donor(suit, suit_time, ("wrist", "head"), "head", kim_head,
                           to_kimono=lambda x: x + np.array([7.0, 8.0, 9.0]))
    s = suit_time - 10
    lo = np.floor(s).astype(int)
    w = s - lo
    hi = np.minimum(lo + 1, n - 1)
    rel = (wrist[lo] - head[lo]) * (1 - w[:, None]) + (wrist[hi] - head[hi]) * w[:, None]
    ok = np.arange(n) != 5
    np.testing.assert_allclose(d[ok, 0], kim_head[ok] + rel[ok], atol=1e-9)
    wr = wrist[lo] * (1 - w[:, None]) + wrist[hi] * w[:, None]
    np.testing.assert_allclose(d[5, 0], wr[5] + [7.0, 8.0, 9.0], atol=1e-9)
    hd = head[lo] * (1 - w[:, None]) + head[hi] * w[:, None]  # the reference joint: by the rigid map
    np.testing.assert_allclose(d[:, 1], hd + [7.0, 8.0, 9.0], atol=1e-9)


def test_matched_suit_donor_turns_the_limb_vectors_with_the_rigid_map():
    """Kimono ≈ R_z(90°) suit + o: the carried wrist is the kimono head plus the turned vector."""
    t = np.arange(20, dtype=float)
    head = np.stack([t, 0 * t, 1600 + 0 * t], axis=1)
    wrist = head + np.array([0.0, 300.0, -400.0])
    suit = Take(joints=("head", "wrist"), positions=np.stack([head, wrist], axis=1), fps=60.0)
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    kim_head = head @ rz.T + 50.0
    d = matched_suit_donor(suit, t, ("wrist",), "head", kim_head, to_kimono=lambda x: x @ rz.T + 50.0)
    np.testing.assert_allclose(d[:, 0], kim_head + np.array([-300.0, 0.0, -400.0]), atol=1e-9)


def test_limits_are_checked():
    with pytest.raises(InputError, match="spline_max_frames"):
        GapLimits(spline_max_frames=-1)


def test_evaluation_fills_marks_and_reports_gaps(shared_data):
    """cmu_slowwalk 007_05 (frames 0-150) with two wrist gaps: one of 8 frames (spline, before the
    matching) and one of 40 (matched suit motion, after it). The filled targets are marked in the
    IK's result and status, counted in the evaluation, held as soft targets with their σ."""
    from wasou_ik.evaluation.evaluate import evaluate_pair
    from wasou_ik.ik.result import FILLED
    from wasou_ik.io import load_take
    from wasou_ik.rig import load_rig

    rig = load_rig()
    suit = load_take(shared_data / "cmu_slowwalk" / "007_04.bvh", rig=rig).crop(1, 181)
    second = load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=rig).crop(1, 151)
    pos = np.array(second.positions)
    w = second.index("right_wrist")
    pos[30:38, w] = np.nan
    pos[80:120, w] = np.nan
    dropped = Take(joints=second.joints, positions=pos, fps=second.fps, source="dropped", first_frame=1)
    nofill, rec0, _ = evaluate_pair(suit, dropped, rig)
    ev, rec, ctx = evaluate_pair(suit, dropped, rig, gaps=GapLimits(spline_max_frames=10, pattern_max_frames=60))
    assert ev.gaps == {"gaps": 2, "spline_samples": 8, "pattern_samples": 40, "window_samples": 0, "missing_samples": 0,
                       "doubted_gaps": 0, "outvoted_gaps": 0, "longest_unfilled_gap": 0}
    v = rig.visible.index("right_wrist")
    assert rec.filled[:, v].sum() == 48 and rec.filled.sum() == 48
    assert (rec.status[rec.filled[:, v]] == FILLED).all() and ev.status_counts["filled"] == 48
    assert rec0.filled is None and nofill.status_counts.get("partial") == 48
    assert rec.within_bound().all() and np.isinf(rec.bound_mm[rec.filled]).all()  # soft targets, no bound
    sig = rec.filled_sigma_mm[:, v]
    assert np.isnan(rec.filled_sigma_mm[~rec.filled]).all()
    assert np.isfinite(sig[30:38]).all() and (sig[30:38] > 0).all()  # the 8-frame gap
    # the 40-frame gap: the 150-frame take has no 40 measured frames in a row to cross-validate it,
    # so its σ is unknown and the IK gives it no weight (it stays marked filled)
    assert np.isnan(sig[80:120]).all()
    # the fill against the dropped truth, and what it buys the hidden joints
    err = np.linalg.norm(ctx.ik.targets_mm[:, v] - second.joint("right_wrist"), axis=1)[rec.filled[:, v]]
    assert err.max() < 150.0
    # with no weight on the 40 pattern-filled samples the IK is the unfilled one but for 8 frames
    assert abs(ev.ik.occluded_mpjpe_mm - nofill.ik.occluded_mpjpe_mm) < 0.1


def test_fill_sigma_sees_a_neighbouring_gap_as_the_real_fill_does():
    """Uniform circular motion (the spline's error does not depend on where the gap is): a 30-frame
    gap with another 6-frame gap two frames after it. Its fill reaches past the neighbour, and the
    cross-validated σ (the same pattern of missing samples hidden around every artificial gap)
    is exactly the real fill's error at every position, which the σ of the same gap alone is not."""
    x = _circle(400)
    g = np.array(x)
    g[200:230] = np.nan
    g[232:238] = np.nan
    ok = np.isfinite(g).all(axis=1)
    around = gap_surround(ok, 200, 230)
    assert around == ((False,) * 8, (False, False) + (True,) * 6 + (False,) * 6)
    err = np.linalg.norm(spline_fill(g, 200, 230) - x[200:230], axis=1)
    sig = fill_sigma_mm(g, ok, 30, spline_fill, surround=around)
    np.testing.assert_allclose(sig, err, rtol=1e-6, atol=1e-9)
    alone = fill_sigma_mm(g, ok, 30, spline_fill)
    assert np.abs(alone - err).max() > 1e-2  # the plain cross-validation does not see it
    clean = np.ones(400, bool)
    clean[100:130] = False
    assert gap_surround(clean, 100, 130) == ((), ())


def test_the_cross_validation_sees_the_take_end_the_real_gap_sees():
    """A 9-frame gap of uniform circular motion ending one frame before the take does (8 measured
    samples before it, 1 after): its cubic spline extrapolates from the one sample, far worse than
    a spline through eight on each side. With the gap's reach (:func:`gap_reach`: 1 row after),
    every artificial gap sees the same (all rows beyond one after it hidden), and its σ is exactly
    the real fill's error at every position (a time shift is a rotation); without it the
    cross-validation sees a full context and its σ is too small (about half). The same at the
    take's start; a gap with full context on both sides has no reach."""
    from wasou_ik.gap_filling import best_fill, gap_reach

    x = _circle(400)
    g = np.array(x)
    g[390:399] = np.nan
    ok = np.isfinite(g).all(axis=1)
    assert gap_reach(ok, 390, 399) == (None, 1)
    err = np.linalg.norm(spline_fill(g, 390, 399) - x[390:399], axis=1)
    sig = fill_sigma_mm(g, ok, 9, spline_fill, reach=(None, 1))
    np.testing.assert_allclose(sig, err, rtol=1e-6, atol=1e-9)
    full = fill_sigma_mm(g, ok, 9, spline_fill)
    assert full.max() < 0.6 * err.max()
    h = np.array(x)
    h[1:12] = np.nan  # one measured row before it
    ok_h = np.isfinite(h).all(axis=1)
    err_h = np.linalg.norm(spline_fill(h, 1, 12) - x[1:12], axis=1)
    assert gap_reach(ok_h, 1, 12) == (1, None)
    np.testing.assert_allclose(fill_sigma_mm(h, ok_h, 11, spline_fill, reach=(1, None)), err_h, rtol=1e-6, atol=1e-9)
    assert gap_reach(ok, 100, 130) == (None, None)
    assert gap_reach(np.ones(400, bool), 50, 60) == (None, None)
    chosen = best_fill(g, ok, 9, reach=(None, 1))  # every candidate of the choice is cross-validated so
    np.testing.assert_allclose(chosen.sigma_of("cubic"), err, rtol=1e-6, atol=1e-9)



def test_loo_blend_finds_the_weight_that_cancels_two_opposite_errors():
    """Residuals r_a = 2 v_p and r_b = −v_p on every artificial gap (v_p random): the blend
    w r_a + (1 − w) r_b vanishes at w = 1/3 exactly, with all placements and leaving any one out;
    two fills with the same error: nothing to gain (the leave-one-out residual is that error)."""
    from wasou_ik.gap_filling import loo_blend

    v = np.random.default_rng(3).normal(size=(9, 12, 3)) * 40.0
    w, r = loo_blend(2.0 * v, -v)
    assert w == pytest.approx(1.0 / 3.0, abs=1e-12)
    assert r.shape == v.shape and np.abs(r).max() < 1e-9
    w, r = loo_blend(v, v)  # d = 0: no information about w, the residual is unchanged
    np.testing.assert_allclose(r, v)
    bad = np.array(v)
    bad[4] = np.nan  # a placement one of the fills failed on is left out
    w, r = loo_blend(2.0 * v, bad)
    assert len(r) == 8 and np.isnan(loo_blend(v[:1], v[:1])[0])


def test_a_periodic_gap_is_filled_by_the_blend_of_two_out_of_phase_copies():
    """Uniform circular motion (period T = 90 frames, radius 300 mm), a 30-frame gap; two fills
    that copy the motion, one δ = 3 frames ahead (the matched pattern) and one δ behind (another
    copied motion). Each one's error is the cubic spline's error of the misfit, turned and scaled
    by |1 − e^{±iθ}| = 2 sin(θ/2), θ = 2πδ/T; their blend with w = 1/2 leaves
    |1 − cos θ| = 2 sin²(θ/2) of it: a known answer, 2 sin(θ/2) ≈ 0.21 of the single fill's error.
    On this motion every placement of the cross-validation sees the same error (a time shift is a
    rotation), so the blend's σ is exactly the real gap's error."""
    from wasou_ik.gap_filling import best_fill, pattern_fill

    n, period, delta = 400, 90.0, 3
    x = _circle(n, period)
    ahead = _circle(n + delta, period)[delta:]  # x(t + δ)
    t = np.arange(n, dtype=float) - delta  # x(t − δ)
    behind = np.stack([300 * np.cos(2 * np.pi * t / period), 300 * np.sin(2 * np.pi * t / period), 0 * t + 900], 1)
    np.testing.assert_allclose(behind[delta:], x[:-delta], atol=1e-9)
    g = np.array(x)
    g[200:230] = np.nan
    measured = np.isfinite(g).all(axis=1)
    back = {"window": lambda xx, a, b: pattern_fill(xx, behind, a, b)}
    choice = best_fill(g, measured, 30, donor=ahead, others=back)
    assert {choice.kind, choice.other} == {"pattern", "window"}
    assert choice.weight == pytest.approx(0.5, abs=1e-6)
    mix = 0.5 * pattern_fill(g, ahead, 200, 230) + 0.5 * pattern_fill(g, behind, 200, 230)
    err = np.linalg.norm(mix - x[200:230], axis=1)
    single = np.linalg.norm(pattern_fill(g, ahead, 200, 230) - x[200:230], axis=1)
    theta = 2 * np.pi * delta / period
    np.testing.assert_allclose(err, np.sin(theta / 2) * single, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(choice.sigma, err, rtol=1e-5, atol=1e-8)
    # without the blend, the best single fill and its (larger) error
    alone = best_fill(g, measured, 30, donor=ahead, others=back, blend=False)
    assert alone.other == "" and alone.kind in ("pattern", "window")
    np.testing.assert_allclose(alone.sigma, single, rtol=1e-5, atol=1e-8)
    # fill_gaps fills the gap with the blend, and says so
    out = fill_gaps(_take({"w": g}), ("w",), GapLimits(60, 0), donor=ahead[:, None, :])
    gap = out.gaps[0]
    assert gap.method == "pattern" and gap.blend.startswith("0.") and " + " in gap.blend


def test_a_blend_is_not_trusted_where_its_two_fills_disagree_beyond_the_cross_validation():
    """The periodic gap of the test above, with the copy from behind 500 mm off inside the real
    gap only (as across a break of the time map the cross-validation cannot see): the fitted
    blend is the same, but the two fills disagree on the gap by far more than the sum of their
    RMS σ, so the blend is not trusted there; with the sound copy it is (disagreement
    2 sin θ · |s| against σ̄_a + σ̄_b = 4 sin(θ/2) · |s|, |s| the spline's RMS error)."""
    from wasou_ik.gap_filling import best_fill, pattern_fill

    n, period, delta = 400, 90.0, 3
    x = _circle(n, period)
    ahead = _circle(n + delta, period)[delta:]
    t = np.arange(n, dtype=float) - delta
    behind = np.stack([300 * np.cos(2 * np.pi * t / period), 300 * np.sin(2 * np.pi * t / period), 0 * t + 900], 1)
    bad = np.array(behind)
    bad[200:230, 0] += 500.0
    g = np.array(x)
    g[200:230] = np.nan
    measured = np.isfinite(g).all(axis=1)
    choice = best_fill(g, measured, 30, donor=ahead, others={"window": lambda xx, a, b: pattern_fill(xx, bad, a, b)})
    assert choice.other and choice.weight == pytest.approx(0.5, abs=1e-6)
    a = pattern_fill(g, ahead, 200, 230)
    assert choice.trusts(a, pattern_fill(g, behind, 200, 230))
    assert not choice.trusts(a, pattern_fill(g, bad, 200, 230))
    assert choice.single_sigma is not None and choice.single_sigma.mean() > 4 * choice.sigma.mean()


def test_doubted_sigma_is_the_minkowski_bound_on_a_known_disagreement():
    """A fill 300 mm from its check everywhere (a constant 3-D offset), σ̄ = 20 mm, the check's
    worst artificial-gap error e_c = 50 mm: the fill is at least 300 − 50 = 250 mm off if the
    check is no worse here than there, so σ is scaled by 250 / 20 = 12.5 (its shape kept); within
    σ̄ + e_c nothing changes; a σ of 0 becomes the bound throughout."""
    from wasou_ik.gap_filling import doubted_sigma

    check = _circle(30)
    fill = check + np.array([180.0, 240.0, 0.0])  # |offset| = 300 mm
    k = np.arange(30, dtype=float)
    sigma = 1.0 + np.sin(np.pi * (k + 0.5) / 30)
    sigma *= 20.0 / np.sqrt(np.mean(sigma**2))  # RMS exactly 20 mm
    out, factor = doubted_sigma(fill, check, sigma, 50.0)
    assert factor == pytest.approx(12.5, rel=1e-12)
    np.testing.assert_allclose(out, 12.5 * sigma, rtol=1e-12)
    assert np.sqrt(np.mean(out**2)) == pytest.approx(250.0, rel=1e-12)
    same, f1 = doubted_sigma(check + np.array([0.0, 60.0, 0.0]), check, sigma, 50.0)  # 60 <= 20 + 50
    assert f1 == 1.0 and same is sigma or np.array_equal(same, sigma)
    zero, f0 = doubted_sigma(fill, check, np.zeros(30), 50.0)
    assert f0 == np.inf and np.allclose(zero, 250.0)
    assert doubted_sigma(fill, check, np.full(30, np.nan), 50.0)[1] == 1.0  # σ unknown: left alone


def test_a_fill_far_from_the_runner_up_gets_the_sigma_of_the_disagreement():
    """Uniform circular motion with a 30-frame gap; the matched pattern is the motion 3 frames
    ahead (best by the cross-validation: its error is small and the same everywhere) but 500 mm
    off inside the real gap only, as across a stretch the time map got wrong. The gap is filled
    by the pattern, and its σ is scaled to D − e_c (D its RMS distance from the runner-up, the
    cubic spline, e_c the spline's worst RMS error over the artificial gaps, on this motion its
    error everywhere); with a sound pattern σ is the cross-validated one."""
    from wasou_ik.gap_filling import best_fill

    n, delta = 400, 3
    x = _circle(n)
    ahead = _circle(n + delta)[delta:]
    bad = np.array(ahead)
    bad[200:230, 0] += 500.0
    g = np.array(x)
    g[200:230] = np.nan
    measured = np.isfinite(g).all(axis=1)
    sound = fill_gaps(_take({"w": g}), ("w",), GapLimits(60, 0), donor=ahead[:, None, :])
    assert sound.gaps[0].doubt == 1.0
    choice = best_fill(g, measured, 30, donor=bad, blend=False)
    assert choice.kind == "pattern" and choice.runner_up()[0] == "cubic"
    out = fill_gaps(_take({"w": g}), ("w",), GapLimits(60, 0), donor=bad[:, None, :])
    gap = out.gaps[0]
    assert gap.method == "pattern" and gap.blend == "" and out.summary()["doubted_gaps"] == 1
    filled = out.take.positions[200:230, 0]
    np.testing.assert_allclose(filled, pattern_fill(g, bad, 200, 230), atol=1e-9)
    d = np.sqrt(np.mean(np.sum((filled - spline_fill(g, 200, 230)) ** 2, axis=1)))
    s_c = next(e for k, _, e in choice.ranked if k == "cubic")
    s_bar = np.sqrt(np.mean(choice.sigma**2))
    assert d > 400 and gap.doubt == pytest.approx((d - s_c) / s_bar, rel=1e-9)
    np.testing.assert_allclose(out.sigma_mm[200:230, 0], choice.sigma * gap.doubt, rtol=1e-9)
    err = np.sqrt(np.mean(np.sum((filled - x[200:230]) ** 2, axis=1)))
    assert np.sqrt(np.mean(out.sigma_mm[200:230, 0] ** 2)) <= err  # a lower bound: still not above the true error
    assert np.sqrt(np.mean(choice.sigma**2)) < 0.1 * err  # the cross-validation alone was far too sure


def test_outvoted_is_the_two_minkowski_tests_on_known_distances():
    """Constant 3-D offsets along a 30-frame gap, every σ̄ = 20 mm: a fill 300 mm from the check and
    290 mm from a third that is 10 mm from the check is outvoted (290 > 20 + 20, 10 <= 20 + 20); a
    third 10 mm from the fill instead, or 50 mm from the check (> 40), does not outvote it; nor does
    a check that leaves a sample missing."""
    from wasou_ik.gap_filling import outvoted, rms_distance_mm

    check = _circle(30)
    sig = np.full(30, 20.0)
    fill = check + np.array([180.0, 240.0, 0.0])  # 300 mm
    near_check = check + np.array([0.0, 0.0, 10.0])
    assert rms_distance_mm(fill, near_check) == pytest.approx(np.hypot(300.0, 10.0), rel=1e-12)
    assert outvoted(fill, sig, check, sig, near_check, sig)
    assert not outvoted(fill, sig, check, sig, fill + np.array([0.0, 0.0, 10.0]), sig)  # the third sides with the fill
    assert not outvoted(fill, sig, check, sig, check + np.array([0.0, 0.0, 50.0]), sig)  # 50 > 20 + 20: no majority
    assert outvoted(fill, sig, check, sig, check + np.array([0.0, 0.0, 40.0]), sig)  # 40 = 20 + 20: still agree
    holed = np.array(check)
    holed[3] = np.nan
    assert not outvoted(fill, sig, holed, sig, near_check, sig)
    assert not outvoted(fill, np.full(30, np.nan), check, sig, near_check, sig)


def test_a_doubted_fill_that_a_third_family_contradicts_is_replaced_by_the_check():
    """Uniform circular motion, a 30-frame gap. The matched pattern (the motion 3 frames ahead) is
    the best cross-validated fill but 500 mm off inside the real gap only; the window fill (the
    motion 4 frames behind) is the runner-up and the cubic spline the best interpolant. The
    pattern is doubted by the window fill, the spline sides with the window fill (uniform motion:
    each fill's error is the same on every gap, so D_ct <= σ̄_c + σ̄_t by Minkowski), so the window
    fill fills the gap alone with its own σ (no doubt left), and its error is its σ. With the
    window fill the one that is off instead, the spline sides with the pattern: it stays, doubted."""
    from wasou_ik.gap_filling import best_fill, checked_fill

    n = 400
    x = _circle(n)
    ahead, behind = _circle(n + 3)[3:], np.concatenate([np.full((4, 3), np.nan), _circle(n)[:-4]])
    bad_ahead, bad_behind = np.array(ahead), np.array(behind)
    bad_ahead[200:230, 0] += 500.0
    bad_behind[200:230, 0] += 500.0
    g = np.array(x)
    g[200:230] = np.nan
    measured = np.isfinite(g).all(axis=1)

    def fills(donor, window):
        fns = {"pattern": lambda xx, a, b: pattern_fill(xx, donor, a, b),
               "window": lambda xx, a, b: pattern_fill(xx, window, a, b)}
        choice = best_fill(g, measured, 30, donor=donor, others={"window": fns["window"]}, blend=False)
        from wasou_ik.gap_filling import INTERPOLANTS
        fns.update(INTERPOLANTS)
        return choice, (lambda k: np.asarray(fns[k](g, 200, 230), float))

    choice, fill_of = fills(bad_ahead, behind)
    assert [k for k, _, _ in choice.ranked][:2] == ["pattern", "window"]
    assert choice.runner_up()[0] == "window" and choice.third_opinion("window")[0] == "cubic"
    out = checked_fill(choice, fill_of("pattern"), choice.sigma, fill_of)
    assert out.outvoted == "pattern" and out.choice.kind == "window" and out.doubt == 1.0
    np.testing.assert_array_equal(out.values, pattern_fill(g, behind, 200, 230))
    np.testing.assert_array_equal(out.sigma, choice.sigma_of("window"))
    err = np.linalg.norm(out.values - x[200:230], axis=1)
    np.testing.assert_allclose(out.sigma, err, rtol=1e-3)  # uniform motion: the CV σ is the error (made symmetric)
    assert err.max() < 0.05 * np.linalg.norm(fill_of("pattern") - x[200:230], axis=1).min()

    choice, fill_of = fills(ahead, bad_behind)  # now the window fill (the check) is the one that is off
    out = checked_fill(choice, fill_of("pattern"), choice.sigma, fill_of)
    assert out.outvoted == "" and out.choice.kind == "pattern" and out.doubt > 1.0
    np.testing.assert_array_equal(out.values, pattern_fill(g, ahead, 200, 230))
