"""Constrained IK on frames made by the actor model itself (a hidden ground truth)."""

import numpy as np
import pytest

from ik_toy import by_name, make_actor, smooth_motion
from wasou_ik.errors import InputError
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.per_frame import FrameSolver, solve_frames
from wasou_ik.ik.posture import PostureWeights
from wasou_ik.ik.result import INFEASIBLE, NO_TARGETS, OK, PARTIAL
from wasou_ik.ik.trajectory import TrajectorySolver, solve_trajectory

D = 5.0


@pytest.fixture(scope="module")
def setup():
    actor, fk = make_actor()
    layout = q_layout(actor.model)
    rig = actor.rig
    solver = FrameSolver(fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
    truth_q = smooth_motion(actor.model, 30, np.random.default_rng(7), fps=120.0)
    truth = batch_positions_mm(fk, truth_q)
    vis = [rig.joints.index(j) for j in rig.visible]
    return actor, fk, layout, rig, solver, truth_q, truth, vis


def _perturbed(setup, sigma=0.08, seed=3):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    q = truth_q.copy()
    q[:, 7:] += by_name(actor.model, np.random.default_rng(seed).normal(0.0, sigma, layout.n_rev))  # a style offset
    q[:, 7:] = np.clip(q[:, 7:], layout.lower[7:] + 1e-3, layout.upper[7:] - 1e-3)
    return q, batch_positions_mm(fk, q)


def _head_aligned(setup):
    """The perturbed reference translated onto the truth at the head, as the pipeline places it."""
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    q_ref, x_ref = _perturbed(setup)
    head = rig.joints.index("head")
    shift = truth[:, head] - x_ref[:, head]
    q_ref[:, 0:3] += shift / 1000.0
    return q_ref, x_ref + shift[:, None, :]


def test_exact_reference_recovers_the_truth(setup):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    rec = solve_frames(solver, truth_q, truth, truth[:, vis], np.arange(30), 120.0, D)
    assert (rec.status == OK).all()
    assert np.max(np.linalg.norm(rec.positions - truth, axis=2)) < 0.1  # mm, IPOPT tolerance
    np.testing.assert_allclose(rec.q[:, 7:], truth_q[:, 7:], atol=2e-3)


def test_perturbed_reference_lands_visible_within_d_and_improves_hidden(setup):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    q_ref, x_ref = _head_aligned(setup)
    rec = solve_frames(solver, q_ref, x_ref, truth[:, vis], np.arange(30), 120.0, D)
    assert (rec.status == OK).all()
    assert np.nanmax(rec.visible_error_mm) <= D + 1e-3
    # the stored distances are the real ones
    np.testing.assert_allclose(np.linalg.norm(rec.positions[:, vis] - truth[:, vis], axis=2), rec.visible_error_mm,
                               atol=1e-6)
    hid = [rig.joints.index(j) for j in rig.hidden]
    copy = np.linalg.norm(x_ref[:, hid] - truth[:, hid], axis=2).mean()
    ik = np.linalg.norm(rec.positions[:, hid] - truth[:, hid], axis=2).mean()
    assert ik < 0.8 * copy


def test_no_frame_violates_d_unless_flagged(setup):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    q_ref, x_ref = _perturbed(setup, sigma=0.3, seed=11)  # a poor reference: far targets
    rec = solve_frames(solver, q_ref, x_ref, truth[:, vis], np.arange(30), 120.0, 2.0)
    viol = np.nanmax(rec.visible_error_mm, axis=1) > 2.0 + 1e-3
    assert not np.any(viol & ~rec.flagged)
    assert rec.within_bound().sum() >= 28


def test_out_of_reach_target_is_flagged_and_not_clipped(setup):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    tg = truth[:6, vis].copy()
    wr = list(rig.visible).index("right_wrist")
    tg[2:4, wr] += np.array([0.0, -3000.0, 0.0])  # 3 m beyond the arm's reach
    rec = solve_frames(solver, truth_q[:6], truth[:6], tg, np.arange(6), 120.0, D)
    assert rec.status.tolist() == [OK, OK, INFEASIBLE, INFEASIBLE, OK, OK]
    # the re-solve without the bound reports its true distance (> 1 m), nothing clipped to d
    assert np.all(rec.visible_error_mm[2:4, wr] > 1000.0)
    np.testing.assert_allclose(np.linalg.norm(rec.positions[2:4, vis[wr]] - tg[2:4, wr], axis=1),
                               rec.visible_error_mm[2:4, wr], atol=1e-6)
    assert "unbounded" in rec.ipopt_status[2]
    assert rec.count(INFEASIBLE) == 2


def test_missing_visible_joints(setup):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    tg = truth[:5, vis].copy()
    tg[1, 1] = np.nan  # one wrist missing
    tg[3] = np.nan  # every visible joint missing
    rec = solve_frames(solver, truth_q[:5], truth[:5], tg, np.arange(10, 15), 120.0, D)
    assert rec.status.tolist() == [OK, PARTIAL, OK, NO_TARGETS, OK]
    assert np.isnan(rec.positions[3]).all() and np.isnan(rec.q[3]).all()
    assert np.isnan(rec.visible_error_mm[1, 1]) and np.isfinite(rec.visible_error_mm[1, [0, 2, 3, 4]]).all()
    assert np.nanmax(rec.visible_error_mm[1]) <= D + 1e-3
    assert np.isfinite(rec.positions[[0, 1, 2, 4]]).all()
    assert rec.frames.tolist() == [10, 11, 12, 13, 14]


@pytest.mark.parametrize("d", [0.0, -1.0, float("nan")])
def test_d_must_be_positive(setup, d):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    with pytest.raises(InputError, match="d"):
        solve_frames(solver, truth_q[:2], truth[:2], truth[:2, vis], np.arange(2), 120.0, d)


def test_trajectory_mode_is_smoother_and_keeps_the_bound(setup):
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    q_ref, x_ref = _perturbed(setup, sigma=0.05, seed=5)
    noisy = truth[:, vis] + np.random.default_rng(1).normal(0.0, 2.0, truth[:, vis].shape)  # 2 mm marker noise
    pf = solve_frames(solver, q_ref, x_ref, noisy, np.arange(30), 120.0, D)
    tr = solve_trajectory(TrajectorySolver(solver, window=12), q_ref, x_ref, noisy, np.arange(30), 120.0, D, overlap=4)
    assert tr.mode == "trajectory" and tr.n_frames == 30
    assert (tr.status == OK).all()
    assert np.nanmax(tr.visible_error_mm) <= D + 1e-3
    acc = lambda p: np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=2).mean()  # noqa: E731
    assert acc(tr.positions) < 0.95 * acc(pf.positions)
    hid = [rig.joints.index(j) for j in rig.hidden]
    err = lambda p: np.linalg.norm(p[:, hid] - truth[:, hid], axis=2).mean()  # noqa: E731
    assert err(tr.positions) < 1.05 * err(pf.positions)


