"""Baselines measured in the same run as the IK (so every claim is a ratio side by side).

* **copy** (paper §7.1 alone): the suit pose at the matched suit time, translated so that the
  reference joints coincide. These are exactly the reference poses of :mod:`.reference`.
* **COBYLA** (the paper's solver, §7.2): ``scipy.optimize.minimize(method="COBYLA")`` on the paper's
  objective and constraint,

  .. math::

      \\min_x \\sum_{j ∈ J'} ‖X^m_j(x) − X^c_j‖ \\quad s.t. \\quad d − ‖X^m_j(x) − X^c_j‖ ≥ 0,

  over the same unknowns ``x = (t, δ, θ)`` as the IPOPT problem, started at the reference pose,
  with no posture term (the paper relies on the start point). Derivative-free, so it takes
  seconds per frame; run on a sample of frames.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.optimize import Bounds, minimize

from .problem import FrameModel


@dataclass(frozen=True)
class CobylaResult:
    """COBYLA on a sample of frames.

    ``positions_mm`` ``(N, J, 3)``, ``visible_error_mm`` ``(N, |J'|)``, ``seconds`` and
    ``success`` per frame, ``evaluations`` per frame, ``indices``: rows of the full sequence.
    """

    indices: np.ndarray
    positions_mm: np.ndarray
    visible_error_mm: np.ndarray
    seconds: np.ndarray
    success: np.ndarray
    evaluations: np.ndarray


def sample_indices(n_frames: int, n: int) -> np.ndarray:
    """``n`` evenly spaced rows of ``n_frames`` (all of them when ``n ≥ n_frames``)."""
    if n <= 0 or n_frames == 0:
        return np.zeros(0, dtype=np.int64)
    if n >= n_frames:
        return np.arange(n_frames)
    return np.unique(np.linspace(0, n_frames - 1, n).round().astype(np.int64))


def cobyla_frames(model: FrameModel, fk: ca.Function, q_ref: np.ndarray, x_ref_mm: np.ndarray,
                  targets_mm: np.ndarray, indices: np.ndarray, d_mm: float, maxiter: int = 20000,
                  rhobeg: float = 0.05, tol: float = 1e-6) -> CobylaResult:
    """The paper's COBYLA IK on the frames ``indices`` (rows of ``q_ref``/``targets_mm``)."""
    x = ca.SX.sym("x", model.nx)
    p = ca.SX.sym("p", model.np_)
    dist = ca.Function("dist", [x, p], [model.terms(x, p)[2]]).expand()
    nj = len(model.joints)
    pos = np.full((len(indices), nj, 3), np.nan)
    verr = np.full((len(indices), len(model.visible)), np.nan)
    secs = np.zeros(len(indices))
    succ = np.zeros(len(indices), dtype=bool)
    nev = np.zeros(len(indices), dtype=np.int64)
    lo, hi = model.lbx, model.ubx
    for k, i in enumerate(indices):
        par, present = model.pack(q_ref[i], x_ref_mm[i], targets_mm[i])
        if not present.any():
            continue
        x0 = np.clip(np.concatenate([q_ref[i][0:3], np.zeros(3), q_ref[i][7:]]), lo, hi)

        def e(xv: np.ndarray) -> np.ndarray:
            return np.array(dist(xv, par)).ravel()[present]

        cons = [{"type": "ineq", "fun": lambda xv: d_mm - e(xv)}]
        t0 = time.perf_counter()
        res = minimize(lambda xv: float(np.sum(e(xv))), x0, method="COBYLA", constraints=cons,
                       bounds=Bounds(lo, hi), options={"maxiter": maxiter, "rhobeg": rhobeg, "tol": tol})
        secs[k] = time.perf_counter() - t0
        xs = np.asarray(res.x, float)
        q = model.q_from_x(xs, q_ref[i])
        pos[k] = _mm(fk, q)
        ev = np.array(dist(xs, par)).ravel()
        verr[k] = np.where(present, ev, np.nan)
        succ[k] = bool(res.success)
        nev[k] = int(getattr(res, "nfev", 0))
    return CobylaResult(indices=np.asarray(indices), positions_mm=pos, visible_error_mm=verr, seconds=secs,
                        success=succ, evaluations=nev)


def _mm(fk: ca.Function, q: np.ndarray) -> np.ndarray:
    from .kinematics import batch_positions_mm

    return batch_positions_mm(fk, q[None])[0]
