"""Knees and elbows in the suit fit: a hinge turns about its flexion axis, on its continuous branch.

Joint positions do not fix every angle. A hinge ``h`` (knee, elbow:
:func:`wasou_ik.actor.initial_pose.hinge_joints`) whose parent ``p`` (hip joint, shoulder) has no
other child and which has one child ``c`` (ankle, wrist) can be turned about the bone ``p → h`` by
any ``α`` and about the bone ``h → c`` by any ``γ``, and no joint moves: with ``a`` the unit rest
direction of ``h`` in ``p``'s frame and ``a'`` that of ``c`` in ``h``'s,

.. math::

    R_p' = R_p \\mathrm{Rot}(a, α), \\qquad R_h' = \\mathrm{Rot}(a, α)^{\\mathsf T} R_h \\mathrm{Rot}(a', γ),
    \\qquad R_c' = \\mathrm{Rot}(a', γ)^{\\mathsf T} R_c

keeps ``h``'s offset, ``c``'s offset and ``c``'s world rotation (hence the foot or hand and every
joint below). A rig that gives its knees ±45° of side angles (paper25) leaves the fit free to
put any of the thigh's twist into the knee's roll; a frame-by-frame fit
(:mod:`wasou_ik.actor.suit_fit`) then keeps whatever its warm start drifted to. The same suit
take fitted at 60 and at 120 fps came out up to 157° apart at the dance's right hip, 73° at its
knee, 119° at the shoulders, with every joint within a micrometre, and the kimono IK's posture
term, which pulls the hidden angles towards the matched suit frame's (:mod:`wasou_ik.ik.posture`),
got another prior from the rate alone (``scripts/bench_invariance.py``: the dance +4.5 % with both
takes at 120 fps).

**Pure flexion** (:func:`pure_hinges`). Where the bones are collinear at rest and perpendicular to
the hinge's flexion axis ``b`` (the hinge's limited angle of widest range,
:func:`wasou_ik.actor.initial_pose.hinge_axis`; paper25's knees and elbows), every ``R_h`` has the
proper Euler decomposition about ``(a, b, a)``,

.. math::

    R_h = \\mathrm{Rot}(a, α)\\, \\mathrm{Rot}(b, β)\\, \\mathrm{Rot}(a, γ), \\qquad
    \\tilde R = B^{\\mathsf T} R_h B = R_z(α) R_y(β) R_z(γ), \\quad B = [\\,b × a,\\ b,\\ a\\,],

``β = arccos R̃_{33}``, ``α = atan2(R̃_{23}, R̃_{13})``, ``γ = atan2(R̃_{32}, −R̃_{31})`` (the other
solution ``(α + π, −β, γ + π)``; at ``sin β = 0`` only ``α + γ`` is defined and ``γ = 0``). The
hinge keeps ``Rot(b, β)``, its flexion and nothing else; the parent takes ``Rot(a, α)`` (the thigh's
or upper arm's own twist) and the child ``Rot(a, γ)`` (a child without angles, the wrist, drops
it: nothing hangs below). ``β`` is the one of the two solutions inside the hinge's range; where
both are (``|β|`` within the knee's −10° of hyperextension), the one nearer the fitted angle, and
the continuity below decides. A frame whose parent or child would leave its limits keeps its
fit. **Near the straight hinge** the split is not observable: a knee within 0.04° of straight
leaves the plane to a 0.3 mm offset of the ankle, and the hip would turn by 90° from one frame to
the next. Where the child lies less than :data:`PLANE_MIN_MM` (5 mm, the paper's d) off the line of
the parent's bone, the parent's twist ``α'`` is interpolated in time (the frame numbers, so at any
rate alike) between the frames that fix it, and the hinge keeps the difference ``δ = α − α'`` as a
flexion about its turned axis, ``R_h' = Rot(a, δ) Rot(b, β) Rot(a, −δ)``, ``R_c' = Rot(a, δ + γ) R_c``
(its side angles are at most about ``β``, small there; the joints stay where they were). This is what the rig's limits say a knee is (side angles an allowance, not a pose), it is
a function of the frame's joint positions alone, and it takes 10 ms per take.

**The two branches of a nearly straight hinge.** The half turns ``A = Rot(a, π)``,
``B = Rot(a', π)`` (``α = γ = π`` above) give the pure hinge ``−β``: the thigh or upper arm turned
half about its own bone and the knee bent the other way, which the limits admit only where
``|β|`` is inside both bounds, near the straight hinge,

.. math::

    R_p' = R_p A, \\qquad R_h' = A^{\\mathsf T} R_h B, \\qquad R_c' = B^{\\mathsf T} R_c.

A fit can come out of a restart on the other branch and carry it on by its warm start (the slow
walk's suit take resampled to 120 fps: 26 frames with the right thigh turned beyond 90°, then 55
frames of the kimono IK's reference inherited it; ``scripts/bench_invariance.py``), and the kimono
IK's posture term then pulls the hidden knee towards a pose the actor never took.

**Which branch: the continuous path** (:func:`continuous_branches`). Per hinge, every frame has
the fitted branch ``b = 0`` and, where it is exact within the limits, the other ``b = 1``. The
choice ``b(n)`` minimises the motion of the three rotations,

.. math::

    E(b) = \\sum_n \\sum_{i ∈ \\{p, h, c\\}} ∠\\big(R_i^{b(n−1)}(n−1), R_i^{b(n)}(n)\\big)^2,

(``∠`` the geodesic angle), by dynamic programming over the two states (ties: the smaller
``Σ θ²`` of the three joints' Euler angles, each wrapped to ``(−π, π]``, summed over the path, i.e.
the branch nearer the rest pose; it enters at weight :data:`TIE`, so that rounding in the motion
term cannot decide instead). A half turn between neighbouring frames costs about ``π²``, a
frame's true motion a few degrees, so the path crosses to the other branch only where the
fitted one jumps by a half turn and back. A frame without a fit (``NaN``) cuts the path. Where a
fit never jumps, the fitted path itself is the minimum and nothing changes.

**Measured** (session 13, five shared pairs; the fit's joint positions unchanged to 1e-12 mm).
``evaluate``, occluded MPJPE walk / sword / dance / dribble / slow walk: 42.34 / 37.55 / 66.80 /
20.14 / 11.76 → 41.57 / 37.37 / 66.92 / 20.12 / 11.76 mm, mean ratio to copy 0.2936 → 0.2920 (the
continuity alone: the dance 66.79, the rest bit-identical); ``bench_accuracy`` leave-one-pair-out
fused 0.295 → 0.293, the matched-pose IK alone 0.423 → 0.418, the dance's torso 0.98 → 0.91 of
copy. ``bench_invariance`` (the same pair at another rate): the dance with both takes at 120 fps
1.0440 → 0.9996 of the recorded rate's figure, its second take alone at 120 1.0147 → 0.9994, the
slow walk with both at 120 1.1016 → 0.9986; the worst rate variant is now the walk's suit at 60 fps,
1.0144. The sword's references with a knee or elbow angle within 1° of its bound: 79 → 0 of 750
frames. Without :data:`PLANE_MIN_MM` (the frame's own split wherever ``sin β > 0``) the walk's and
the slow walk's hips turned by 90° from one frame to the next on 2-4 frames where the knee is
within 0.04° of straight (a 0.3 mm offset deciding the plane), walk 41.65 mm; at 2 mm and at
10 mm every figure is as at 5. The rule "the branch nearer the rest pose on every frame" instead
of the continuity moved the dance's fit onto another path: 66.80 → 67.09 (session 12).

Not adopted (branch ``twist13-exp``, measured before the pure hinge, not with it): every joint
with one child turned about that bone (``R_j Rot(u, φ)``, the child ``Rot(u, φ)ᵀ R_c``, every joint
in place) to the split with the least total rotation ``Σ (3 − tr R)`` (closed form per pair,
coordinate ascent then Newton). The fit's free twists are large (the dance's suit fitted at 60
and at 120 fps: up to 175° apart at the right ankle and toe, 118° at the shoulders, every joint
within a micrometre) and the split removes them (median 0.00°, ≤ 8 frames over 10°), so the
dance's rate variants agree within 0.06 % (both at 120 fps 1.0447 → 1.0006). But the least
rotation rests the knees' and elbows' side angles on their ±45° bounds (the sword's references:
79 → 276 of 750 frames within 1° of a bound), the IK is 10 % slower per frame, and the five pairs
as recorded lose a little: 42.68 / 37.29 / 66.89 / 20.17 / 11.74 mm (mean ratio 0.2935 → 0.2941;
weighted by the rig's posture weights 0.2940; the free joints only 0.2947).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..units import m_to_mm
from .euler import angles_within, euler_xyz_angles, euler_xyz_angles_near, euler_xyz_matrices, euler_xyz_matrix
from .initial_pose import _euler_ids, hinge_axis, hinge_joints, rest_offsets
from .model import ActorModel

log = logging.getLogger(__name__)

#: Weight of the rest term ``Σ θ²`` against the motion term in :func:`continuous_branches`: a tie-break.
TIE = 1e-9

#: A frame fixes a hinge's twist where the child lies at least this far (mm) off the line of the
#: parent's bone: the paper's d, within which two positions are the same.
PLANE_MIN_MM = 5.0


@dataclass(frozen=True)
class HingeFlip:
    """One hinge of the rig whose parent has it as its only child and which has one child (module
    docstring): ``q`` indices of the Euler angles of the parent ``p``, the hinge ``h`` and its child
    ``c`` (``None``: a child without angles), and the half turns ``A``, ``B`` of its second branch."""

    hinge: str
    ids_p: tuple[int, int, int]
    ids_h: tuple[int, int, int]
    ids_c: tuple[int, int, int] | None
    a: np.ndarray
    b: np.ndarray

    @property
    def groups(self) -> list[tuple[int, int, int]]:
        """The angle triples this flip changes, parent first."""
        return [self.ids_p, self.ids_h] + ([self.ids_c] if self.ids_c is not None else [])


@dataclass(frozen=True)
class BranchChoice:
    """What :func:`continuous_branches` did: the new ``q`` and the frames moved per hinge."""

    q: np.ndarray
    flipped: dict[str, np.ndarray]

    @property
    def n_flipped(self) -> int:
        """Frame-hinge pairs moved to the other branch."""
        return int(sum(len(v) for v in self.flipped.values()))


def _axis_rot(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``(F, 3, 3)`` ``Rot(axis, angle)`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    return c * np.eye(3) + s * k + (1.0 - c) * np.outer(axis, axis)


def half_turn(u: np.ndarray) -> np.ndarray:
    """``Rot(u, π) = 2 û ûᵀ − I``."""
    v = np.asarray(u, float) / np.linalg.norm(u)
    return _axis_rot(v, np.array([np.pi]))[0]


def hinge_flips(actor: ActorModel) -> list[HingeFlip]:
    """The hinges of ``actor`` that have a second branch (module docstring): parent with that one
    child, one child of its own, non-zero rest bones."""
    rig = actor.rig
    rest = rest_offsets(actor)
    out = []
    for h in sorted(hinge_joints(actor)):
        p = rig.parent(h)
        kids = rig.children(h)
        if p is None or rig.children(p) != (h,) or len(kids) != 1:
            continue
        ids_p, ids_h, ids_c = _euler_ids(actor, p), _euler_ids(actor, h), _euler_ids(actor, kids[0])
        if ids_p is None or ids_h is None or np.linalg.norm(rest[h]) < 1e-9 or np.linalg.norm(rest[kids[0]]) < 1e-9:
            continue
        out.append(HingeFlip(h, tuple(ids_p), tuple(ids_h), None if ids_c is None else tuple(ids_c),
                             half_turn(rest[h]), half_turn(rest[kids[0]])))
    return out


def _wrapped_sq(angles: np.ndarray) -> float:
    """``Σ θ²`` with each angle wrapped to ``(−π, π]``."""
    w = (np.asarray(angles, float) + np.pi) % (2 * np.pi) - np.pi
    return float(np.sum(w * w))


def _geodesic_sq(r1: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """``∠(R_1, R_2)²`` of ``(…, 3, 3)`` stacks: the squared angle of ``R_1ᵀ R_2``."""
    c = np.clip((np.einsum("...ij,...ij->...", r1, r2) - 1.0) / 2.0, -1.0, 1.0)
    return np.arccos(c) ** 2


def _turned(flip: HingeFlip, mats: list[np.ndarray]) -> list[np.ndarray]:
    """The other branch's rotations ``[R_p A, Aᵀ R_h B, Bᵀ R_c]`` of ``(…, 3, 3)`` stacks."""
    out = [mats[0] @ flip.a, flip.a.T @ mats[1] @ flip.b]
    return out + ([flip.b.T @ mats[2]] if flip.ids_c is not None else [])


