"""Per-frame IK: one IPOPT solve per kimono frame, warm-started from the previous frame.

For every frame ``n`` the parametric NLP of :mod:`.problem` is solved with the frame's reference
pose and targets. The start point is the previous frame's solution re-expressed relative to the
new reference (``x_0 = x(q_{n−1}; q_ref(n))``); the first frame, frames after a gap and frames
whose previous pose lies outside the new reference's ``δ`` box start at the reference itself
(``t = t_ref, δ = 0, θ = θ_ref``).

**Start point outside the chart.** ``δ`` is bounded (``|δ_i| ≤ 1.2`` rad,
:data:`.problem.DELTA_BOUND`), so when the reference's root turns by more between two frames (the
matched suit frame jumps: dance frame 303 → 304, the reference root turned by (0.77, −0.91, −2.30)
rad while the targets moved 42 mm) ``x(q_{n−1}; q_ref(n))`` clips ``δ`` and is another pose, its
visible joints 0.24-0.91 m off their targets. The predictor's 30 steps then stopped in a region of
negative curvature (least eigenvalue of the exact Hessian −29), IPOPT hit its 300 iterations and
the retry from the reference solved the frame in 9. :meth:`.problem.FrameModel.in_chart` detects
it and the frame starts from the reference (dance: 309 → 15 iterations with the bound in σ² units
of :mod:`.problem`, the retry's solution; the walk has one such frame, 170: 6 → 4).

Honest infeasibility (issue 5): IPOPT's ``return_status`` is kept for every frame. A frame whose
solve does not end with every present visible joint within ``d`` (checked on the returned
point, not trusted from the status) is solved again with every bound lifted, and flagged
``infeasible``; its true distances are reported. Frames with some visible joints missing are
solved on the others and flagged ``partial``; frames with none get NaN and ``no_targets``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass
from typing import Callable, Iterator

import casadi as ca
import numpy as np
from scipy.linalg import lapack

from .buffered import BufferedFunction
from .layout import QLayout
from .posture import PostureWeights
from .problem import BOUND_UNIT_MM, FrameModel
from .result import FILLED, INFEASIBLE, NO_TARGETS, OK, PARTIAL, SOLVER_FAILED, Reconstruction, within_d
from .solution import FrameSolution, IKProblem, assemble, check_d, target_weights

log = logging.getLogger(__name__)

#: Levenberg-Marquardt iterations of the retry from the reference.
RETRY_LM_ITERATIONS = 40

#: ``FrameSolution.ipopt_status`` of a frame solved by the predictor alone (no IPOPT call).
PREDICTOR_STATUS = "predictor"


@dataclass(frozen=True)
class IpoptSettings:
    """IPOPT options used by the IK (tuned for ~60 unknowns started near the optimum; bench_ik.py).

    ``mu_init`` is small because the start point (previous frame + Levenberg-Marquardt predictor)
    is already close to the solution: a large initial barrier would first push the iterate away.
    ``lm_iterations`` bounds the predictor (0 disables it: IPOPT then starts from the warm start),
    ``lm_tol`` is its convergence test (:meth:`FrameSolver.predict`; 0: never converged, so IPOPT
    runs on every frame). A frame whose predictor converges with the bound inactive needs no
    IPOPT call (issue 10): an IPOPT solve costs about 2 ms whatever its iterations (per-solve
    set-up, MUMPS, a 68 000-instruction Hessian per iteration), a Gauss-Newton step about 0.1 ms.
    30 steps at ``lm_tol`` 1e-8 solve 70-93 % of the frames of the five shared pairs without
    IPOPT, the returned joints within 0.3 mm of IPOPT's (occluded MPJPE within 0.12 mm, all five;
    ``scripts/bench_ik.py`` prints the per-frame median against IPOPT on every frame in the same
    run). ``lm_tol`` 1e-7 was faster still but moved joints by up to 0.4 mm; 1e-9 was slower.
    Before: 6 steps rather than 2 (issue 10) saved IPOPT iterations on every shared pair (mean per
    frame, matched / fused IK: walk 5.2 / 4.6 → 4.1 / 3.9, sword 6.3 / 9.2 → 4.2 / 5.3, dribble
    23.3 / 12.1 → 6.2 / 4.3; occluded MPJPE within 0.1 mm, dance 72.2 → 71.2).
    ``max_soc = 0`` (no second-order corrections) cuts the slow tail (sword, 300 frames: p90
    34 → 7 ms, median unchanged). ``acceptable_iter = 1`` (stop at the first acceptable iterate)
    saved one iteration of four (about 8 %) but left 0.15 mm on an exact start: rejected. Measured with
    ``scripts/bench_ik.py``; CasADi ``jit`` with the system gcc was tried and rejected: 66 s of
    compilation per actor for 15 % per frame.

    The constraint tolerances are in the bound's σ² units (:data:`.problem.BOUND_UNIT_MM`): 10⁻⁴ and
    10⁻² mm², as when the bound was written in mm². Writing it in σ² units and starting a frame whose
    previous pose is outside the new chart from the reference (module docstring) took the mean IPOPT
    iterations per frame of ``evaluate``'s fused IK from walk / sword / dance / dribble / slow walk
    0.496 / 0.857 / 2.874 / 0.277 / 0.267 to 0.495 / 0.304 / 1.892 / 0.277 / 0.267, the most per
    frame from 12 / 302 / 309 / 5 / 6 to 12 / 16 / 71 / 5 / 6 (no frame reaches ``max_iter``, no
    retry; the captured problems re-solved frame by frame alternately, same run), every returned
    ``q`` within 10⁻⁶ of before. Rejected, on sword frame 210 / dance frame 304 from the same start:
    ``mu_init`` 10⁻⁴ (300 / 86 iterations), ``mu_strategy`` adaptive (77 / 85),
    ``nlp_scaling_method`` none (300 / 103), ``constr_mult_init_max`` 1000 (78 / 39); the bound in
    ``d²`` units does the same as σ² (16 / 33) but would tie the NLP to one ``d``.
    """

    tol: float = 1e-5
    acceptable_tol: float = 1e-3
    max_iter: int = 300
    constr_viol_tol: float = 1e-4 / BOUND_UNIT_MM**2
    mu_init: float = 1e-6
    mu_strategy: str = "monotone"
    linear_solver: str = "mumps"
    lm_iterations: int = 30
    lm_tol: float = 1e-8
    bound_push: float = 1e-8
    constr_mult_init_max: float = 0.0
    max_soc: int = 0
    acceptable_iter: int = 15
    acceptable_constr_viol_tol: float = 1e-2 / BOUND_UNIT_MM**2

    @classmethod
    def untuned(cls) -> "IpoptSettings":
        """IPOPT's own defaults (``mu_init`` 0.1, ``tol`` 1e-8, bound push 1 %) and no predictor:
        the baseline that ``scripts/bench_ik.py`` measures the tuned settings against."""
        return cls(tol=1e-8, acceptable_tol=1e-6, max_iter=3000, constr_viol_tol=1e-4, mu_init=0.1,
                   mu_strategy="monotone", lm_iterations=0, bound_push=1e-2, constr_mult_init_max=1000.0,
                   max_soc=4, acceptable_iter=15, acceptable_constr_viol_tol=1e-2)

    def options(self, mu_init: float | None = None) -> dict:
        """The ``nlpsol`` options dict."""
        ipopt = {
            "print_level": 0, "sb": "yes", "tol": self.tol, "acceptable_tol": self.acceptable_tol,
            "max_iter": self.max_iter, "constr_viol_tol": self.constr_viol_tol,
            "mu_strategy": self.mu_strategy, "hessian_approximation": "exact",
            "linear_solver": self.linear_solver, "mu_init": self.mu_init if mu_init is None else mu_init,
            "constr_mult_init_max": self.constr_mult_init_max, "max_soc": self.max_soc,
            "acceptable_iter": self.acceptable_iter, "acceptable_constr_viol_tol": self.acceptable_constr_viol_tol,
            # the start point is trusted: do not push it 1 % into the interior of the bounds
            "bound_push": self.bound_push, "bound_frac": self.bound_push,
        }
        return {"ipopt": ipopt, "print_time": False, "expand": True, "error_on_fail": False}


def damped_step(h: np.ndarray, grad: np.ndarray, lam: float) -> np.ndarray | None:
    """The Levenberg-Marquardt step ``s = −(JᵀJ + λ (diag JᵀJ + 10⁻⁹ I))⁻¹ g`` (``h = JᵀJ``,
    ``g = Jᵀr = ½ ∇f``), or ``None`` if that matrix is not numerically positive definite.

    Only the upper triangle of ``h`` is read, and ``h`` is not modified. By Cholesky (LAPACK
    ``dposv``: about half the time of ``numpy.linalg.solve`` at this size).
    """
    a = h.copy()
    d = np.diag_indices(len(grad))
    a[d] += lam * (np.abs(a[d]) + 1e-9)
    _, step, info = lapack.dposv(a, -grad, lower=0, overwrite_a=1, overwrite_b=0)
    return step if info == 0 else None


def require_shift_model(model: FrameModel, problem: IKProblem) -> None:
    """Raise ``ValueError`` when ``problem`` has a prior offset (``γ > 0``) that ``model``'s plain
    prior term would ignore (build the solver with ``shared_prior_shift``)."""
    if problem.has_prior_shift() and not model.shared_shift:
        raise ValueError("the problem's prior has a common offset (a filled head, gamma > 0) but the solver was "
                         "built without shared_prior_shift: make_solver(..., shared_prior_shift=True)")


class FrameSolver:
    """The per-frame NLP compiled once, solved for many frames (solver ``"frame"`` of :mod:`.solver`).

    Each solve: (1) a Levenberg-Marquardt predictor on ``f = ‖r‖²`` over the variable bounds
    from the warm start (:meth:`predict`), Gauss-Newton steps of about 0.1 ms each; (2) if it
    converged to a stationary point of ``f`` on the box and every bounded visible joint is within
    its ``d`` there, that point is the NLP's solution (the bound is inactive, so its KKT
    conditions are those of the box-constrained least squares): no IPOPT call, status
    ``ipopt_status = "predictor"``, ``iterations = 0``; (3) otherwise IPOPT on the full NLP with
    the hard bound, exact Hessian, small initial barrier, from the predictor's point; (4) if the
    returned point violates the bound: a longer predictor run from the reference and IPOPT again
    (``retry:``); (5) if still violated, IPOPT from the reference itself (``retry_ref:``): where
    the bound is active the predictor's point is the unbounded optimum, and a predictor run from
    the reference often ends at that same point, so both IPOPT runs start where the bound is
    violated (the demo, ``wasou-ik demo --seed 0``, frame 57: the predictor's point 15.3 mm off
    one target against d = 5, IPOPT's restoration phase failed from it twice, while from the
    reference it solved the frame within d in 15 iterations); (6) if still violated: IPOPT
    without the bound from the best point, flagged ``infeasible`` (``solver_failed`` if that fails
    too). The bound is always checked on the returned point.

    ``weights`` are the posture term's (:meth:`PostureWeights.for_rig` for the rig's own).

    :meth:`solve` runs the frames in order, each warm-started from the previous solution;
    ``progress(done)`` is called after every frame.
    """

    name = "frame"

    def __init__(self, fk: ca.Function, layout: QLayout, joints: tuple[str, ...], visible: tuple[str, ...],
                 weights: PostureWeights, settings: IpoptSettings | None = None,
                 progress: Callable[[int], None] | None = None, warm_start: bool = True,
                 shared_prior_shift: bool = False) -> None:
        self.fk = fk
        self.joints, self.visible = tuple(joints), tuple(visible)
        self.progress, self.warm_start = progress, warm_start
        self.model = FrameModel(fk, layout, joints, visible, weights, shared_shift=shared_prior_shift)
        self.settings = settings or IpoptSettings()
        x = ca.SX.sym("x", self.model.nx)
        p = ca.SX.sym("p", self.model.np_)
        f, g, e = self.model.terms(x, p)
        nlp = {"x": x, "p": p, "f": f, "g": g}
        self.solver = ca.nlpsol("ik", "ipopt", nlp, self.settings.options())
        self.dist = ca.Function("dist", [x, p], [e])
        self.res_jac = self.model.residuals.expand()
        sp = self.res_jac.sparsity_out(1)
        self._jac_shape = (sp.size1(), sp.size2())
        self._jac_rc = (np.array(sp.row(), dtype=np.int64), np.array(sp.get_col(), dtype=np.int64))
        # rows of J with one structural nonzero (the angle residuals) add only to the diagonal of JᵀJ
        per_row = np.bincount(self._jac_rc[0], minlength=self._jac_shape[0])
        self._multi_rows = np.flatnonzero(per_row != 1)
        one = per_row[self._jac_rc[0]] == 1
        self._one_rc = (self._jac_rc[0][one], self._jac_rc[1][one])
        # buffered calls (buffered.py): no DM conversion per call
        self._res_jac_buf = BufferedFunction(self.res_jac)
        self._dist_buf = BufferedFunction(self.dist)
        self._q_buf = BufferedFunction(self.model.q_of_x)
        self._solver_bufs: dict[int, BufferedFunction] = {}

    def _residuals(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``r(x)`` and its dense Jacobian (scattered from the sparse nonzeros: much faster than a dense DM)."""
        r, jac = self._res_jac_buf.call(x, p)
        dense = np.zeros(self._jac_shape)
        dense[self._jac_rc] = jac
        return r.copy(), dense

    def _normal_matrix(self, jac: np.ndarray) -> np.ndarray:
        """``JᵀJ``: the rows with one nonzero go straight onto the diagonal (half the product's work)."""
        jm = jac[self._multi_rows]
        jtj = jm.T @ jm
        d = jtj.reshape(-1)[:: len(jtj) + 1]  # view of the diagonal
        np.add.at(d, self._one_rc[1], jac[self._one_rc] ** 2)
        return jtj

    def reference_x(self, q_ref: np.ndarray) -> np.ndarray:
        """Unknowns of the reference pose itself (``t = t_ref``, ``δ = 0``, ``θ = θ_ref``)."""
        x0 = np.concatenate([q_ref[0:3], np.zeros(3), q_ref[7:]])
        return np.clip(x0, self.model.lbx, self.model.ubx)

    def predict(self, x0: np.ndarray, p: np.ndarray, iterations: int | None = None) -> tuple[np.ndarray, bool]:
        """Levenberg-Marquardt on ``min ‖r(x)‖²`` over the box ``lbx ≤ x ≤ ubx`` from ``x0``.

        Each step solves ``(JᵀJ + λ (diag JᵀJ + 10⁻⁹ I))_{FF} s_F = −(Jᵀr)_F`` on the *free*
        variables ``F``: those not held at a bound by a gradient pointing out of the box
        (``x_i = l_i`` with ``(Jᵀr)_i > 0`` or ``x_i = u_i`` with ``(Jᵀr)_i < 0``; a plain
        projected step would push them out again and stall); the step is projected on the box.

        Returns ``(x, converged)``: ``converged`` when the Gauss-Newton step at ``x`` (``λ`` below
        10⁻²) promises a decrease ``−(Jᵀr)·s < lm_tol (1 + ‖r‖²)``, i.e. ``x`` is a stationary
        point of the box-constrained least squares to that tolerance (``lm_tol = 0``: never).
        """
        lo, hi = self.model.lbx, self.model.ubx
        tol = self.settings.lm_tol
        x = np.clip(x0, lo, hi)
        r, jac = self._residuals(x, p)
        cost = r @ r
        lam = 1e-3
        jtj, grad = self._normal_matrix(jac), r @ jac
        for _ in range(self.settings.lm_iterations if iterations is None else iterations):
            held = ((x <= lo) & (grad > 0)) | ((x >= hi) & (grad < 0))
            if held.any():
                free = ~held
                sf = damped_step(jtj[np.ix_(free, free)], grad[free], lam)
                step = None if sf is None else np.zeros_like(x)
                if step is not None:
                    step[free] = sf
            else:
                step = damped_step(jtj, grad, lam)
            if step is None:  # not positive definite at this damping (rounding: JᵀJ is semi-definite)
                lam *= 8.0
                if lam > 1e6:
                    break
                continue
            if lam < 1e-2 and -(grad @ step) < tol * (1.0 + cost):
                return x, True
            xn = np.clip(x + step, lo, hi)
            rn, jn = self._residuals(xn, p)
            cn = rn @ rn
            if cn < cost:
                x, r, cost = xn, rn, cn
                jtj, grad = self._normal_matrix(jn), rn @ jn
                lam = max(lam / 5.0, 1e-7)
            else:
                lam *= 8.0
                if lam > 1e6:
                    break
        return x, False

    def _run(self, solver, x0, p, ubg) -> tuple[np.ndarray, dict, np.ndarray]:
        buf = self._solver_bufs.get(id(solver))
        if buf is None:
            buf = self._solver_bufs[id(solver)] = BufferedFunction(solver)
        # inputs in nlpsol order: x0, p, lbx, ubx, lbg, ubg (lam_x0, lam_g0 stay 0, nlpsol's default)
        x = buf.call(x0, p, self.model.lbx, self.model.ubx, -np.inf, ubg)[0].copy()
        return x, buf.stats(), self._dist_buf.call(x, p)[0].copy()

    def solve_frame(self, q_ref: np.ndarray, x_ref_mm: np.ndarray, targets_mm: np.ndarray, d_mm: float,
                    x0: np.ndarray | None = None, filled: np.ndarray | None = None,
                    filled_sigma_mm: np.ndarray | None = None, prior_mm: np.ndarray | None = None,
                    prior_inv_s: np.ndarray | None = None, floor_mm: np.ndarray | None = None,
                    prior_shift_var: float = 0.0) -> FrameSolution:
        """Solve one frame (``seconds`` is left 0: :meth:`solve` times the call).

        ``filled`` ``(|J'|,)`` marks gap-filled targets, ``filled_sigma_mm`` their σ: soft
        targets without a bound (:func:`.solution.target_weights`);
        ``prior_*``: the pose-model prior of the frame (:class:`.solver.IKProblem`).
        """
        weight, bound = target_weights(len(targets_mm), d_mm, filled, filled_sigma_mm)
        p, present = self.model.pack(q_ref, x_ref_mm, targets_mm, prior_mm, prior_inv_s, target_weight=weight,
                                     floor_mm=floor_mm, prior_shift_var=prior_shift_var)
        if not present.any():
            return FrameSolution(q=np.full(self.model.layout.nq, np.nan), status=NO_TARGETS,
                                 error_mm=np.full(len(self.visible), np.nan))
        bounded = present & np.isfinite(bound)  # a soft (filled) target has no bound
        ubg = self.model.upper_g(weight, bound, bounded)
        start = self.reference_x(q_ref) if x0 is None else x0

        def within(e: np.ndarray) -> bool:
            return bool(within_d(e[bounded], bound[bounded])) if bounded.any() else True

        converged = False
        if self.settings.lm_iterations > 0:
            start, converged = self.predict(start, p)
        if converged:  # the box-constrained optimum of f: the NLP's KKT point if no bound is active
            err = self._dist_buf.call(start, p)[0].copy()
            converged = within(err)
        if converged:
            x, iters, statuses = start, 0, [PREDICTOR_STATUS]
        else:
            x, st, err = self._run(self.solver, start, p, ubg)
            iters = int(st.get("iter_count", 0))
            statuses = [str(st.get("return_status", ""))]

        status = OK if present.all() else PARTIAL
        if status == OK and filled is not None and np.any(np.asarray(filled, bool) & present):
            status = FILLED
        for retry in ("retry", "retry_ref"):  # two more starts before the frame is called infeasible
            if within(err):
                break
            start2 = self.reference_x(q_ref)
            if retry == "retry":
                start2, _ = self.predict(start2, p, iterations=RETRY_LM_ITERATIONS)
            x2, st2, err2 = self._run(self.solver, start2, p, ubg)
            iters += int(st2.get("iter_count", 0))
            statuses.append(retry + ":" + str(st2.get("return_status", "")))
            if within(err2) or np.nanmax(err2[bounded]) < np.nanmax(err[bounded]):
                x, st, err = x2, st2, err2
        if not within(err):
            x, st, err = self._run(self.solver, x, p, np.full_like(ubg, np.inf))
            iters += int(st.get("iter_count", 0))
            statuses.append("unbounded:" + str(st.get("return_status", "")))
            status = INFEASIBLE if st.get("success", False) else SOLVER_FAILED
        err = np.where(present, err, np.nan)
        return FrameSolution(q=self._q_buf.call(x, q_ref)[0].copy(), status=status, error_mm=err,
                             ipopt_status=";".join(statuses), iterations=iters, x=x)

    def solve(self, problem: IKProblem) -> list[FrameSolution]:
        """Every frame of ``problem`` in order, warm-started from the previous frame's solution
        (or from the row's :attr:`~.solution.IKProblem.start_q` where the problem gives one)."""
        out = list(self.frames(problem))
        n_inf = sum(r.status == INFEASIBLE for r in out)
        if n_inf:
            log.info("%d of %d frames infeasible at d = %g mm (re-solved without the bound, flagged)", n_inf,
                     problem.n_frames, problem.d_mm)
        return out

    def frames(self, problem: IKProblem) -> Iterator[FrameSolution]:
        """:meth:`solve` one frame at a time (each timed in ``seconds``; a benchmark can alternate
        two solvers frame by frame, so both see the same machine load)."""
        require_shift_model(self.model, problem)
        prev_q = None
        for i in range(problem.n_frames):
            x0 = None
            # a previous pose outside the new reference's δ box would be clipped into another pose
            # (module docstring, "Start point"): start from the reference, as after a gap
            start = problem.start_at(i)
            if start is not None and self.model.in_chart(start, problem.q_ref[i]):
                x0 = self.model.x_from_q(start, problem.q_ref[i])  # a re-solve: from the frame's first solution
            elif self.warm_start and prev_q is not None and self.model.in_chart(prev_q, problem.q_ref[i]):
                x0 = self.model.x_from_q(prev_q, problem.q_ref[i])
            t0 = time.perf_counter()
            r = self.solve_frame(problem.q_ref[i], problem.x_ref_mm[i], problem.targets_mm[i], problem.d_mm, x0,
                                 problem.filled_row(i),
                                 None if problem.filled_sigma_mm is None else problem.filled_sigma_mm[i],
                                 *problem.prior_at(i), floor_mm=problem.floor_mm,
                                 prior_shift_var=problem.prior_shift_at(i))
            r = dataclasses.replace(r, seconds=time.perf_counter() - t0)
            prev_q = r.q if r.status in (OK, PARTIAL, FILLED) else None
            if self.progress is not None:
                self.progress(i + 1)
            yield r

    def reconstruct(self, problem: IKProblem) -> Reconstruction:
        """:meth:`solve` assembled into a :class:`Reconstruction`."""
        return assemble(self, problem, self.solve(problem), self.model.layout.nq)


def solve_frames(solver: FrameSolver, q_ref: np.ndarray, x_ref_mm: np.ndarray, targets_mm: np.ndarray,
                 frames: np.ndarray, fps: float, d_mm: float = 5.0, filled: np.ndarray | None = None,
                 filled_sigma_mm: np.ndarray | None = None) -> Reconstruction:
    """Per-frame IK over ``K`` frames: :meth:`FrameSolver.reconstruct` of an :class:`IKProblem`.

    ``q_ref`` ``(K, nq)`` reference configurations, ``x_ref_mm`` ``(K, J, 3)`` their positions,
    ``targets_mm`` ``(K, V, 3)`` visible targets (NaN = missing) in the order of
    ``solver.model.visible``; ``filled`` ``(K, V)`` marks gap-filled targets, ``filled_sigma_mm`` their σ
    (:meth:`FrameSolver.solve_frame`).
    """
    return solver.reconstruct(IKProblem(q_ref, x_ref_mm, targets_mm, np.asarray(frames), fps, d_mm, filled=filled,
                                        filled_sigma_mm=filled_sigma_mm))
