"""The reference pose of every kimono frame (paper §7.1).

For kimono frame ``n_c`` the correspondence gives a fractional suit time ``s = n_m + w``
(``0 ≤ w < 1``). The reference configuration ``θ_M(s)`` interpolates the fitted suit
configurations of frames ``n_m`` and ``n_m + 1`` properly on rotations:

* root translation: ``t(s) = (1 − w) t(n_m) + w t(n_m + 1)``;
* root orientation: ``slerp(r(n_m), r(n_m + 1); w)`` of the unit quaternions;
* each rig joint's intrinsic XYZ Euler triplet ``(θ_x, θ_y, θ_z)``: converted to the quaternion
  of ``R_x(θ_x) R_y(θ_y) R_z(θ_z)``, slerped, and converted back to the Euler branch nearest to the
  linear interpolation of the two triplets (of the two Tait-Bryan solutions
  ``(a, b, c)`` and ``(a + π, π − b, c + π)``, each angle shifted by ``2πk``), so that the angles
  stay continuous and within the joint limits where the suit's were.

When the matching found the kimono take turned by ``ψ`` about the vertical (``kimono ≈ R_z(ψ)
suit + offset``, :mod:`matching.alignment`), the pose is first turned the same way: root
translation ``t ← R_z(ψ) t`` and root orientation ``r ← R_z(ψ) r`` (so every joint moves by
``R_z(ψ)``). The pose is then translated rigidly so that the reference joint ``j_re`` (the head)
lands on the kimono's measured head: ``t ← t + (X^c_re − X^m_re(θ_M(s)))``. When the kimono's
head is missing in a frame, the matching's global offset is used instead and the frame is
marked ``aligned_by_offset``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError
from ..units import mm_to_m
from .kinematics import batch_positions_mm
from .layout import QLayout


@dataclass(frozen=True)
class ReferencePoses:
    """Reference configuration per kimono frame.

    Attributes
    ----------
    q:
        ``(K, nq)`` head-aligned reference configurations.
    positions_mm:
        ``(K, J, 3)`` their joint positions (the copy baseline of §7.1).
    suit_time:
        ``(K,)`` fractional suit frame numbers used.
    aligned_by_offset:
        ``(K,)`` bool: the kimono head was missing; aligned by the global offset instead.
    """

    q: np.ndarray
    positions_mm: np.ndarray
    suit_time: np.ndarray
    aligned_by_offset: np.ndarray


def _quat_slerp(q0: np.ndarray, q1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Row-wise slerp of unit quaternions (any component order; the shortest arc)."""
    q0 = q0 / np.linalg.norm(q0, axis=1, keepdims=True)
    q1 = q1 / np.linalg.norm(q1, axis=1, keepdims=True)
    dot = np.sum(q0 * q1, axis=1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.abs(dot)
    omega = np.arccos(np.clip(dot, -1.0, 1.0))
    so = np.sin(omega)
    small = so < 1e-9
    a = np.where(small, 1.0 - w, np.sin((1.0 - w) * omega) / np.where(small, 1.0, so))
    b = np.where(small, w, np.sin(w * omega) / np.where(small, 1.0, so))
    out = a[:, None] * q0 + b[:, None] * q1
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _nearest_branch(euler: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Of the two Tait-Bryan solutions of each row, wrapped by ``2πk``, the one nearest ``guess``."""
    alt = np.stack([euler[:, 0] + np.pi, np.pi - euler[:, 1], euler[:, 2] + np.pi], axis=1)
    cands = []
    for e in (euler, alt):
        e = guess + (e - guess + np.pi) % (2 * np.pi) - np.pi
        cands.append(e)
    d0 = np.sum((cands[0] - guess) ** 2, axis=1)
    d1 = np.sum((cands[1] - guess) ** 2, axis=1)
    return np.where((d1 < d0)[:, None], cands[1], cands[0])


def interpolate_q(q_suit: np.ndarray, suit_first_frame: int, suit_time: np.ndarray, layout: QLayout) -> np.ndarray:
    """``(K, nq)`` configurations at fractional suit frame numbers ``suit_time``.

    ``q_suit`` is ``(Nm, nq)`` with row ``i`` = suit frame ``suit_first_frame + i``. Times are
    clamped to the suit take. Rows of ``q_suit`` that are NaN (frames the suit fit could not
    solve) are replaced by the nearest solved frame.
    """
    q_suit = np.asarray(q_suit, dtype=float)
    good = np.isfinite(q_suit).all(axis=1)
    if not good.any():
        raise InputError("suit fit", "q", "no suit frame has a fitted configuration")
    if not good.all():
        idx = np.flatnonzero(good)
        nearest = idx[np.abs(np.arange(len(q_suit))[:, None] - idx[None, :]).argmin(axis=1)]
        q_suit = q_suit[nearest]
    s = np.clip(np.asarray(suit_time, dtype=float) - suit_first_frame, 0.0, len(q_suit) - 1)
    lo = np.floor(s).astype(np.int64)
    hi = np.minimum(lo + 1, len(q_suit) - 1)
    w = s - lo
    a, b = q_suit[lo], q_suit[hi]
    out = a * (1.0 - w[:, None]) + b * w[:, None]  # translation (and fallback for lone revolutes)
    out[:, 3:7] = _quat_slerp(a[:, 3:7], b[:, 3:7], w)
    for t in layout.triplets:
        if len(t.axes) != 3 or len(set(t.axes)) != 3:
            continue  # lone revolutes: linear interpolation is exact on a single axis
        cols = list(t.q_index)
        seq = t.axes.upper()  # intrinsic
        ra = Rotation.from_euler(seq, a[:, cols])
        rb = Rotation.from_euler(seq, b[:, cols])
        qa, qb = ra.as_quat(), rb.as_quat()
        qs = _quat_slerp(qa, qb, w)
        e = Rotation.from_quat(qs).as_euler(seq)
        guess = out[:, cols]
        out[:, cols] = _nearest_branch(e, guess)
    return out


def reference_poses(fk: ca.Function, layout: QLayout, q_suit: np.ndarray, suit_first_frame: int,
                    suit_time: np.ndarray, kimono_ref_mm: np.ndarray, ref_index: int,
                    offset_mm: np.ndarray | None = None, yaw_deg: float = 0.0) -> ReferencePoses:
    """Head-aligned reference poses for ``K`` kimono frames.

    ``yaw_deg`` is the matching's turn about the vertical (z) axis (see the module docstring).

    ``kimono_ref_mm`` is ``(K, 3)``: the kimono's measured reference joint (NaN where missing);
    ``ref_index`` is that joint's column in the FK output (rig order).
    """
    q = interpolate_q(q_suit, suit_first_frame, suit_time, layout)
    if yaw_deg:
        turn = Rotation.from_euler("z", float(yaw_deg), degrees=True)
        q[:, 0:3] = turn.apply(q[:, 0:3])
        q[:, 3:7] = (turn * Rotation.from_quat(q[:, 3:7])).as_quat()  # (x, y, z, w), as the layout
    pos = batch_positions_mm(fk, q)
    target = np.asarray(kimono_ref_mm, dtype=float)
    missing = ~np.isfinite(target).all(axis=1)
    shift = target - pos[:, ref_index]
    off = np.zeros(3) if offset_mm is None else np.asarray(offset_mm, dtype=float)
    shift[missing] = off
    q[:, 0:3] += mm_to_m(shift)
    pos = pos + shift[:, None, :]
    return ReferencePoses(q=q, positions_mm=pos, suit_time=np.asarray(suit_time, dtype=float),
                          aligned_by_offset=missing)