def test_x_from_q_relative_root_angles_match_scipy():
    """The closed-form δ of ``FrameModel.x_from_q`` equals scipy's XYZ angles of R(r_ref)ᵀ R(r)."""
    from scipy.spatial.transform import Rotation

    from wasou_ik.ik.problem import _rel_euler_xyz

    rng = np.random.default_rng(11)
    for _ in range(200):
        a = Rotation.random(random_state=rng)
        b = a * Rotation.from_euler("XYZ", rng.uniform(-1.2, 1.2, 3))
        np.testing.assert_allclose(_rel_euler_xyz(a.as_quat(), b.as_quat()), (a.inv() * b).as_euler("XYZ"),
                                   atol=1e-9)


def test_the_solver_seam_chooses_by_name_and_returns_typed_frames(setup):
    """Every solver of the seam answers the same IKProblem with one FrameSolution per frame; the
    exact reference pose is a solution, so each lands on the truth (COBYLA within its tolerance)."""
    from wasou_ik.ik.solver import SOLVERS, FrameSolution, IKProblem, make_solver

    actor, fk, layout, rig, _solver, truth_q, truth, vis = setup
    problem = IKProblem(truth_q[:4], truth[:4], truth[:4, vis], np.arange(10, 14), 120.0, D)
    assert SOLVERS == ("frame", "trajectory", "cobyla")
    for name, tol in (("frame", 0.1), ("trajectory", 0.1), ("cobyla", D)):
        s = make_solver(name, fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig), window=4, overlap=1)
        sols = s.solve(problem)
        assert len(sols) == 4 and all(isinstance(r, FrameSolution) for r in sols)
        rec = s.reconstruct(problem)
        assert rec.mode == name and rec.frames.tolist() == [10, 11, 12, 13]
        assert (rec.status == OK).all(), name
        assert np.nanmax(rec.visible_error_mm) <= D + 1e-3, name
        assert np.max(np.linalg.norm(rec.positions[:, vis] - truth[:4, vis], axis=2)) < tol, name
    with pytest.raises(InputError, match="solver"):
        make_solver("lbfgs", fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))


