"""Trajectory mode: one sparse NLP over a window of frames with temporal smoothness.

The paper's future work (temporal continuity). For a window of ``W`` consecutive kimono frames
with unknowns ``x_1 … x_W`` (each as in :mod:`.problem`):

.. math::

    \\min_{x_1..x_W} \\sum_{n=1}^{W} f(x_n; p_n)
        + s \\sum_{n=2}^{W-1} ‖θ_{n+1} − 2θ_n + θ_{n−1}‖^2

subject to the same hard bounds ``m_{n,j} ‖X_j(x_n) − X^c_{n,j}‖² ≤ d²`` for every frame and every
visible joint present, and the joint limits; gap-filled targets are soft, as in the per-frame
solver (:func:`.solution.target_weights`). ``f`` is the per-frame objective (visible term +
posture term) and ``θ`` the revolute angles (rad). (A term on the root translation's acceleration
was tried and dropped: combined with the angle term it made IPOPT's inertia correction diverge on
this badly scaled problem; the root follows the smoothed limbs through the visible targets.)
The Hessian is block-banded, which IPOPT/MUMPS exploit.

Windows of ``W`` frames overlap by ``overlap`` frames; each window is started from the per-frame
solutions (:mod:`.per_frame`; the previous window's solution on the overlap), and of every overlap the first half is kept from the earlier window, the second from
the later one. A frame whose bound cannot be met is released (its upper bounds set to ``+∞``) and
the window solved again; such frames are flagged ``infeasible``. A window whose NLP does not
converge keeps its per-frame solutions (and their statuses), recorded as ``window_failed`` in
the IPOPT status. Frames without any visible joint
are carried through the smoothness term only and returned as NaN, ``no_targets``.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .per_frame import FrameSolver, require_shift_model
from .result import FILLED, INFEASIBLE, NO_TARGETS, OK, PARTIAL, Reconstruction, within_d
from .solution import FrameSolution, IKProblem, assemble

from .buffered import raise_if_interrupted

class TrajectorySolver:
    """Window NLPs (one per window length, built on first use) sharing one :class:`FrameSolver`
    (solver ``"trajectory"`` of :mod:`.solver`): windows of ``window`` frames overlapping by
    ``overlap``, smoothness weight ``smooth``."""

    name = "trajectory"

    def __init__(self, frame_solver: FrameSolver, window: int = 20, smooth: float = 5.0, overlap: int = 10) -> None:
        if window < 3:
            raise ValueError("window must be at least 3 frames")
        self.fs = frame_solver
        self.fk, self.joints, self.visible = frame_solver.fk, frame_solver.joints, frame_solver.visible
        self.window = int(window)
        self.smooth = float(smooth)
        self.overlap = int(overlap)
        self._solvers: dict[int, ca.Function] = {}

    def solve(self, problem: IKProblem) -> list[FrameSolution]:
        """Every frame of ``problem`` (see the module docstring)."""
        return _solve_windows(self, problem)

    def reconstruct(self, problem: IKProblem) -> Reconstruction:
        """:meth:`solve` assembled into a :class:`Reconstruction`."""
        return assemble(self, problem, self.solve(problem), self.fs.model.layout.nq)

    def nlp_solver(self, w: int) -> ca.Function:
        """The IPOPT solver of a window of ``w`` frames."""
        if w in self._solvers:
            return self._solvers[w]
        m = self.fs.model
        xs = ca.SX.sym("X", m.nx, w)
        ps = ca.SX.sym("P", m.np_, w)
        fmap = m.terms.map(w)
        f, g, _e = fmap(xs, ps)
        obj = ca.sum2(f)
        if w >= 3:
            th = xs[6:, :]
            acc = th[:, 2:] - 2 * th[:, 1:-1] + th[:, :-2]
            obj = obj + self.smooth * ca.sumsqr(acc)
        nlp = {"x": ca.vec(xs), "p": ca.vec(ps), "f": obj, "g": ca.vec(g)}
        opts = self.fs.settings.options()
        solver = ca.nlpsol(f"ik_window{w}", "ipopt", nlp, opts)
        self._solvers[w] = solver
        return solver


def _windows(k: int, w: int, overlap: int) -> list[tuple[int, int]]:
    if k <= w:
        return [(0, k)]
    step = max(1, w - overlap)
    out = []
    a = 0
    while True:
        b = min(a + w, k)
        out.append((a, b))
        if b == k:
            break
        a += step
    return out


def solve_trajectory(ts: TrajectorySolver, q_ref: np.ndarray, x_ref_mm: np.ndarray, targets_mm: np.ndarray,
                     frames: np.ndarray, fps: float, d_mm: float = 5.0, overlap: int = 10) -> Reconstruction:
    """Trajectory-mode IK over ``K`` frames (same inputs as :func:`.per_frame.solve_frames`)."""
    ts.overlap = int(overlap)
    return ts.reconstruct(IKProblem(q_ref, x_ref_mm, targets_mm, np.asarray(frames), fps, d_mm))


def _solve_windows(ts: TrajectorySolver, problem: IKProblem) -> list[FrameSolution]:
    q_ref, x_ref_mm, targets_mm = problem.q_ref, problem.x_ref_mm, problem.targets_mm
    filled = problem.filled
    overlap = ts.overlap
    fs = ts.fs
    m = fs.model
    require_shift_model(m, problem)
    k = len(q_ref)
    v = len(m.visible)
    overlap = int(min(max(overlap, 0), ts.window - 1))
    x_all = np.full((k, m.nx), np.nan)
    status = np.zeros(k, dtype=np.int64)
    secs = np.zeros(k)
    iters = np.zeros(k, dtype=np.int64)
    ist = [""] * k
    params = []
    present = np.zeros((k, v), dtype=bool)
    bound = np.zeros((k, v))
    for i in range(k):  # the one rule for filled targets (solution.target_weights): soft, no bound
        weight, bound[i] = problem.target_weights(i)
        p, pr = m.pack(q_ref[i], x_ref_mm[i], targets_mm[i], *problem.prior_at(i), target_weight=weight,
                       floor_mm=problem.floor_mm, prior_shift_var=problem.prior_shift_at(i))
        params.append(p)
        present[i] = pr
    bounded = present & np.isfinite(bound)
    ubg_all = m.upper_g(np.ones_like(bound), bound, bounded)  # weight 1 on every bounded target
    params = np.array(params)
    # start every window from the per-frame solutions (feasible, near the optimum): the window
    # NLP then only trades the per-frame optimum against smoothness
    start = fs.solve(problem)
    start_q = np.array([r.q for r in start]) if k else np.zeros((0, m.layout.nq))
    start_status = np.array([r.status for r in start], dtype=np.int64)
    wins = _windows(k, ts.window, overlap)
    prev_sol: dict[int, np.ndarray] = {}
    for wi, (a, b) in enumerate(wins):
        w = b - a
        t0 = time.perf_counter()
        x0 = np.zeros((w, m.nx))
        for n in range(w):
            i = a + n
            if i in prev_sol:
                x0[n] = prev_sol[i]
            elif np.isfinite(start_q[i]).all():
                x0[n] = m.x_from_q(start_q[i], q_ref[i])
            else:
                x0[n] = fs.reference_x(q_ref[i])
        ubg = ubg_all[a:b].copy()
        solver = ts.nlp_solver(w)
        released = np.zeros(w, dtype=bool)
        tot_it = 0
        names = []
        x_start = x0.copy()
        for _attempt in range(3):
            sol = solver(x0=x0.ravel(), p=params[a:b].ravel(), lbx=np.tile(m.lbx, w), ubx=np.tile(m.ubx, w),
                         lbg=-np.inf, ubg=ubg.ravel())
            st = raise_if_interrupted(solver.stats())
            tot_it += int(st.get("iter_count", 0))
            names.append(str(st.get("return_status", "")))
            xw = np.array(sol["x"]).reshape(w, m.nx)
            err = np.array([np.array(fs.dist(xw[n], params[a + n])).ravel() for n in range(w)])
            viol = bounded[a:b].any(axis=1) & ~within_d(np.where(bounded[a:b], err, np.nan), bound[a:b]) & ~released
            if not viol.any():
                break
            released |= viol
            ubg[viol] = np.inf
            x0 = xw
        window_failed = not st.get("success", False)
        if window_failed:
            # the window NLP did not converge: keep the per-frame solutions (their own status)
            xw = x_start
            names.append("window_failed:per_frame")
        dt = (time.perf_counter() - t0) / w
        keep_lo = 0 if wi == 0 else overlap // 2
        keep_hi = w if wi == len(wins) - 1 else w - (overlap - overlap // 2)
        for n in range(w):
            prev_sol[a + n] = xw[n]
        for n in range(keep_lo, keep_hi):
            i = a + n
            x_all[i] = xw[n]
            secs[i] = dt
            iters[i] = tot_it
            ist[i] = ";".join(names)
            if not present[i].any():
                status[i] = NO_TARGETS
            elif window_failed:
                status[i] = start_status[i]
            elif released[n]:
                status[i] = INFEASIBLE
            elif not present[i].all():
                status[i] = PARTIAL
            else:
                status[i] = FILLED if filled is not None and filled[i].any() else OK
        prev_sol = {i: x for i, x in prev_sol.items() if i >= b - overlap}
    out = []
    for i in range(k):
        q_i = np.full(m.layout.nq, np.nan)
        e_i = np.full(v, np.nan)
        if status[i] != NO_TARGETS and np.isfinite(x_all[i]).all():
            q_i = m.q_from_x(x_all[i], q_ref[i])
            e_i = np.where(present[i], np.array(fs.dist(x_all[i], params[i])).ravel(), np.nan)
        out.append(FrameSolution(q=q_i, status=int(status[i]), error_mm=e_i, ipopt_status=ist[i],
                                 iterations=int(iters[i]), seconds=float(secs[i]), x=x_all[i]))
    return out
