"""Intrinsic XYZ Euler angles: ``R = R_x(a) R_y(b) R_z(c)`` (the chain ``j_rx, j_ry, j_rz``).

Expanding the product,

    R = [[ cb·cc,            −cb·sc,            sb    ],
         [ sa·sb·cc + ca·sc, −sa·sb·sc + ca·cc, −sa·cb ],
         [−ca·sb·cc + sa·sc,  ca·sb·sc + sa·cc,  ca·cb ]]

so ``b = asin(R₀₂)``, ``a = atan2(−R₁₂, R₂₂)``, ``c = atan2(−R₀₁, R₀₀)`` away from the gimbal lock
``|b| = π/2``, where only ``a + c`` (b = +π/2) or ``a − c`` is defined and ``c = 0`` is chosen.
"""

from __future__ import annotations

import numpy as np


def rot_x(a: float) -> np.ndarray:
    """Rotation by ``a`` radians about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(b: float) -> np.ndarray:
    """Rotation by ``b`` radians about y."""
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(c_: float) -> np.ndarray:
    """Rotation by ``c`` radians about z."""
    c, s = np.cos(c_), np.sin(c_)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def euler_xyz_matrix(a: float, b: float, c: float) -> np.ndarray:
    """``R_x(a) R_y(b) R_z(c)``."""
    return rot_x(a) @ rot_y(b) @ rot_z(c)


def euler_xyz_matrices(angles: np.ndarray) -> np.ndarray:
    """``(…, 3, 3)`` matrices ``R_x(a) R_y(b) R_z(c)`` of ``(…, 3)`` angles (the expansion above)."""
    ang = np.asarray(angles, dtype=float)
    ca, cb, cc = np.cos(ang[..., 0]), np.cos(ang[..., 1]), np.cos(ang[..., 2])
    sa, sb, sc = np.sin(ang[..., 0]), np.sin(ang[..., 1]), np.sin(ang[..., 2])
    rows = [[cb * cc, -cb * sc, sb],
            [sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb],
            [-ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def euler_xyz_angles(r: np.ndarray) -> tuple[float, float, float]:
    """``(a, b, c)`` with ``R_x(a) R_y(b) R_z(c) = r`` (see the module docstring)."""
    sb = float(np.clip(r[0, 2], -1.0, 1.0))
    b = float(np.arcsin(sb))
    if abs(sb) < 1.0 - 1e-12:
        a = float(np.arctan2(-r[1, 2], r[2, 2]))
        c = float(np.arctan2(-r[0, 1], r[0, 0]))
    else:  # gimbal lock: R = R_x(a ± c) R_y(±π/2); take c = 0
        a = float(np.arctan2(r[2, 1], r[1, 1]))
        c = 0.0
    return a, b, c


def euler_xyz_branches(r: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Both angle triples of ``r``: ``(a, b, c)`` with ``|b| ≤ π/2`` and ``(a+π, π−b, c+π)``.

    ``R_x(a+π) R_y(π−b) R_z(c+π) = R_x(a) R_y(b) R_z(c)`` because ``R_x(π) R_y(π−b) R_z(π) = R_y(b)``;
    a knee flexed beyond 90° needs the second branch.
    """
    a, b, c = euler_xyz_angles(r)
    return (a, b, c), (a + np.pi, np.pi - b, c + np.pi)


def angles_within(angles: tuple[float, ...], lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The branch and ``2π`` shift of each angle that violates ``[lower, upper]`` least, clipped into it."""
    best, best_v = None, np.inf
    a, b, c = angles
    for branch in ((a, b, c), (a + np.pi, np.pi - b, c + np.pi)):
        out = []
        viol = 0.0
        for ang, lo, hi in zip(branch, lower, upper):
            cands = ang + 2 * np.pi * np.arange(-2, 3)
            v = np.maximum(lo - cands, 0) + np.maximum(cands - hi, 0)
            k = int(np.argmin(v + 1e-9 * np.abs(cands)))
            out.append(float(np.clip(cands[k], lo, hi)))
            viol += float(v[k])
        if viol < best_v:
            best, best_v = out, viol
    return np.array(best)


def euler_xyz_angles_near(r: np.ndarray, near: np.ndarray, lower: np.ndarray,
                          upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles ``(F, 3)`` of ``(F, 3, 3)`` rotations inside ``[lower, upper]``, of both branches
    ``(a, b, c)``, ``(a + π, π − b, c + π)`` and every ``2π`` shift the nearest to ``near``, and
    ``(F,)`` True where such angles exist (elsewhere the rows are clipped and not exact)."""
    sb = np.clip(r[:, 0, 2], -1.0, 1.0)
    b = np.arcsin(sb)
    lock = np.abs(sb) >= 1.0 - 1e-12
    a = np.where(lock, np.arctan2(r[:, 2, 1], r[:, 1, 1]), np.arctan2(-r[:, 1, 2], r[:, 2, 2]))
    c = np.where(lock, 0.0, np.arctan2(-r[:, 0, 1], r[:, 0, 0]))
    best = np.zeros((len(r), 3))
    best_d = np.full(len(r), np.inf)
    two_pi = 2.0 * np.pi
    for br in (np.stack([a, b, c], 1), np.stack([a + np.pi, np.pi - b, c + np.pi], 1)):
        shifted = br + two_pi * np.round((near - br) / two_pi)
        shifted = np.where(shifted < lower - 1e-12, shifted + two_pi, shifted)
        shifted = np.where(shifted > upper + 1e-12, shifted - two_pi, shifted)
        inside = ((shifted >= lower - 1e-12) & (shifted <= upper + 1e-12)).all(axis=1)
        d = np.where(inside, ((shifted - near) ** 2).sum(axis=1), np.inf)
        take = d < best_d
        best[take], best_d[take] = shifted[take], d[take]
    return np.clip(best, lower, upper), np.isfinite(best_d)