def test_within_d_is_one_rule():
    from wasou_ik.ik.result import BOUND_TOL_MM, within_d

    err = np.array([[1.0, 5.0], [1.0, 5.0 + BOUND_TOL_MM / 2], [1.0, 5.0 + 2 * BOUND_TOL_MM], [np.nan, 4.0],
                    [np.nan, np.nan]])
    assert within_d(err, 5.0).tolist() == [True, True, False, True, False]


def test_predictor_solution_is_ipopts_and_an_active_bound_goes_to_ipopt(setup):
    """A frame the Levenberg-Marquardt predictor solves (bound inactive) skips IPOPT; its answer is
    the optimum IPOPT finds on the same NLP at a tight tolerance (``lm_tol = 0``: IPOPT on every
    frame): same objective to 1e-6, joints as close to it as the shipped IPOPT's. A frame whose
    least-squares optimum leaves a visible joint beyond d must be IPOPT's and end within d."""
    from wasou_ik.ik.per_frame import PREDICTOR_STATUS, IpoptSettings

    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    q_ref, x_ref = _head_aligned(setup)
    w = PostureWeights.for_rig(rig)
    every = FrameSolver(fk, layout, rig.joints, rig.visible, w, IpoptSettings(lm_iterations=6, lm_tol=0.0))
    tight = FrameSolver(fk, layout, rig.joints, rig.visible, w,
                        IpoptSettings(lm_iterations=6, lm_tol=0.0, tol=1e-10, acceptable_tol=1e-9))
    m = solver.model

    def objective(rec, i):
        p, _ = m.pack(q_ref[i], x_ref[i], truth[i, vis])
        r, _ = solver._residuals(m.x_from_q(rec.q[i], q_ref[i]), p)
        return float(r @ r)

    for d in (D, 0.3):  # 0.3 mm: the posture term holds most frames' optimum beyond the bound
        fast, ipopt, exact = (solve_frames(s, q_ref, x_ref, truth[:, vis], np.arange(30), 120.0, d)
                              for s in (solver, every, tight))
        by_predictor = np.array([s == PREDICTOR_STATUS for s in fast.ipopt_status])
        assert not any(s == PREDICTOR_STATUS for s in ipopt.ipopt_status + exact.ipopt_status)
        assert (fast.status == OK).all() and (exact.status == OK).all()
        assert np.nanmax(fast.visible_error_mm) <= d + 1e-3
        assert np.all(fast.iterations[by_predictor] == 0)
        for i in np.flatnonzero(by_predictor):
            assert objective(fast, i) <= objective(exact, i) * (1 + 1e-6)
        dist = np.linalg.norm(fast.positions - exact.positions, axis=2)
        assert dist.max() < 0.15  # mm
        assert dist.max() <= np.linalg.norm(ipopt.positions - exact.positions, axis=2).max() + 0.01
        if d == D:
            assert by_predictor.mean() >= 0.8
        else:  # the bound is active on most frames: IPOPT there
            active = np.nanmax(exact.visible_error_mm, axis=1) > d - 1e-3
            assert active.sum() >= 10 and not np.any(by_predictor & active)


