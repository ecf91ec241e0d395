"""Re-orienting the reference pose onto the kimono's visible joints (before the IK).

The copy baseline (§7.1) only *translates* the matched suit pose so that the heads coincide. When
the two performances lean or face differently (the sword takes: the matched suit pose faces the
kimono's by 30° or more for long stretches), the IK must then rotate the whole body through the
posture term's stiff core (root rotation, spine), which it rightly resists; the hidden hip and
legs stay where the suit had them. This module rotates the head-aligned reference rigidly about
the kimono's head ``h = X^c_re`` first, using only visible joints:

1. **Body axis** (lean): with ``u`` the unit vector from the reference's head to the midpoint of
   its feet (the rig's ``feet``; the ankles on ``paper25``) and ``v`` the same on the kimono's targets, ``R_a`` is the minimal rotation taking
   ``u`` to ``v`` (axis ``u × v``, angle ``atan2(‖u × v‖, u·v)``).
2. **Facing** (yaw about ``v``): with head-relative limb vectors ``p_j = R_a (X^ref_j − X^ref_h)``
   and ``k_j = X^c_j − X^c_h`` (``j`` ∈ visible joints other than the head) projected onto the
   plane normal to ``v`` (``p̃_j``, ``k̃_j``), the least-squares yaw over a window ``W`` of frames
   (``window_s`` seconds, centred) is

   .. math::

       ψ^* = \\operatorname{atan2}(N, C),\\quad N = \\sum_{W} \\sum_j (p̃_j × k̃_j)·v,\\quad
       C = \\sum_W \\sum_j p̃_j·k̃_j .

   It is trusted by how much of the misfit it explains: with ``S = Σ_W Σ_j ‖p̃_j‖² + ‖k̃_j‖²``
   the residual ``Σ‖R_ψ p̃ − k̃‖² = S − 2(C cos ψ + N sin ψ)`` drops from ``S − 2C`` to
   ``S − 2√(N² + C²)``, a relative reduction ``ρ = 2(√(N²+C²) − C)/(S − 2C) ∈ [0, 1]``; the
   applied yaw is ``ψ = ρ^γ ψ^*`` (``γ = power``). A real facing difference (sword) is explained
   well by one rotation (ρ near 1); limb swing with a small phase error (walk) is not (ρ small),
   and is left to the IK.
3. ``R = R_v(ψ) R_a``; every reference joint ``X ← h + R (X − h)``, root ``t ← h + R (t − h)``,
   root orientation ``r ← R r``. Joint angles are unchanged.

Frames without the kimono head or either ankle keep the head-aligned pose. Measured (whole takes,
default matching, occluded MPJPE / copy): ``cmu_sword`` 08→09 0.588 → 0.463, ``cmu_131`` 01→02
0.472 → 0.461 (axis only: 0.530 and 0.456; yaw with ``γ = 0``: walk 0.69; ``γ`` = 2, 3, 4:
walk 0.477, 0.464, 0.460, sword 0.452, 0.463, 0.471; ``γ`` chosen as the smallest that keeps the
walk at or below its previous figure).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from ..units import m_to_mm, mm_to_m
from .reference import ReferencePoses

#: Window of the yaw estimate (seconds) and the exponent γ of its confidence ρ.
YAW_WINDOW_S = 1.0
YAW_POWER = 3.0


def _unit(a: np.ndarray) -> np.ndarray:
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _project(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rows of ``a`` (…, 3) minus their component along the unit rows ``v`` (broadcast)."""
    return a - np.sum(a * v, axis=-1, keepdims=True) * v


