"""The paper's IK solver (§7.2), behind the seam of :mod:`.solver` as ``"cobyla"``.

``scipy.optimize.minimize(method="COBYLA")`` on the paper's objective and constraint,

.. math::

    \\min_x \\sum_{j ∈ J'} ‖X^m_j(x) − X^c_j‖ \\quad s.t. \\quad d − ‖X^m_j(x) − X^c_j‖ ≥ 0,

over the same unknowns ``x = (t, δ, θ)`` as the IPOPT problem, started at the reference pose,
with no posture term (the paper relies on the start point). A gap-filled target is soft, as in
the other solvers (:func:`.solution.target_weights`): weight ``m_j`` on its distance, no bound. Derivative-free, so it takes seconds
per frame: the evaluation runs it on a sample of frames (:mod:`wasou_ik.evaluation.baselines`).
A frame where COBYLA reports no success is ``solver_failed``.
"""

from __future__ import annotations

import time
import casadi as ca
import numpy as np
from scipy.optimize import Bounds, minimize

from .problem import FrameModel
from .result import FILLED, NO_TARGETS, OK, PARTIAL, SOLVER_FAILED, Reconstruction
from .solution import FrameSolution, IKProblem, assemble


class CobylaSolver:
    """COBYLA per frame from the reference pose (no warm start: the paper's setting)."""

    name = "cobyla"

    def __init__(self, model: FrameModel, fk: ca.Function, maxiter: int = 20000, rhobeg: float = 0.05,
                 tol: float = 1e-6) -> None:
        self.model, self.fk = model, fk
        self.joints, self.visible = tuple(model.joints), tuple(model.visible)
        self.maxiter, self.rhobeg, self.tol = maxiter, rhobeg, tol
        x = ca.SX.sym("x", model.nx)
        p = ca.SX.sym("p", model.np_)
        self._dist = ca.Function("dist", [x, p], [model.terms(x, p)[2]]).expand()

    def solve(self, problem: IKProblem) -> list[FrameSolution]:
        """Every frame of ``problem``, independently."""
        return [self._frame(problem, i) for i in range(problem.n_frames)]

    def reconstruct(self, problem: IKProblem) -> Reconstruction:
        """:meth:`solve` assembled into a :class:`Reconstruction`."""
        return assemble(self, problem, self.solve(problem), self.model.layout.nq)

    def _frame(self, problem: IKProblem, i: int) -> FrameSolution:
        model, d_mm = self.model, problem.d_mm
        q_ref = problem.q_ref[i]
        weight, bound = problem.target_weights(i)  # filled targets: soft, no bound (solution.target_weights)
        par, present = model.pack(q_ref, problem.x_ref_mm[i], problem.targets_mm[i])
        bounded = np.isfinite(bound)[present]
        w = weight[present]
        if not present.any():
            return FrameSolution(q=np.full(model.layout.nq, np.nan), status=NO_TARGETS,
                                 error_mm=np.full(len(self.visible), np.nan))
        lo, hi = model.lbx, model.ubx
        x0 = np.clip(np.concatenate([q_ref[0:3], np.zeros(3), q_ref[7:]]), lo, hi)

        def e(xv: np.ndarray) -> np.ndarray:
            return np.array(self._dist(xv, par)).ravel()[present]

        cons = [{"type": "ineq", "fun": lambda xv: d_mm - e(xv)[bounded]}] if bounded.any() else []
        t0 = time.perf_counter()
        res = minimize(lambda xv: float(np.sum(w * e(xv))), x0, method="COBYLA", constraints=cons,
                       bounds=Bounds(lo, hi), options={"maxiter": self.maxiter, "rhobeg": self.rhobeg, "tol": self.tol})
        secs = time.perf_counter() - t0
        xs = np.asarray(res.x, float)
        ev = np.where(present, np.array(self._dist(xs, par)).ravel(), np.nan)
        filled = problem.filled_row(i)
        status = (PARTIAL if not present.all() else FILLED if filled is not None and filled.any() else OK) \
            if res.success else SOLVER_FAILED
        return FrameSolution(q=model.q_from_x(xs, q_ref), status=status, error_mm=ev,
                             ipopt_status=f"cobyla:{getattr(res, 'status', '')}",
                             iterations=int(getattr(res, "nfev", 0)), seconds=secs, x=xs)