def test_predictor_normal_matrix_is_jtj(setup):
    """The predictor's ``JᵀJ`` (one-nonzero rows added on the diagonal) equals the dense product."""
    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    m = solver.model
    p, _ = m.pack(truth_q[3], truth[3], truth[3, vis] + 7.0)
    x = solver.reference_x(truth_q[3]) + np.random.default_rng(5).normal(0.0, 0.05, m.nx)
    _, jac = solver._residuals(x, p)
    assert len(solver._multi_rows) < jac.shape[0]  # some rows do take the short cut
    np.testing.assert_allclose(solver._normal_matrix(jac), jac.T @ jac, rtol=1e-12, atol=1e-9)


def test_bound_constraint_is_in_the_visible_terms_sigma_units(setup):
    """``g_j = m_j e_j² / σ²`` (σ = BOUND_UNIT_MM = 10 mm), its upper bound ``m_j d² / σ²``."""
    from wasou_ik.ik.problem import BOUND_UNIT_MM

    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    m = solver.model
    assert BOUND_UNIT_MM == 10.0
    tg = truth[0, vis].copy()
    tg[0] += [3.0, 4.0, 0.0]  # the first visible joint 5 mm off its target
    p, present = m.pack(truth_q[0], truth[0], tg)
    g = np.array(m.terms(m.x_from_q(truth_q[0], truth_q[0]), p)[1]).ravel()
    assert g[0] == pytest.approx(25.0 / 100.0, rel=1e-9)
    assert np.abs(g[1:]).max() < 1e-12
    ub = m.upper_g(np.array([1.0, 0.5, 1.0]), np.array([5.0, 5.0, np.inf]), np.array([True, True, False]))
    assert ub[:2] == pytest.approx([0.25, 0.125]) and ub[2] == np.inf


def test_previous_pose_outside_the_new_chart_starts_from_the_reference(setup, monkeypatch):
    """A reference whose root turns by more than DELTA_BOUND (1.2 rad) between two frames: the
    previous pose is not representable (its δ would be clipped), so that frame starts from the
    reference (``x0=None``); the other frames stay warm-started."""
    from wasou_ik.ik.solution import IKProblem

    actor, fk, layout, rig, solver, truth_q, truth, vis = setup
    m = solver.model

    def yawed(q, phi):
        out = q.copy()
        out[3:7] = [0.0, 0.0, np.sin(phi / 2), np.cos(phi / 2)]
        return out

    base = yawed(truth_q[0], 0.0)
    assert m.in_chart(yawed(base, 1.1), base) and m.in_chart(yawed(base, -1.19), base)
    assert not m.in_chart(yawed(base, 1.3), base) and not m.in_chart(yawed(base, -2.3), base)
    # clipped: the x of an out-of-chart pose is another pose, 1.3 - 1.2 = 0.1 rad of yaw off
    x = m.x_from_q(yawed(base, 1.3), base)
    assert x[5] == pytest.approx(1.2)

    # the actor (and its reference) turns by 2.3 rad between frames 1 and 2
    q_ref = np.array([yawed(q, 0.0 if i < 2 else 2.3) for i, q in enumerate(truth_q[:4])])
    x_ref = batch_positions_mm(fk, q_ref)
    tg = x_ref[:, vis]
    starts = []
    orig = type(solver).solve_frame

    def spy(self, q_ref_i, x_ref_i, targets, d, x0=None, *args, **kw):
        starts.append(x0)
        return orig(self, q_ref_i, x_ref_i, targets, d, x0, *args, **kw)

    monkeypatch.setattr(type(solver), "solve_frame", spy)
    sols = solver.solve(IKProblem(q_ref, x_ref, tg, np.arange(4), 120.0, D))
    assert [s is None for s in starts] == [True, False, True, False]
    assert all(s.status == OK for s in sols)
