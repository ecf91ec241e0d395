"""Gap-filled targets in the IK: their own looser bound and weight, their own status, never silent."""

from __future__ import annotations

import numpy as np
import pytest

from ik_toy import make_actor, smooth_motion
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.per_frame import FrameSolver, solve_frames, target_bounds
from wasou_ik.ik.posture import PostureWeights
from wasou_ik.ik.result import FILLED, OK, PARTIAL, STATUS_LEGEND

D = 5.0


@pytest.fixture(scope="module")
def setup():
    actor, fk = make_actor()
    rig = actor.rig
    solver = FrameSolver(fk, q_layout(actor.model), rig.joints, rig.visible, PostureWeights.for_rig(rig))
    q = smooth_motion(actor.model, 8, np.random.default_rng(4), fps=120.0)
    x = batch_positions_mm(fk, q)
    vis = [rig.joints.index(j) for j in rig.visible]
    return rig, solver, q, x, vis


def test_target_bounds():
    b, w = target_bounds(3, 5.0, np.array([False, True, False]), 20.0)
    np.testing.assert_allclose(b, [5.0, 20.0, 5.0])
    np.testing.assert_allclose(w, [1.0, 0.25, 1.0])
    b, w = target_bounds(2, 5.0, np.array([True, True]), None)
    np.testing.assert_allclose(b, 5.0) and np.testing.assert_allclose(w, 1.0)


def test_filled_target_is_held_to_its_own_bound_and_flagged(setup):
    """A wrist target 40 mm off the reference pose's wrist (the reference is the truth): measured,
    the IK must bring the wrist within d = 5 mm of it; marked filled with d_f = 60 mm, the posture
    term keeps the wrist nearer the reference (weight (5/60)²) and within 60 mm of the target."""
    rig, solver, q, x, vis = setup
    wr = list(rig.visible).index("left_wrist")
    tg = x[:, vis].copy()
    tg[:, wr] += np.array([0.0, 0.0, 40.0])
    filled = np.zeros(tg.shape[:2], bool)
    filled[2:6, wr] = True
    hard = solve_frames(solver, q, x, tg, np.arange(8), 120.0, D)
    soft = solve_frames(solver, q, x, tg, np.arange(8), 120.0, D, filled=filled, d_filled_mm=60.0)
    assert (hard.status == OK).all() and hard.filled is None
    assert np.nanmax(hard.visible_error_mm) <= D + 1e-3
    assert soft.status.tolist() == [OK, OK, FILLED, FILLED, FILLED, FILLED, OK, OK]
    assert STATUS_LEGEND[FILLED] == "filled"
    np.testing.assert_array_equal(soft.filled, filled)
    assert soft.d_filled_mm == 60.0 and soft.within_bound().all()
    e = soft.visible_error_mm
    assert np.all(e[2:6, wr] > 2 * D) and np.all(e[2:6, wr] <= 60.0 + 1e-3)  # the posture holds back
    assert np.nanmax(np.delete(e, wr, axis=1)) <= D + 1e-3
    assert np.nanmax(e[[0, 1, 6, 7]]) <= D + 1e-3
    np.testing.assert_array_equal(soft.bound_mm[2:6, wr], 60.0)
    np.testing.assert_array_equal(soft.filled_frames, filled.any(axis=1))


def test_missing_beats_filled_in_the_status(setup):
    rig, solver, q, x, vis = setup
    tg = x[:3, vis].copy()
    tg[1, 0] = np.nan
    filled = np.zeros(tg.shape[:2], bool)
    filled[1, 1] = True
    rec = solve_frames(solver, q[:3], x[:3], tg, np.arange(3), 120.0, D, filled=filled, d_filled_mm=D)
    assert rec.status.tolist() == [OK, PARTIAL, OK]
    assert rec.filled[1, 1] and rec.filled.sum() == 1
