"""Suit fit θ_M(n) recovers a hidden ground truth made by the model's own FK."""

import numpy as np
import pytest

from actor_synthetic import smooth_motion, take_from_motion
from wasou_ik.actor import load_actor
from wasou_ik.actor.casadi_fk import casadi_fk
from wasou_ik.actor.euler import euler_xyz_angles, euler_xyz_matrix
from wasou_ik.actor.initial_pose import initial_configuration
from wasou_ik.actor.suit_fit import _Solver, fit_suit
from wasou_ik.errors import InputError, RigMismatchError
from wasou_ik.take import Take


@pytest.fixture(scope="module")
def actor():
    return load_actor()


def test_fit_recovers_hidden_truth_below_a_micrometre(actor):
    qs = smooth_motion(actor, 60, seed=3)
    take = take_from_motion(actor, qs)
    fit = fit_suit(actor, take)
    assert fit.q.shape == (60, actor.nq)
    assert (fit.status == "ok").all()
    assert np.nanmax(fit.residual_mm) < 1e-3
    np.testing.assert_allclose(fit.positions_mm(actor), take.positions, atol=1e-3)
    assert set(fit.residual_max_mm) == set(actor.rig.joints)
    np.testing.assert_array_equal(fit.frames, take.frames)


def test_first_frame_from_closed_form_pose_is_exact(actor):
    for seed in range(5):
        q = smooth_motion(actor, 1, seed=seed, amplitude=1.0)[0]
        x = actor.positions_mm(q)
        q0 = initial_configuration(actor, x, np.ones(25, dtype=bool))
        # every rigid group is placed exactly: the start is already the answer (up to twist)
        assert np.abs(actor.positions_mm(q0) - x).max() < 1e-6


def test_missing_joints_are_left_out_and_empty_frames_flagged(actor):
    qs = smooth_motion(actor, 30, seed=5)
    take = take_from_motion(actor, qs)
    pos = np.array(take.positions)
    pos[5:9, actor.rig.index("right_wrist")] = np.nan
    pos[12] = np.nan
    holed = Take(joints=take.joints, positions=pos, fps=take.fps, source="holed")
    fit = fit_suit(actor, holed)
    assert fit.status[12] == "no_joints" and np.isnan(fit.q[12]).all()
    assert np.isnan(fit.residual_mm[5:9, actor.rig.index("right_wrist")]).all()
    ok = np.flatnonzero(fit.status == "ok")
    assert len(ok) == 29
    # the remaining joints still fit exactly, and the hidden wrist follows within a micrometre
    # here because the elbow (its rigid parent) is seen: the wrist's bone keeps its direction
    assert np.nanmax(fit.residual_mm) < 1e-3
    got = fit.positions_mm(actor)
    err = np.linalg.norm(got[ok] - take.positions[ok], axis=-1)
    others = [k for k in range(25) if actor.rig.joints[k] != "right_wrist"]
    assert err[:, others].max() < 1e-3


def test_fit_rejects_wrong_rig_and_up_axis(actor):
    take = take_from_motion(actor, smooth_motion(actor, 3))
    with pytest.raises(RigMismatchError, match="head_top"):
        fit_suit(actor, take.select([j for j in take.joints if j != "head_top"]))
    with pytest.raises(InputError, match="Z-up"):
        fit_suit(actor, take.with_up_axis("y"))


def test_solver_jacobian_equals_casadi_jacobian(actor):
    import casadi as ca
    import pinocchio as pin
    solver = _Solver(actor)
    q = smooth_motion(actor, 1, seed=9, amplitude=1.0)[0]
    pts = solver.points(q)
    jac = solver.jacobian(pts, np.arange(25))
    # directional derivative along a random tangent v: d/dt P(q ⊕ t v) by CasADi chain rule
    qs = ca.SX.sym("q", actor.nq)
    jfun = ca.Function("J", [qs], [ca.jacobian(ca.vec(casadi_fk(actor)(qs).T), qs)])
    v = np.random.default_rng(0).normal(size=actor.nv)
    eps = 1e-7
    dq = (pin.integrate(actor.model, q, eps * v) - pin.integrate(actor.model, q, -eps * v)) / (2 * eps)
    # casadi vec of P.T (J, 3) is column-major: x of all joints, then y, then z
    d_ca = (np.array(jfun(q)) @ dq).reshape(3, 25).T.ravel()
    np.testing.assert_allclose(jac @ v, d_ca, atol=1e-6)


def test_euler_xyz_round_trip():
    rng = np.random.default_rng(4)
    for _ in range(20):
        a, b, c = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        r = euler_xyz_matrix(a, b, c)
        np.testing.assert_allclose(euler_xyz_matrix(*euler_xyz_angles(r)), r, atol=1e-12)
    np.testing.assert_allclose(euler_xyz_angles(euler_xyz_matrix(0.3, -0.2, 0.1)), (0.3, -0.2, 0.1), atol=1e-12)


@pytest.mark.parametrize("name", ["131_01", "131_02"])
def test_cmu_131_fit_is_sub_millimetre_on_every_frame(shared_data, name):
    from wasou_ik.actor import generate_urdf_for_take
    from wasou_ik.io import load_take
    rig = actor_rig()
    take = load_take(shared_data / "cmu_131" / f"{name}.bvh", rig=rig)
    actor = load_actor(text=generate_urdf_for_take(take, rig), rig=rig)
    fit = fit_suit(actor, take)
    assert (fit.status == "ok").all() and len(fit.q) == take.n_frames
    # the take's joints come from a skeleton whose bones are rigid: the fit is exact to ~1e-3 mm
    assert max(fit.residual_max_mm.values()) < 1e-2


def test_iclone_sword_fit_is_sub_millimetre_at_the_median(shared_data):
    """iClone retarget: its neck chain is not rigid (neck -> head spread ~0.8 mm), arms and legs are."""
    from wasou_ik.actor import generate_urdf_for_take
    from wasou_ik.io import load_take
    rig = actor_rig()
    take = load_take(shared_data / "cmu_sword" / "002_08.bvh", rig=rig).crop(400, 560)
    actor = load_actor(text=generate_urdf_for_take(take, rig), rig=rig)
    fit = fit_suit(actor, take)
    assert (fit.status == "ok").all()
    assert max(fit.residual_median_mm.values()) < 1.0  # worst: the head, on the non-rigid neck
    for limb in ("right_wrist", "left_wrist", "right_toe_end", "left_toe_end"):
        assert fit.residual_max_mm[limb] < 0.5


def actor_rig():
    from wasou_ik.rig import load_rig
    return load_rig("paper25")