def other_branch(actor: ActorModel, flip: HingeFlip, q: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]] | None:
    """``(q', [R_p', R_h', R_c'])``: the other branch of ``flip`` at ``q``, or ``None`` where it
    does not exist within the joint limits (an angle would have to be clipped)."""
    new = _turned(flip, [euler_xyz_matrix(*q[list(ids)]) for ids in flip.groups])
    out = np.array(q, dtype=float)
    for ids, r in zip(flip.groups, new):
        ang = angles_within(euler_xyz_angles(r), actor.lower[list(ids)], actor.upper[list(ids)])
        if not np.allclose(euler_xyz_matrix(*ang), r, atol=1e-9):
            return None
        out[list(ids)] = ang
    return out, new


def _may_exist(actor: ActorModel, flip: HingeFlip, turned: list[np.ndarray], q: np.ndarray) -> np.ndarray:
    """``(F,)``: frames where every turned rotation has Euler angles inside the limits (a cheap
    vectorised filter in front of :func:`other_branch`, which decides)."""
    ok = np.ones(turned[0].shape[0], dtype=bool)
    for ids, r in zip(flip.groups, turned):
        ok &= euler_xyz_angles_near(r, q[:, list(ids)], actor.lower[list(ids)], actor.upper[list(ids)])[1]
    return ok


