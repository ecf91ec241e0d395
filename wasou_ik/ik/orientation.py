"""Re-orienting the reference pose onto the kimono's visible joints (before the IK).

The copy baseline (§7.1) only *translates* the matched suit pose so that the heads coincide. When
the two performances lean or face differently (the sword takes: the matched suit pose faces the
kimono's by 30° or more for long stretches), the IK must then rotate the whole body through the
posture term's stiff core (root rotation, spine), which it rightly resists; the hidden hip and
legs stay where the suit had them. This module rotates the head-aligned reference rigidly about
the kimono's head ``h = X^c_re`` first, using only visible joints:

1. **Body axis** (lean): with ``u`` the unit vector from the reference's head to the point
   ``w_1 X_{f1} + w_2 X_{f2}`` of its feet (the rig's ``feet``; the ankles on ``paper25``) and ``v``
   the same on the kimono's targets, ``R_a`` is the minimal rotation taking ``u`` to ``v`` (axis
   ``u × v``, angle ``atan2(‖u × v‖, u·v)``). The feet weigh by how near their floor they are
   (:func:`foot_weights`): with ``h_f`` a foot's height above its floor (its 1 % height over the
   take, each take its own) and ``s`` the take's median ``h``,
   ``w_f ∝ ½ (1 / (1 + h^{ref}_f / s^{ref}) + 1 / (1 + h^c_f / s^c))``, the same on both sides so
   that ``u`` and ``v`` aim at one point of the body. A foot lifted in a kick swings the feet's
   midpoint and with it the axis, although the body leans on the standing foot.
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
4. **Split** (:class:`TrunkSplit`, what the pipeline does): the trunk takes a share ``f`` of the
   lean only, ``R_t = R_v(ψ) R_a^f`` (the lean's angle times ``f``, same axis): root
   ``t ← h + R_t (t − h)``, ``r ← R_t r``; the legs keep the full ``R``: each hip socket's Euler
   angles ``E ← r^{-1} R_t^{-1} R r E`` (the legs hang from the root with identity placements), so
   every leg segment turns by ``R`` in the world, hung from where the trunk put its socket. ``f``
   is measured in the suit take alone (:func:`trunk_share`): the least-squares slope of the trunk
   axis's (root → head) rotation on the body axis's rotation between each suit frame and its
   nearest neighbour in the visible joints (more than 0.5 s away), clipped to ``[0, 1]``: how
   much of the lean between two poses the matching would confuse is the trunk's. The five pairs'
   suit takes give 1.0 (walk, sword, dribble: slopes 1.03, 1.86, 1.03), 0.71 (dance), 0.76 (slow
   walk).

Frames without the kimono head or either ankle keep the head-aligned pose. The split turns the
hip sockets' angles without looking at the rig's joint limits; checked in session 8 on the five
shared pairs, it never puts a hip outside them: the only reference angles outside the IK's bounds
(knees and elbows on 1-66 frames of a pair, at most 0.033 rad beyond) are the same in the copy
pose, i.e. the suit take's own fit, and the IK's start point is clipped into the bounds.
Measured (whole takes, default matching, occluded MPJPE / copy): ``cmu_sword`` 08→09 0.588 → 0.463, ``cmu_131`` 01→02
0.472 → 0.461 (axis only: 0.530 and 0.456; yaw with ``γ = 0``: walk 0.69; ``γ`` = 2, 3, 4:
walk 0.477, 0.464, 0.460, sword 0.452, 0.463, 0.471; ``γ`` chosen as the smallest that keeps the
walk at or below its previous figure).

**The dance torso (issue 10), session 7.** Occluded MPJPE (mm) on walk / sword / dance / dribble /
slow walk, the dance's torso (hip, spine, neck, head top) against the copy's, mean ratio to copy;
before (rigid, feet midpoint): 42.65 / 37.81 / 69.10 / 20.44 / 13.08, torso 1.016, 0.3036.

* *Split with a fixed share* ``f`` (feet midpoint): ``f`` 0 (trunk not leaned at all): 43.24 /
  38.10 / 69.96 / 20.55 / 12.93 (1.054, 0.3055); 0.25: 43.00 / 38.06 / 68.46 / 20.45 / 12.94
  (0.992, 0.3033); 0.5: 42.82 / 37.99 / 68.51 / 20.41 / 12.99 (0.996, 0.3031); 0.75: 42.70 /
  37.89 / 68.69 / 20.40 / 13.03 (1.003, 0.3031). Leave-one-pair-out picks 0.25 / 0.5 / 0.75 / 0.5
  / 0.75 (walk … slow walk held out): dance held out 68.69, torso 1.003, walk 43.00. A share from
  the suit take instead (item 4): 42.65 / 37.81 / 68.66 / 20.44 / 13.04 (1.002, 0.3030); with the
  trunk axis ending at the neck 68.65 (1.001). The correlation of the two rotations (0.41-0.75,
  0.41 on the dance, 0.44 on the walk) does not tell the dance apart; the slope does.
* *Split, legs aimed at the full rotation's feet point* (a second rotation of the legs about the
  hip sockets' midpoint putting the feet where the rigid rotation had them), ``f`` 0: 43.38 /
  38.19 / 76.21 / 20.53 / 12.92 (1.213).
* *Feet weighted by their height* (item 1) with the midpoint's rigid rotation: 42.34 / 37.84 /
  68.80 / 20.52 / 13.04 (0.998, 0.3028); each side weighted by its own heights (``u`` and ``v``
  aim at different points of the body when the suit and the kimono lift different feet): 42.30 /
  38.03 / 69.09 / 20.47 / 13.00 (1.006, 0.3029).
* *Both* (shipped): **42.34 / 37.84 / 68.57 / 20.52 / 13.01**, dance torso **0.991**, mean ratio
  **0.3024**; no pair worse by more than 0.08 mm (the dribble). Nothing in it is chosen on the pairs:
  the weight's form and its scale (the take's median height) were fixed before measuring, the
  1 % floor is :mod:`.floor`'s. ``bench_accuracy`` (held-out τ, κ): fused 42.4 / 39.1 / 68.8 / 20.4 /
  13.0, worst group against copy the dance torso 0.98, σ coverage at the shipped τ 88.9 / 94.1 /
  94.0 / 97.0 / 89.6 %. The synthetic demo (``wasou-ik demo``, seeds 0-4; its suit-take shares
  0.41 on seed 0): 29.25 / 12.68 / 11.93 / 17.49 / 23.08 → 28.88 / 12.67 / 11.92 / 17.51 / 23.30 mm.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from ..units import m_to_mm, mm_to_m
from .floor import floor_heights
from .reference import ReferencePoses

#: Window of the yaw estimate (seconds) and the exponent γ of its confidence ρ.
YAW_WINDOW_S = 1.0
YAW_POWER = 3.0
#: Suit-take neighbours for :func:`trunk_share` are searched more than this far away (seconds).
SHARE_EXCLUDE_S = 0.5


def _unit(a: np.ndarray) -> np.ndarray:
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _project(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rows of ``a`` (…, 3) minus their component along the unit rows ``v`` (broadcast)."""
    return a - np.sum(a * v, axis=-1, keepdims=True) * v