def visible_frame_rotations(ref_mm: np.ndarray, targets_mm: np.ndarray, head: int, feet: tuple[int, int],
                            ref_head: int, ref_feet: tuple[int, int], ref_limbs: list[int], limbs: list[int],
                            fps: float, window_s: float = YAW_WINDOW_S,
                            power: float = YAW_POWER) -> tuple[np.ndarray, np.ndarray]:
    """Rotation vectors ``(K, 3)`` of ``R`` (module docstring) and a ``(K,)`` bool of frames rotated.

    ``ref_mm`` ``(K, J, 3)`` reference positions (rig columns ``ref_head``, ``ref_feet``,
    ``ref_limbs``); ``targets_mm`` ``(K, V, 3)`` kimono visible targets (columns ``head``, ``feet``,
    ``limbs``, in the same order as ``ref_limbs``).
    """
    k = len(ref_mm)
    u = 0.5 * (ref_mm[:, ref_feet[0]] + ref_mm[:, ref_feet[1]]) - ref_mm[:, ref_head]
    v = 0.5 * (targets_mm[:, feet[0]] + targets_mm[:, feet[1]]) - targets_mm[:, head]
    ok = np.isfinite(u).all(axis=1) & np.isfinite(v).all(axis=1)
    ok &= (np.linalg.norm(np.nan_to_num(u), axis=1) > 1e-6) & (np.linalg.norm(np.nan_to_num(v), axis=1) > 1e-6)
    rotvec = np.zeros((k, 3))
    if not ok.any():
        return rotvec, ok
    uu, vv = _unit(u[ok]), _unit(v[ok])
    axis = np.cross(uu, vv)
    s = np.linalg.norm(axis, axis=1)
    ang = np.arctan2(s, np.sum(uu * vv, axis=1))
    rv = np.where(s[:, None] > 1e-12, axis / np.maximum(s, 1e-12)[:, None] * ang[:, None], 0.0)
    r_axis = Rotation.from_rotvec(rv)
    # facing: per-frame sums N_i, C_i, S_i over the limbs, then windowed
    n_i = np.zeros(k)
    c_i = np.zeros(k)
    s_i = np.zeros(k)
    idx = np.flatnonzero(ok)
    for rj, tj in zip(ref_limbs, limbs):
        p = r_axis.apply(ref_mm[idx, rj] - ref_mm[idx, ref_head])
        q = targets_mm[idx, tj] - targets_mm[idx, head]
        good = np.isfinite(p).all(axis=1) & np.isfinite(q).all(axis=1)
        pt, qt = _project(np.nan_to_num(p), vv), _project(np.nan_to_num(q), vv)
        n_i[idx] += np.where(good, np.sum(np.cross(pt, qt) * vv, axis=1), 0.0)
        c_i[idx] += np.where(good, np.sum(pt * qt, axis=1), 0.0)
        s_i[idx] += np.where(good, np.sum(pt * pt, axis=1) + np.sum(qt * qt, axis=1), 0.0)
    w = max(1, int(round(window_s * fps)))
    ker = np.ones(w)
    n_w, c_w, s_w = (np.convolve(a, ker, mode="same") for a in (n_i, c_i, s_i))
    hyp = np.hypot(n_w, c_w)
    rho = np.clip(2.0 * (hyp - c_w) / np.maximum(s_w - 2.0 * c_w, 1e-9), 0.0, 1.0)
    yaw = np.arctan2(n_w, c_w) * rho**power
    r_yaw = Rotation.from_rotvec(vv * yaw[idx, None])
    rotvec[idx] = (r_yaw * r_axis).as_rotvec()
    return rotvec, ok


def align_to_visible(ref: ReferencePoses, targets_mm: np.ndarray, joints: tuple[str, ...],
                     visible: tuple[str, ...], fps: float, *, reference_joint: str,
                     feet: tuple[str, str] | None, window_s: float = YAW_WINDOW_S,
                     power: float = YAW_POWER) -> ReferencePoses:
    """The reference poses rotated rigidly about the kimono's head onto its visible joints.

    ``reference_joint`` and ``feet`` are the rig's (:attr:`wasou_ik.rig.Rig.reference`,
    :attr:`~wasou_ik.rig.Rig.feet`, the rig file's ``feet``). Returns ``ref`` unchanged when
    ``feet`` is ``None`` (the rig names none: :meth:`~wasou_ik.rig.Rig.ik_defaults_warning` says so)
    or when the reference joint or a foot is not visible. ``targets_mm`` is ``(K, V, 3)`` in the
    order of ``visible`` (NaN = missing).
    """
    if feet is None or reference_joint not in visible or any(f not in visible for f in feet):
        return ref
    vis = list(visible)
    limbs = [j for j in vis if j != reference_joint]
    tg = np.asarray(targets_mm, dtype=float)
    rotvec, ok = visible_frame_rotations(
        ref.positions_mm, tg, vis.index(reference_joint), (vis.index(feet[0]), vis.index(feet[1])),
        joints.index(reference_joint), (joints.index(feet[0]), joints.index(feet[1])),
        [joints.index(j) for j in limbs], [vis.index(j) for j in limbs], fps, window_s, power)
    ok &= ~ref.aligned_by_offset
    if not ok.any():
        return ref
    rot = Rotation.from_rotvec(rotvec[ok])
    h = tg[ok, vis.index(reference_joint)]  # (n, 3) pivot: the kimono head (= reference head)
    pos = np.array(ref.positions_mm, dtype=float)
    q = np.array(ref.q, dtype=float)
    rel = pos[ok] - h[:, None, :]
    n, j = rel.shape[:2]
    pos[ok] = h[:, None, :] + rot[np.repeat(np.arange(n), j)].apply(rel.reshape(-1, 3)).reshape(n, j, 3)
    t = m_to_mm(q[ok, 0:3])
    q[ok, 0:3] = mm_to_m(h + rot.apply(t - h))
    q[ok, 3:7] = (rot * Rotation.from_quat(q[ok, 3:7])).as_quat()
    return replace(ref, q=q, positions_mm=pos)
