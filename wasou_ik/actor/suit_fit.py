"""θ_M(n): the actor model fitted to every frame of the suit take.

For frame ``n`` with measured joints ``X_j(n)`` (``j`` in the valid set ``V(n)``) the fit solves

    q(n) = argmin_q  ½ Σ_{j ∈ V(n)} ‖P_j(q) − X_j(n)‖²

over the free-flyer root and the Euler angles, within the joint limits, by damped Gauss–Newton
(Levenberg–Marquardt) on Pinocchio's analytic Jacobians:

    (Jᵀ J + λ I) δv = −Jᵀ r,    q ← clip(q ⊕ δv)

where ``r`` stacks the residuals ``P_j(q) − X_j(n)`` (metres), ``J = ∂P/∂v`` (``3|V(n)| × nv``)
is built from ``pin.computeJointJacobians``: the world spatial Jacobian column of joint ``i``,
``(v_i, ω_i)`` at the world origin, moves point ``P_j`` by ``v_i + ω_i × P_j`` when ``i`` supports
``j`` (0 otherwise). ``⊕`` is ``pin.integrate`` (the quaternion stays on the unit sphere), ``clip``
projects the angles onto their limits (an angle resting on a bound with the descent pointing
outward is held fixed for that step: the active set of a projected Gauss–Newton); a step is kept only when it lowers the cost (``λ`` shrinks),
else ``λ`` grows tenfold. Each frame starts from the previous frame's solution (warm start);
the first frame, and any frame after a gap or a poor warm-started fit (see :func:`fit_suit`),
also starts from the closed-form pose of :mod:`wasou_ik.actor.initial_pose` and keeps the better result.
Joint positions leave the twist of a thigh or upper arm against its knee's or elbow's roll
free, and a restart can land a nearly straight knee or elbow on its other branch (the bone
turned half about itself, every joint in the same place), which the warm start then carries
on: after the last frame every hinge is made a pure flexion about its axis, on the continuous
path of its two branches (:func:`wasou_ik.actor.hinges.fit_hinges`; the joint positions are
unchanged).

A joint missing in a frame is left out of that frame's sum; a frame without any joint gets ``NaN``
angles and the status ``"no_joints"``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError, RigMismatchError
from ..take import Take
from ..units import m_to_mm, mm_to_m
from .hinges import fit_hinges
from .initial_pose import initial_configuration, rest_offsets
from .model import ActorModel

log = logging.getLogger(__name__)

#: Frame status codes of :class:`SuitFit`.
STATUS_OK = "ok"
STATUS_NO_JOINTS = "no_joints"
STATUS_NOT_CONVERGED = "not_converged"


@dataclass(frozen=True)
class SuitFit:
    """The fitted suit motion θ_M(n).

    Attributes
    ----------
    joints:
        Rig joint names (column order of :attr:`residual_mm`).
    q:
        ``(F, nq)`` configurations (Pinocchio layout, see :mod:`wasou_ik.actor.model`); ``NaN`` rows
        for frames without joints.
    residual_mm:
        ``(F, J)`` distance between fitted and measured joint, mm; ``NaN`` where not measured.
    status:
        ``(F,)`` ``"ok"``, ``"no_joints"`` or ``"not_converged"`` (hit the iteration cap).
    iterations:
        ``(F,)`` Gauss–Newton iterations used.
    frames:
        ``(F,)`` frame numbers of the take (its own numbering at ``fps``).
    fps:
        Frame rate of the take.
    source:
        The take's source.
    """

    joints: tuple[str, ...]
    q: np.ndarray
    residual_mm: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    frames: np.ndarray
    fps: float
    source: str = ""

    @property
    def residual_median_mm(self) -> dict[str, float]:
        """Per-joint median residual over the frames where the joint was measured."""
        return {j: float(np.nanmedian(c)) if np.isfinite(c).any() else float("nan")
                for j, c in zip(self.joints, self.residual_mm.T)}

    @property
    def residual_max_mm(self) -> dict[str, float]:
        """Per-joint maximum residual over the frames where the joint was measured."""
        return {j: float(np.nanmax(c)) if np.isfinite(c).any() else float("nan")
                for j, c in zip(self.joints, self.residual_mm.T)}

    @property
    def ok(self) -> np.ndarray:
        """``(F,)`` True where the frame was fitted."""
        return self.status == STATUS_OK

    def positions_mm(self, actor: ActorModel) -> np.ndarray:
        """``(F, J, 3)`` fitted joint positions in mm (``NaN`` for frames without a fit)."""
        out = np.full((len(self.q), len(self.joints), 3), np.nan)
        for n, q in enumerate(self.q):
            if np.isfinite(q).all():
                out[n] = actor.positions_mm(q)
        return out


class _Solver:
    """Damped Gauss–Newton on one actor; holds the per-actor constant tables."""

    def __init__(self, actor: ActorModel) -> None:
        self.actor = actor
        model = actor.model
        self.model, self.data = model, model.createData()
        self.frames = [model.frames[f] for f in actor.frame_ids]
        self.frame_joint = np.array([f.parentJoint for f in self.frames])
        self.frame_offset = np.array([f.placement.translation for f in self.frames])
        # support mask: column of v belongs to an ancestor joint of the frame's joint
        support = np.zeros((len(self.frames), model.nv), dtype=bool)
        for k, jid in enumerate(self.frame_joint):
            i = int(jid)
            while i > 0:
                s, n = model.idx_vs[i], model.nvs[i]
                support[k, s:s + n] = True
                i = model.parents[i]
        self.support = support
        self.frame_joint_list = [int(j) for j in self.frame_joint]
        self.offset_frames = [(k, int(j), off) for k, (j, off) in enumerate(zip(self.frame_joint, self.frame_offset))
                              if np.any(off != 0)]
        self.lo = actor.lower[7:]
        self.hi = actor.upper[7:]
        self.rest = rest_offsets(actor)

    def points(self, q: np.ndarray) -> np.ndarray:
        """``(J, 3)`` metres, after ``computeJointJacobians`` (which also runs the FK) for ``q``."""
        pin.computeJointJacobians(self.model, self.data, q)
        omi = self.data.oMi
        out = np.array([omi[j].translation for j in self.frame_joint_list])
        for k, j, off in self.offset_frames:
            out[k] += omi[j].rotation @ off
        return out

    def jacobian(self, pts: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``(3·|rows|, nv)`` position Jacobian of the frames ``rows`` at the current ``data``."""
        jw = self.data.J  # (6, nv) world spatial Jacobian (linear at the world origin, angular)
        ax, ay, az = jw[3], jw[4], jw[5]
        p = pts[rows]
        px, py, pz = p[:, 0:1], p[:, 1:2], p[:, 2:3]
        jac = np.empty((len(rows), 3, self.model.nv))
        jac[:, 0] = jw[0] + ay * pz - az * py  # v + ω × p, component-wise
        jac[:, 1] = jw[1] + az * px - ax * pz
        jac[:, 2] = jw[2] + ax * py - ay * px
        jac *= self.support[rows][:, None, :]
        return jac.reshape(-1, self.model.nv)

    def solve(self, q0: np.ndarray, x: np.ndarray, rows: np.ndarray, max_iter: int,
              tol_m: float) -> tuple[np.ndarray, float, int, bool, np.ndarray]:
        """Fit ``q`` to targets ``x`` (metres) of ``rows``; returns q, cost, iterations, converged, points."""
        q = q0.copy()
        pts = self.points(q)
        r = (pts[rows] - x[rows]).ravel()
        cost = float(r @ r)
        lam = 1e-6
        nv = self.model.nv
        eye = np.eye(nv)
        for it in range(1, max_iter + 1):
            if np.sqrt(cost / max(len(rows), 1)) < tol_m:
                return q, cost, it - 1, True, pts
            jac = self.jacobian(pts, rows)
            g = jac.T @ r
            # active set: an angle on its bound whose descent direction points outward stays put
            free = np.ones(nv, dtype=bool)
            qa = q[7:]
            free[6:] = ~(((qa <= self.lo + 1e-12) & (g[6:] > 0)) | ((qa >= self.hi - 1e-12) & (g[6:] < 0)))
            jac = jac * free
            g = g * free
            h = jac.T @ jac
            improved = False
            for _ in range(12):
                dv = -np.linalg.solve(h + lam * (eye + np.diag(np.diag(h))), g)
                qn = pin.integrate(self.model, q, dv)
                qn[7:] = np.clip(qn[7:], self.lo, self.hi)
                pn = self.points(qn)
                rn = (pn[rows] - x[rows]).ravel()
                cn = float(rn @ rn)
                if cn < cost:
                    improved = True
                    small = cost - cn < 1e-14 * max(cost, 1e-30) or float(np.abs(dv).max()) < 1e-12
                    q, pts, r, cost = qn, pn, rn, cn
                    lam = max(lam / 10.0, 1e-9)
                    break
                lam *= 10.0
            if not improved:
                # no descent possible: a (possibly constrained) minimum
                return q, cost, it, True, pts
            if small:
                return q, cost, it, True, pts
        return q, cost, max_iter, False, pts