def _heights_above_floor(feet_mm: np.ndarray) -> tuple[np.ndarray, float]:
    """``(K, 2)`` heights ``max(0, z − z_f)`` of two feet above their floors ``z_f`` (each foot's
    floor over the take, :func:`.floor.floor_heights`) and the take's scale ``s``: their median (≥ 1 mm)."""
    z = np.asarray(feet_mm, dtype=float)[..., 2]
    if not np.isfinite(z).any():
        return np.full(z.shape, np.nan), 1.0
    with np.errstate(invalid="ignore"):
        h = np.maximum(0.0, z - floor_heights(feet_mm))
    return h, max(float(np.nanmedian(h)), 1.0)


def foot_weights(ref_feet_mm: np.ndarray, kimono_feet_mm: np.ndarray) -> np.ndarray:
    """``(K, 2)`` weights ``w_f`` (rows sum to 1) of the two feet in the body axis (module docstring, 1).

    ``w_f ∝ ½ (1 / (1 + h^ref_f / s^ref) + 1 / (1 + h^c_f / s^c))`` with the heights ``h`` above
    each take's own floor and their scales ``s`` (:func:`_heights_above_floor`) for the reference
    (suit) and the kimono feet, ``(K, 2, 3)`` each. The same weights on both sides, so that ``u``
    and ``v`` aim at the same point of the body. Equal weights where a height is missing.
    """
    hr, sr = _heights_above_floor(ref_feet_mm)
    hk, sk = _heights_above_floor(kimono_feet_mm)
    w = 0.5 * (1.0 / (1.0 + hr / sr) + 1.0 / (1.0 + hk / sk))
    w = np.where(np.isfinite(w).all(axis=1, keepdims=True), w, 0.5)
    return w / w.sum(axis=1, keepdims=True)


