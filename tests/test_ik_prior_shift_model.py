"""The prior term's common offset (a filled head) in the IK's frame model: built only when asked for.

Known answers on the toy actor: the plain model ignores ``γ`` bit for bit; the shared model's
objective differs from the plain one by exactly ``W‖t‖² − W‖t‖²/(1 + Wγ)`` when every prior mean
is off by one offset ``t`` (:func:`wasou_ik.ik.prior_term.prior_residuals`); with a large ``γ`` a
common shift of the means no longer moves the solution; a solver built without the offset refuses
a problem that has one.
"""

import numpy as np
import pytest

from ik_toy import toy_take
from wasou_ik.ik.per_frame import FrameSolver
from wasou_ik.ik.posture import PostureWeights
from wasou_ik.ik.problem import FrameModel
from wasou_ik.ik.solution import IKProblem
from wasou_ik.ik.solver import make_solver

D = 5.0


@pytest.fixture(scope="module")
def toy():
    t = toy_take(12, 5)
    return t.actor, t.fk, t.rig, t.layout, t.q, t.x, t.vis, t.hid


def test_plain_model_ignores_gamma_and_shared_model_absorbs_a_common_offset(toy):
    actor, fk, rig, layout, q, x, vis, hid = toy
    w = PostureWeights.for_rig(rig)
    plain = FrameModel(fk, layout, rig.joints, rig.visible, w)
    shared = FrameModel(fk, layout, rig.joints, rig.visible, w, shared_shift=True)
    t = np.array([12.0, -5.0, 3.0])
    mu = x[0, hid] - t  # every mean off by the same offset
    inv_s = np.full(len(hid), 1 / 20.0)
    x0 = np.concatenate([q[0, 0:3], np.zeros(3), q[0, 7:]])  # the reference pose itself
    f = {}
    for name, m in (("plain", plain), ("shared", shared)):
        for gamma in (0.0, 50.0):
            p, _ = m.pack(q[0], x[0], x[0, vis], mu, inv_s, prior_shift_var=gamma)
            f[name, gamma] = float(m.terms(x0, p)[0])
    assert f["plain", 50.0] == f["plain", 0.0]  # γ is ignored, to the bit
    assert f["shared", 0.0] == pytest.approx(f["plain", 0.0], rel=1e-12)
    big_w = float((inv_s**2).sum())
    q_plain = big_w * t @ t
    assert f["plain", 0.0] == pytest.approx(q_plain, rel=1e-9)  # at the reference only the prior term is non-zero
    assert f["plain", 0.0] - f["shared", 50.0] == pytest.approx(q_plain - q_plain / (1 + big_w * 50.0), rel=1e-9)


def test_a_large_gamma_makes_the_solution_blind_to_a_common_shift_of_the_means(toy):
    actor, fk, rig, layout, q, x, vis, hid = toy
    w = PostureWeights.for_rig(rig)
    rng = np.random.default_rng(2)
    mu = x[:, hid] + rng.normal(0.0, 15.0, (len(q), len(hid), 3))  # a prior that pulls the hidden joints
    inv_s = np.full((len(q), len(hid)), 1 / 10.0)
    shift = np.array([40.0, 0.0, -20.0])
    frames = np.arange(len(q))

    def solve(means, gamma):
        prob = IKProblem(q, x, x[:, vis], frames, 60.0, D, prior_mm=means, prior_inv_s=inv_s,
                         prior_shift_var=np.full(len(q), gamma))
        return make_solver("frame", fk, layout, rig.joints, rig.visible, w,
                           shared_prior_shift=prob.has_prior_shift()).reconstruct(prob)

    a, b = solve(mu, 1e8), solve(mu + shift, 1e8)
    assert np.abs(a.positions - b.positions).max() < 0.5  # the common 45 mm shift is absorbed
    c, d = solve(mu, 0.0), solve(mu + shift, 0.0)
    assert np.abs(c.positions[:, hid] - d.positions[:, hid]).max() > 5.0  # without the offset it pulls
    assert np.nanmax(b.visible_error_mm) <= D + 1e-3


def test_a_solver_without_the_offset_refuses_a_problem_with_one(toy):
    actor, fk, rig, layout, q, x, vis, hid = toy
    solver = FrameSolver(fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
    prob = IKProblem(q, x, x[:, vis], np.arange(len(q)), 60.0, D, prior_mm=x[:, hid],
                     prior_inv_s=np.full((len(q), len(hid)), 0.1), prior_shift_var=np.r_[0.0, 25.0, np.zeros(len(q) - 2)])
    assert prob.has_prior_shift()
    with pytest.raises(ValueError, match="shared_prior_shift"):
        solver.reconstruct(prob)
    none = IKProblem(q, x, x[:, vis], np.arange(len(q)), 60.0, D, prior_shift_var=np.zeros(len(q)))
    assert not none.has_prior_shift()