def fit_suit(actor: ActorModel, take: Take, max_iter: int = 50, tol_mm: float = 1e-4,
             restart_mm: float = 0.05) -> SuitFit:
    """Fit ``actor`` to every frame of the suit ``take`` (all rig joints are targets).

    ``tol_mm``: stop a frame when the RMS joint residual is below it. ``restart_mm``: a
    warm-started frame whose largest residual ``e`` exceeds this, and either rests an angle on a
    limit (a warm start that slid into a limit corner) or jumped (``e > 3 e_prev + restart_mm``), is
    re-fitted from the closed-form pose and the better result kept. Returns a :class:`SuitFit`.
    """
    rig = actor.rig
    src = take.source or "take"
    missing = [j for j in rig.joints if j not in take.joints]
    if missing:
        raise RigMismatchError(src, "joints", f"the take lacks rig joints {missing}")
    if take.up_axis != "z":
        raise InputError(src, "up_axis", f"the actor is Z-up; convert the take first (take.with_up_axis('z')), it is {take.up_axis!r}-up")
    pos = mm_to_m(take.select(list(rig.joints)).positions)
    nf, nj = pos.shape[0], pos.shape[1]
    solver = _Solver(actor)
    qs = np.full((nf, actor.nq), np.nan)
    resid = np.full((nf, nj), np.nan)
    status = np.empty(nf, dtype=object)
    iters = np.zeros(nf, dtype=np.int64)
    tol_m = float(mm_to_m(tol_mm))
    prev: np.ndarray | None = None
    prev_err = 0.0
    after_gap = False
    for n in range(nf):
        x = pos[n]
        valid = np.isfinite(x[:, 0])
        rows = np.flatnonzero(valid)
        if rows.size == 0:
            status[n] = STATUS_NO_JOINTS
            after_gap = True
            continue
        fits = []
        if prev is not None:
            fits.append(solver.solve(prev, x, rows, max_iter, tol_m))
        need_init = prev is None or after_gap
        after_gap = False
        if not need_init:
            err = _max_err(fits[0][4], x, rows)
            qa = fits[0][0][7:]
            at_limit = bool(np.any((qa <= solver.lo + 1e-9) | (qa >= solver.hi - 1e-9)))
            need_init = err > mm_to_m(restart_mm) and (at_limit or err > 3.0 * prev_err + mm_to_m(restart_mm))
        if need_init:
            q0 = initial_configuration(actor, m_to_mm(np.where(valid[:, None], x, 0.0)), valid, solver.rest)
            fits.append(solver.solve(q0, x, rows, max_iter, tol_m))
        q, _cost, _it, conv, pts = min(fits, key=lambda f: f[1])
        qs[n] = q
        resid[n, rows] = m_to_mm(np.linalg.norm(pts[rows] - x[rows], axis=1))
        status[n] = STATUS_OK if conv else STATUS_NOT_CONVERGED
        iters[n] = sum(f[2] for f in fits)
        prev = q
        prev_err = _max_err(pts, x, rows)
    branches = fit_hinges(actor, qs)
    qs = branches.q
    if branches.n_flipped:
        log.info("%s: %s moved to the continuous branch of the hinge (the same joint positions)", src,
                 ", ".join(f"{h} on {len(v)} frames" for h, v in branches.flipped.items()))
    bad = int(np.sum(status != STATUS_OK))
    if bad:
        log.info("%s: %d of %d frames not fitted (no joints or not converged)", src, bad, nf)
    return SuitFit(joints=rig.joints, q=qs, residual_mm=resid, status=status.astype(str), iterations=iters,
                   frames=take.frames, fps=take.fps, source=src)


def _max_err(pts: np.ndarray, x: np.ndarray, rows: np.ndarray) -> float:
    return float(np.linalg.norm(pts[rows] - x[rows], axis=1).max())
