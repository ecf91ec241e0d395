"""Gap-filled targets in the IK: soft targets with their σ (no bound) in every solver, their own
status, never silent."""

from __future__ import annotations

import numpy as np
import pytest

from ik_toy import make_actor, smooth_motion
from wasou_ik.errors import InputError
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.per_frame import FrameSolver, solve_frames
from wasou_ik.ik.posture import SIGMA_MM, PostureWeights
from wasou_ik.ik.result import FILLED, OK, PARTIAL, STATUS_LEGEND
from wasou_ik.ik.solution import IKProblem, target_weights
from wasou_ik.ik.solver import make_solver

D = 5.0


@pytest.fixture(scope="module")
def setup():
    actor, fk = make_actor()
    rig = actor.rig
    weights = PostureWeights.for_rig(rig)
    solver = FrameSolver(fk, q_layout(actor.model), rig.joints, rig.visible, weights)
    q = smooth_motion(actor.model, 8, np.random.default_rng(4), fps=120.0)
    x = batch_positions_mm(fk, q)
    vis = [rig.joints.index(j) for j in rig.visible]
    return rig, solver, q, x, vis, (fk, q_layout(actor.model), weights)


def test_target_weights():
    f = np.array([False, True, True, True])
    w, b = target_weights(4, 5.0, f, np.array([np.nan, 100.0, 1.0, np.nan]))
    np.testing.assert_allclose(w, [1.0, SIGMA_MM / 100.0, 1.0, 0.0])  # capped at 1; unknown σ: 0
    np.testing.assert_array_equal(b, [5.0, np.inf, np.inf, np.inf])
    w, b = target_weights(2, 5.0, np.array([True, True]), None)  # no σ: held like measured
    np.testing.assert_allclose(w, 1.0) and np.testing.assert_allclose(b, 5.0)
    with pytest.raises(InputError, match="filled_sigma_mm"):
        IKProblem(np.zeros((1, 3)), np.zeros((1, 2, 3)), np.zeros((1, 2, 3)), np.arange(1), 60.0,
                  filled=np.ones((1, 2), bool), filled_sigma_mm=np.zeros((1, 3)))


def _wrist_off(rig, x, vis, off_mm: float):
    wr = list(rig.visible).index("left_wrist")
    tg = x[:, vis].copy()
    tg[:, wr] += np.array([0.0, 0.0, off_mm])
    filled = np.zeros(tg.shape[:2], bool)
    filled[2:6, wr] = True
    return wr, tg, filled


def test_filled_target_is_soft_with_its_sigma_and_flagged(setup):
    """A wrist target 40 mm off the reference pose's wrist (the reference is the truth): measured,
    the IK must bring the wrist within d = 5 mm of it; filled with a large σ (200 mm) the posture
    term keeps it near the reference, with a small σ (2 mm, weight 1) it is pulled close to the
    target; either way no bound, status ``filled``, the other joints within d."""
    rig, solver, q, x, vis, _ = setup
    wr, tg, filled = _wrist_off(rig, x, vis, 40.0)
    hard = solve_frames(solver, q, x, tg, np.arange(8), 120.0, D)
    assert (hard.status == OK).all() and hard.filled is None and np.nanmax(hard.visible_error_mm) <= D + 1e-3
    loose = solve_frames(solver, q, x, tg, np.arange(8), 120.0, D, filled=filled,
                         filled_sigma_mm=np.where(filled, 200.0, np.nan))
    tight = solve_frames(solver, q, x, tg, np.arange(8), 120.0, D, filled=filled,
                         filled_sigma_mm=np.where(filled, 2.0, np.nan))
    for rec in (loose, tight):
        assert rec.status.tolist() == [OK, OK, FILLED, FILLED, FILLED, FILLED, OK, OK]
        np.testing.assert_array_equal(rec.filled, filled)
        assert rec.within_bound().all() and np.isinf(rec.bound_mm[2:6, wr]).all()
        assert np.nanmax(np.delete(rec.visible_error_mm, wr, axis=1)) <= D + 1e-3
        assert np.nanmax(rec.visible_error_mm[[0, 1, 6, 7]]) <= D + 1e-3
    assert STATUS_LEGEND[FILLED] == "filled"
    e_loose, e_tight = loose.visible_error_mm[2:6, wr], tight.visible_error_mm[2:6, wr]
    print(e_loose, e_tight)
    assert np.all(e_loose > 2 * D)  # the priors hold the wrist back
    assert np.all(e_tight < 0.5 * e_loose)  # a sure fill pulls it most of the way
    np.testing.assert_allclose(loose.filled_sigma_mm[2:6, wr], 200.0)
    assert np.isnan(loose.filled_sigma_mm[[0, 1, 6, 7]]).all()


@pytest.mark.parametrize("name", ["trajectory", "cobyla"])
def test_other_solvers_hold_filled_targets_softly(setup, name):
    """The same rule behind the solver seam: a filled wrist target 150 mm off with σ = 300 mm is
    not forced within d (measured, it would be), and its frames are ``filled``."""
    rig, _, q, x, vis, (fk, layout, weights) = setup
    rows = [2, 3, 4] if name == "cobyla" else list(range(8))
    wr, tg, filled = _wrist_off(rig, x, vis, 150.0)
    solver = make_solver(name, fk, layout, tuple(rig.joints), tuple(rig.visible), weights, window=8, overlap=2)
    prob = IKProblem(q, x, tg, np.arange(8), 120.0, D, filled=filled, filled_sigma_mm=np.where(filled, 300.0, np.nan))
    rec = solver.reconstruct(prob.subset(rows))
    sel = filled[rows, wr]
    assert (rec.status[sel] == FILLED).all() and (rec.status[~sel] == OK).all()
    assert np.all(rec.visible_error_mm[sel, wr] > 2 * D)
    assert np.nanmax(np.delete(rec.visible_error_mm, wr, axis=1)) <= D + 1e-2
    assert rec.within_bound().all()


def test_missing_beats_filled_in_the_status(setup):
    rig, solver, q, x, vis, _ = setup
    tg = x[:3, vis].copy()
    tg[1, 0] = np.nan
    filled = np.zeros(tg.shape[:2], bool)
    filled[1, 1] = True
    rec = solve_frames(solver, q[:3], x[:3], tg, np.arange(3), 120.0, D, filled=filled,
                       filled_sigma_mm=np.where(filled, 5.0, np.nan))
    assert rec.status.tolist() == [OK, PARTIAL, OK]
    assert rec.filled[1, 1] and rec.filled.sum() == 1
