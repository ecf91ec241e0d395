"""Per-frame trajectory features: velocity (eq. 2), speed (eq. 5) and curvature (eq. 3-8).

For a joint trajectory ``m(n)`` (``(N, 3)`` mm, NaN = missing):

* velocity, eq. 2: ``v(n) = (m(n+1) - m(n-1)) / 2`` inside, ``m(1) - m(0)`` at the start and
  ``m(N-1) - m(N-2)`` at the end (mm/frame). Where a neighbour is missing the one-sided difference
  with the other neighbour is used; with both missing, or the sample itself missing, the velocity
  is NaN.
* speed, eq. 5: ``ds/dt = ‖v(n)‖``.
* unit tangent, eq. 6: ``T = v / ‖v‖`` (NaN where the speed is below ``eps``: zero speed has no
  direction).
* ``dT/dt`` by the same differences as eq. 2 (eq. 7), and curvature eq. 8:
  ``χ(n) = ‖dT/dt‖ / ‖v(n)‖`` (1/mm), NaN where the speed is below ``eps``.
"""

from __future__ import annotations

import numpy as np


def _difference(x: np.ndarray) -> np.ndarray:
    """Eq. 2 on the first axis of ``x`` (``(N, ...)``), NaN-aware as described in the module."""
    n = x.shape[0]
    out = np.full_like(x, np.nan, dtype=float)
    if n < 2:
        return out
    prev = np.full_like(x, np.nan, dtype=float)
    nxt = np.full_like(x, np.nan, dtype=float)
    prev[1:] = x[:-1]
    nxt[:-1] = x[1:]
    central = (nxt - prev) / 2.0
    forward = nxt - x
    backward = x - prev
    out = central
    out = np.where(np.isnan(out), forward, out)
    out = np.where(np.isnan(out), backward, out)
    return np.where(np.isnan(x), np.nan, out)  # a missing sample has no derivative


def velocity(traj: np.ndarray) -> np.ndarray:
    """Eq. 2: ``(N, 3)`` mm/frame velocity of a ``(N, 3)`` mm trajectory."""
    return _difference(np.asarray(traj, dtype=float))


def speed(traj: np.ndarray) -> np.ndarray:
    """Eq. 5: ``(N,)`` speed ``‖v(n)‖`` in mm/frame (NaN where the velocity is unknown)."""
    return np.linalg.norm(velocity(traj), axis=-1)


def curvature(traj: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Eq. 8: ``(N,)`` curvature ``‖dT/dt‖ / ‖v‖`` in 1/mm; NaN where ``‖v‖ < eps`` or unknown."""
    v = velocity(traj)
    s = np.linalg.norm(v, axis=-1)
    moving = s >= eps
    tangent = np.full_like(v, np.nan)
    tangent[moving] = v[moving] / s[moving, None]
    dT = _difference(tangent)
    chi = np.full(s.shape, np.nan)
    chi[moving] = np.linalg.norm(dT[moving], axis=-1) / s[moving]
    return chi


def joint_features(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Speed and curvature of every joint: ``(N, J, 3)`` -> two ``(N, J)`` arrays."""
    pos = np.asarray(positions, dtype=float)
    sp = np.stack([speed(pos[:, j]) for j in range(pos.shape[1])], axis=1)
    ch = np.stack([curvature(pos[:, j]) for j in range(pos.shape[1])], axis=1)
    return sp, ch