def visible_frame_rotations(ref_mm: np.ndarray, targets_mm: np.ndarray, head: int, feet: tuple[int, int],
                            ref_head: int, ref_feet: tuple[int, int], ref_limbs: list[int], limbs: list[int],
                            fps: float, window_s: float = YAW_WINDOW_S,
                            power: float = YAW_POWER,
                            weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rotation vectors ``(K, 3)`` of ``R`` (module docstring) and a ``(K,)`` bool of frames rotated.

    ``ref_mm`` ``(K, J, 3)`` reference positions (rig columns ``ref_head``, ``ref_feet``,
    ``ref_limbs``); ``targets_mm`` ``(K, V, 3)`` kimono visible targets (columns ``head``, ``feet``,
    ``limbs``, in the same order as ``ref_limbs``). ``weights`` ``(K, 2)``: the feet's weights in
    the body axis (:func:`foot_weights`; ``None``: the midpoint). With ``ref_limbs`` empty the
    rotation is the lean ``R_a`` alone.
    """
    k = len(ref_mm)
    w = np.full((k, 2), 0.5) if weights is None else np.asarray(weights, dtype=float)
    u = w[:, :1] * ref_mm[:, ref_feet[0]] + w[:, 1:] * ref_mm[:, ref_feet[1]] - ref_mm[:, ref_head]
    v = w[:, :1] * targets_mm[:, feet[0]] + w[:, 1:] * targets_mm[:, feet[1]] - targets_mm[:, head]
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


@dataclass(frozen=True)
class TrunkSplit:
    """What the split re-orientation (module docstring, 4) needs: the trunk's ``share`` ``f`` of
    the lean (:func:`trunk_share`), the rig joints ``legs`` whose angles turn the legs (the root's
    children off the path to the reference joint), and the actor's CasADi ``fk`` and ``layout``
    (:class:`~wasou_ik.ik.layout.QLayout`) to write and evaluate the configurations."""

    share: float
    legs: tuple[str, ...]
    fk: object
    layout: object


def _min_rotvec(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation vectors of the minimal rotations taking the rows of ``a`` to the directions of ``b``."""
    a, b = _unit(a), _unit(b)
    ax = np.cross(a, b)
    s = np.linalg.norm(ax, axis=1)
    ang = np.arctan2(s, np.sum(a * b, axis=1))
    return np.where(s[:, None] > 1e-12, ax / np.maximum(s, 1e-12)[:, None] * ang[:, None], 0.0)


def trunk_share(suit_mm: np.ndarray, fps: float, joints: tuple[str, ...], visible: tuple[str, ...],
                reference_joint: str, feet: tuple[str, str], root: str,
                exclude_s: float = SHARE_EXCLUDE_S) -> float:
    """The trunk's share ``f ∈ [0, 1]`` of a body-axis lean, measured in the suit take alone.

    Each suit frame ``i`` is paired with its nearest neighbour ``n(i)`` in the visible joints
    relative to the reference joint (the matching's view of a pose), searched more than
    ``exclude_s`` away in time. ``a_i`` is the rotation vector of the minimal rotation taking the
    body axis (reference joint → feet midpoint) of frame ``i`` to that of ``n(i)``, ``b_i`` the
    same for the trunk axis (root → reference joint). ``f`` is the least-squares slope of ``b`` on
    ``a``, ``Σ a_i·b_i / Σ ‖a_i‖²``, clipped to ``[0, 1]``: how far two poses that look alike
    differ in trunk lean per radian of body-axis lean. ``1`` when no frame has a neighbour.
    """
    from scipy.spatial import cKDTree

    x = np.asarray(suit_mm, dtype=float)
    h = x[:, joints.index(reference_joint)]
    fm = 0.5 * (x[:, joints.index(feet[0])] + x[:, joints.index(feet[1])])
    hip = x[:, joints.index(root)]
    vis = [joints.index(j) for j in visible if j != reference_joint]
    feat = (x[:, vis] - h[:, None]).reshape(len(x), -1)
    good = np.flatnonzero(np.isfinite(feat).all(axis=1) & np.isfinite(hip).all(axis=1) & np.isfinite(fm).all(axis=1))
    gap = max(1, int(round(exclude_s * fps)))
    if len(good) < 2:
        return 1.0
    # the window |t_i - t_j| <= gap holds at most 2 gap + 1 frames, so the 2 gap + 2 nearest hold
    # the nearest frame outside it: exact at any rate (a fixed 64 was exact only up to 31 frames of
    # gap, 60 fps; the dance's suit take resampled to 120 fps gave f 0.28 against 0.71 at 60)
    kq = min(len(good), 2 * gap + 2)
    _, nn = cKDTree(feat[good]).query(feat[good], k=kq)
    nn = np.asarray(nn).reshape(len(good), kq)
    far = np.abs(good[nn] - good[:, None]) > gap
    has = far.any(axis=1)
    if not has.any():
        return 1.0
    i = good[has]
    j = good[nn[has, far[has].argmax(axis=1)]]
    a = _min_rotvec(fm[i] - h[i], fm[j] - h[j])
    b = _min_rotvec(h[i] - hip[i], h[j] - hip[j])
    den = float(np.sum(a * a))
    return 1.0 if den <= 0 else float(np.clip(np.sum(a * b) / den, 0.0, 1.0))


def _split(ref: ReferencePoses, ok: np.ndarray, pivot_mm: np.ndarray, full: Rotation, trunk: Rotation,
           split: TrunkSplit) -> ReferencePoses:
    """The configurations of module docstring, 4 on the frames ``ok``: root by ``R_t`` about the pivot,
    the leg joints' angles so that each leg's world orientation turns by the full ``R``."""
    from .kinematics import batch_positions_mm
    from .reference import _nearest_branch

    q = np.array(ref.q, dtype=float)
    r0 = Rotation.from_quat(q[ok, 3:7])
    t = m_to_mm(q[ok, 0:3])
    q[ok, 0:3] = mm_to_m(pivot_mm + trunk.apply(t - pivot_mm))
    q[ok, 3:7] = (trunk * r0).as_quat()
    rel = r0.inv() * trunk.inv() * full * r0  # E' = r^-1 R_t^-1 R r E (the legs hang from the root)
    idx = np.flatnonzero(ok)
    by_joint = {t_.joint: t_ for t_ in split.layout.triplets}
    for j in split.legs:
        tr = by_joint[j]
        cols = list(tr.q_index)
        seq = tr.axes.upper()
        new = (rel * Rotation.from_euler(seq, q[np.ix_(idx, cols)])).as_euler(seq)
        q[np.ix_(idx, cols)] = _nearest_branch(new, q[np.ix_(idx, cols)])
    pos = np.array(ref.positions_mm, dtype=float)
    pos[ok] = batch_positions_mm(split.fk, q[ok])
    return replace(ref, q=q, positions_mm=pos)


def align_to_visible(ref: ReferencePoses, targets_mm: np.ndarray, joints: tuple[str, ...],
                     visible: tuple[str, ...], fps: float, *, reference_joint: str,
                     feet: tuple[str, str] | None, window_s: float = YAW_WINDOW_S,
                     power: float = YAW_POWER, floor_weights: bool = True,
                     split: TrunkSplit | None = None) -> ReferencePoses:
    """The reference poses rotated rigidly about the kimono's head onto its visible joints.

    ``reference_joint`` and ``feet`` are the rig's (:attr:`wasou_ik.rig.Rig.reference`,
    :attr:`~wasou_ik.rig.Rig.feet`, the rig file's ``feet``). Returns ``ref`` unchanged when
    ``feet`` is ``None`` (the rig names none: :meth:`~wasou_ik.rig.Rig.ik_defaults_warning` says so)
    or when the reference joint or a foot is not visible. ``targets_mm`` is ``(K, V, 3)`` in the
    order of ``visible`` (NaN = missing). ``floor_weights``: the body axis aims at the feet weighted
    by :func:`foot_weights` (``False``: their midpoint). ``split`` with a share below 1: the trunk
    takes that share of the lean and the legs the rest (module docstring, 4); ``None``: rigid.
    """
    if feet is None or reference_joint not in visible or any(f not in visible for f in feet):
        return ref
    vis = list(visible)
    limbs = [j for j in vis if j != reference_joint]
    tg = np.asarray(targets_mm, dtype=float)
    cols = (vis.index(reference_joint), (vis.index(feet[0]), vis.index(feet[1])),
            joints.index(reference_joint), (joints.index(feet[0]), joints.index(feet[1])))
    weights = None
    if floor_weights:
        weights = foot_weights(ref.positions_mm[:, list(cols[3])], tg[:, list(cols[1])])
    rotvec, ok = visible_frame_rotations(
        ref.positions_mm, tg, *cols, [joints.index(j) for j in limbs], [vis.index(j) for j in limbs], fps,
        window_s, power, weights)
    ok &= ~ref.aligned_by_offset
    if not ok.any():
        return ref
    if split is not None and split.share < 1.0 and split.legs:
        lean, _ = visible_frame_rotations(ref.positions_mm, tg, *cols, [], [], fps, window_s, power, weights)
        full = Rotation.from_rotvec(rotvec[ok])
        yaw = full * Rotation.from_rotvec(lean[ok]).inv()
        trunk = yaw * Rotation.from_rotvec(split.share * lean[ok])
        return _split(ref, ok, tg[ok, vis.index(reference_joint)], full, trunk, split)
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


def trunk_legs(rig) -> tuple[str, ...]:
    """The root's children that do not lead to the reference joint (the hip sockets on paper25)."""
    up, j = set(), rig.reference
    while j is not None:
        up.add(j)
        j = rig.parent(j)
    return tuple(c for c in rig.children(rig.root) if c not in up)
