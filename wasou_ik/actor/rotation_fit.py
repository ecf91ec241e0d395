"""Rotations fitted to vectors: Kabsch's method and the smallest rotation between two directions.

Kabsch: for rows ``a_k, b_k`` the rotation minimising ``Σ_k ‖R a_k − b_k‖²`` is, with the SVD
``H = Σ_k a_k b_kᵀ = U S Vᵀ``, ``R = V diag(1, 1, det(V Uᵀ)) Uᵀ`` (the sign keeps ``det R = +1``).

Smallest rotation taking direction ``u`` onto ``v``: axis ``u × v``, angle ``atan2(‖u × v‖, u·v)``
(for opposite directions, a half turn about any axis perpendicular to ``u``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def kabsch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation(s) ``R`` minimising ``Σ_k ‖R a_k − b_k‖²``; ``a, b`` are ``(..., k, 3)``."""
    h = np.swapaxes(a, -1, -2) @ b
    u, _s, vt = np.linalg.svd(h)
    v, ut = np.swapaxes(vt, -1, -2), np.swapaxes(u, -1, -2)
    d = np.sign(np.linalg.det(v @ ut))
    d = np.where(d == 0, 1.0, d)
    corr = np.zeros(h.shape)
    corr[..., 0, 0] = 1.0
    corr[..., 1, 1] = 1.0
    corr[..., 2, 2] = d
    return v @ corr @ ut


def min_rotation(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The smallest rotation taking the direction of ``u`` onto that of ``v``."""
    u = u / np.linalg.norm(u)
    v = v / np.linalg.norm(v)
    axis = np.cross(u, v)
    s, c = float(np.linalg.norm(axis)), float(np.dot(u, v))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        perp = np.cross(u, [1.0, 0, 0]) if abs(u[0]) < 0.9 else np.cross(u, [0, 1.0, 0])
        return pin.exp3(np.pi * perp / np.linalg.norm(perp))
    return pin.exp3(axis / s * np.arctan2(s, c))