def continuous_branches(actor: ActorModel, q: np.ndarray, flips: list[HingeFlip] | None = None) -> BranchChoice:
    """``q`` ``(F, nq)`` with each hinge on the continuous path of its two branches (module
    docstring); the joint positions of every frame are unchanged."""
    q = np.array(q, dtype=float)
    flips = hinge_flips(actor) if flips is None else flips
    moved: dict[str, np.ndarray] = {}
    nf = q.shape[0]
    fitted = np.isfinite(q).all(axis=1)
    for flip in flips:
        idx = np.concatenate([list(g) for g in flip.groups])
        own = [euler_xyz_matrices(np.where(fitted[:, None], q[:, list(g)], 0.0)) for g in flip.groups]
        alt_m = _turned(flip, own)
        alt_q: dict[int, np.ndarray] = {}
        for n in np.flatnonzero(fitted & _may_exist(actor, flip, alt_m, np.where(fitted[:, None], q, 0.0))):
            alt = other_branch(actor, flip, q[n])
            if alt is not None:
                alt_q[int(n)] = alt[0]
        if not alt_q:
            continue
        rest = np.full((nf, 2), np.inf)  # Σ θ² of each state (inf: no such state)
        rest[fitted, 0] = [_wrapped_sq(q[n, idx]) for n in np.flatnonzero(fitted)]
        for n, qa in alt_q.items():
            rest[n, 1] = _wrapped_sq(qa[idx])
        # step[n, a, b]: the motion from state a at frame n - 1 to state b at frame n
        states = [own, alt_m]
        step = np.zeros((nf, 2, 2))
        for sa in (0, 1):
            for sb in (0, 1):
                step[1:, sa, sb] = sum(_geodesic_sq(states[sa][i][:-1], states[sb][i][1:]) for i in range(len(own)))
        # Viterbi over continuity + TIE · rest (the rest only breaks ties: its sum over a take stays
        # far below one half turn's π²); an unfitted frame starts a new path
        node = np.where(np.isfinite(rest), TIE * rest, np.inf)
        cost = np.full((nf, 2), np.inf)
        back = np.full((nf, 2), -1, dtype=np.int8)
        for n in np.flatnonzero(fitted):
            if n == 0 or not fitted[n - 1]:
                cost[n] = node[n]
                continue
            tot = cost[n - 1][:, None] + step[n]  # [a, b]
            back[n] = np.argmin(tot, axis=0)
            cost[n] = tot[back[n], [0, 1]] + node[n]
        chosen = np.zeros(nf, dtype=np.int8)
        n = nf - 1
        while n >= 0:
            if not fitted[n]:
                n -= 1
                continue
            b = 0 if cost[n, 0] <= cost[n, 1] else 1
            while True:  # back along this path to its start
                chosen[n] = b
                b, n = int(back[n, b]), n - 1
                if b < 0:
                    break
        rows = np.flatnonzero(chosen == 1)
        for n in rows:
            q[n] = alt_q[int(n)]
        if rows.size:
            moved[flip.hinge] = rows
    return BranchChoice(q=q, flipped=moved)


