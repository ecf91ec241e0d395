"""Numeric forward kinematics over many configurations, in millimetres.

A thin wrapper over the actor's CasADi FK ``fk: q (nq) -> P (3, J)`` metres (issue 3): the
batch is evaluated with ``fk.map`` in one call and converted with :func:`wasou_ik.units.m_to_mm`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..units import m_to_mm


def batch_positions_mm(fk: ca.Function, q: np.ndarray) -> np.ndarray:
    """``(K, J, 3)`` joint positions in mm for configurations ``q`` of shape ``(K, nq)``.

    Rows of ``q`` containing NaN give NaN positions.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    k = q.shape[0]
    bad = ~np.isfinite(q).all(axis=1)
    qq = q.copy()
    if bad.any():
        good = np.flatnonzero(~bad)
        qq[bad] = qq[good[0]] if good.size else 0.0
        if not good.size:
            qq[bad, 6] = 1.0  # a valid unit quaternion; rows are NaN-ed below anyway
    if k == 0:
        return np.zeros((0, fk.size_out(0)[1], 3))
    p = np.array(fk.map(k)(qq.T))  # (3, J*K), column blocks per configuration
    j = fk.size_out(0)[1]
    out = m_to_mm(p.reshape(3, k, j).transpose(1, 2, 0))
    out[bad] = np.nan
    return out