def pure_hinges(actor: ActorModel, q: np.ndarray, flips: list[HingeFlip] | None = None) -> np.ndarray:
    """``q`` ``(F, nq)`` with every hinge of ``flips`` turned about its flexion axis only, the twist
    moved to its parent and child (module docstring); the joint positions are unchanged.

    A frame fixes the twist where the child lies at least :data:`PLANE_MIN_MM` off the line of
    the parent's bone (``L_c |sin β|``); on the others (a nearly straight knee) the parent's twist
    is interpolated in time between the frames that fix it, and the hinge keeps the rest as a
    flexion about the turned axis (module docstring). Hinges whose bones are not collinear and
    perpendicular to the flexion axis, and rows with ``NaN``, are left as they are."""
    q = np.array(q, dtype=float)
    flips = hinge_flips(actor) if flips is None else flips
    rest = rest_offsets(actor)
    rig = actor.rig
    rows = np.flatnonzero(np.isfinite(q).all(axis=1))
    for flip in flips:
        h = flip.hinge
        c = rig.children(h)[0]
        a = rest[h] / np.linalg.norm(rest[h])
        a2 = rest[c] / np.linalg.norm(rest[c])
        ax = hinge_axis(actor, h)
        b = np.eye(3)[ax]
        if rows.size == 0:
            continue
        if abs(a @ a2 - 1.0) > 1e-9 or abs(a @ b) > 1e-9:
            log.warning("%s: hinge %s left as fitted: its bones to %s and to %s are not collinear and perpendicular "
                        "to its flexion axis %s at rest", actor.rig.name, h, rig.parent(h), c, "xyz"[ax])
            continue
        basis = np.stack([np.cross(b, a), b, a], axis=1)  # columns x' = y' × z', y' = b, z' = a
        qs = q[rows]
        ids_p, ids_h = list(flip.ids_p), list(flip.ids_h)
        rt = basis.T @ euler_xyz_matrices(qs[:, ids_h]) @ basis
        beta = np.arccos(np.clip(rt[:, 2, 2], -1.0, 1.0))
        lock = np.sin(beta) < 1e-9
        alpha = np.where(lock, np.arctan2(rt[:, 1, 0], rt[:, 0, 0]), np.arctan2(rt[:, 1, 2], rt[:, 0, 2]))
        gamma = np.where(lock, 0.0, np.arctan2(rt[:, 2, 1], -rt[:, 2, 0]))
        lo, hi = actor.lower[ids_h[ax]], actor.upper[ids_h[ax]]
        own = qs[:, ids_h[ax]]
        ok1, ok2 = beta <= hi + 1e-12, -beta >= lo - 1e-12
        second = ~ok1 | (ok2 & (np.abs(-beta - own) < np.abs(beta - own)))
        alpha = np.where(second, alpha + np.pi, alpha)
        beta = np.where(second, -beta, beta)
        gamma = np.where(second, gamma + np.pi, gamma)
        # the parent's twist where the frame fixes it, else interpolated in time
        fixed = ~lock & (m_to_mm(np.linalg.norm(rest[c])) * np.abs(np.sin(beta)) >= PLANE_MIN_MM)
        twist = alpha
        if fixed.any() and not fixed.all():
            keep = np.flatnonzero(fixed)
            twist = np.where(fixed, alpha, np.interp(rows, rows[keep], np.unwrap(alpha[keep])))
        delta = alpha - twist
        rp = euler_xyz_matrices(qs[:, ids_p]) @ _axis_rot(a, twist)
        rh = _axis_rot(a, delta) @ _axis_rot(b, beta) @ _axis_rot(a, -delta)
        ang_p, feasible = euler_xyz_angles_near(rp, qs[:, ids_p], actor.lower[ids_p], actor.upper[ids_p])
        ang_h, ok_h = euler_xyz_angles_near(rh, qs[:, ids_h], actor.lower[ids_h], actor.upper[ids_h])
        feasible &= ok_h & (beta >= lo - 1e-12) & (beta <= hi + 1e-12)
        if flip.ids_c is not None:
            ids_c = list(flip.ids_c)
            rc = _axis_rot(a, delta + gamma) @ euler_xyz_matrices(qs[:, ids_c])
            ang_c, ok_c = euler_xyz_angles_near(rc, qs[:, ids_c], actor.lower[ids_c], actor.upper[ids_c])
            feasible &= ok_c
        sel = rows[feasible]
        q[np.ix_(sel, ids_p)] = ang_p[feasible]
        q[np.ix_(sel, ids_h)] = ang_h[feasible]
        if flip.ids_c is not None:
            q[np.ix_(sel, ids_c)] = ang_c[feasible]
    return q


def fit_hinges(actor: ActorModel, q: np.ndarray) -> BranchChoice:
    """A fitted motion's hinges as pure flexion (:func:`pure_hinges`) on their continuous branch
    (:func:`continuous_branches`); the joint positions of every frame are unchanged."""
    flips = hinge_flips(actor)
    return continuous_branches(actor, pure_hinges(actor, q, flips), flips)
