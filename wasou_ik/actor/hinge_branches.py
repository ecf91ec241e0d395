"""The two branches of a nearly straight hinge, and the one a fitted motion keeps: continuity.

A hinge ``h`` (knee, elbow: :func:`wasou_ik.actor.initial_pose.hinge_joints`) whose parent ``p``
has no other child has, near the straight hinge, a second configuration that puts every joint
exactly where the first does. With ``A = Rot(u_h, π)`` the half turn about the bone ``p → h``
(``u_h`` its rest direction in ``p``'s frame) and ``B = Rot(u_c, π)`` the half turn about ``h``'s bone
to its one child ``c``, the local rotations

.. math::

    R_p' = R_p A, \\qquad R_h' = A^{\\mathsf T} R_h B, \\qquad R_c' = B^{\\mathsf T} R_c

give the same world positions (``A`` fixes ``h``'s offset, ``B`` fixes ``c``'s, and the world
rotation of ``c`` is unchanged: the foot or hand keeps its orientation). For a hinge about one
axis this is the hinge angle ``θ → −θ`` with the thigh or upper arm turned half about its own
bone; within the hinge's limits (the knee's ``[−10°, 160°]``) it exists only where ``|θ|`` is
inside both bounds, where the twist of the thigh or upper arm is not observable from joint
positions. A frame-by-frame fit (:mod:`wasou_ik.actor.suit_fit`) can come out of a restart on the
other branch and carry it on by its warm start (the slow walk's suit take resampled to 120 fps:
26 frames with the right thigh turned beyond 90°, then 55 frames of the kimono IK's reference
inherited it; ``scripts/bench_invariance.py``), and the kimono IK's posture term then pulls the
hidden knee towards a pose the actor never took.

**Which branch: the continuous path** (:func:`continuous_branches`). Per hinge, every frame has
the fitted branch ``b = 0`` and, where it is exact within the limits, the other ``b = 1``. The
choice ``b(n)`` minimises the motion of the three rotations,

.. math::

    E(b) = \\sum_n \\sum_{i ∈ \\{p, h, c\\}} ∠\\big(R_i^{b(n−1)}(n−1), R_i^{b(n)}(n)\\big)^2,

(``∠`` the geodesic angle), by dynamic programming over the two states (ties: the smaller
``Σ θ²`` of the three joints' Euler angles, each wrapped to ``(−π, π]``, summed over the path, i.e.
the branch nearer the rest pose). A half turn between neighbouring frames costs about ``π²``, a
frame's true motion a few degrees, so the path crosses to the other branch only where the
fitted one jumps by a half turn and back. A frame without a fit (``NaN``) cuts the path. Where a
fit never jumps, the fitted path itself is the minimum and nothing changes.

**Measured** (session 13): the slow walk's suit take at 120 fps, 26 → 0 frames with the right
thigh turned beyond 90°; ``bench_invariance`` slow walk with both takes at 120 fps 1.1016 → 0.9985
of the native figure, every other variant within 0.3 % of before. ``evaluate`` on the five pairs
as recorded: the dance's suit fit had 9 such frames (right knee, frames 118-165), its occluded
MPJPE 66.798 → 66.786 mm; the other four are bit-identical. The rule "nearer the rest pose on
every frame" (no continuity) moved more of the dance: 66.80 → 67.09.

Not adopted (branch ``twist13-exp``): the same idea for the *continuous* twist, every joint with
one child turned about that bone (``R_j Rot(u, φ)``, the child ``Rot(u, φ)ᵀ R_c``, every joint in
place) to the split with the least total rotation ``Σ (3 − tr R)`` (closed form per pair,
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

from dataclasses import dataclass

import numpy as np

from .euler import angles_within, euler_xyz_angles, euler_xyz_matrices, euler_xyz_matrix
from .initial_pose import _euler_ids, hinge_joints, rest_offsets
from .model import ActorModel


@dataclass(frozen=True)
class HingeFlip:
    """One hinge with a second branch: ``q`` indices of the Euler angles of the parent ``p``, the
    hinge ``h`` and its child ``c`` (``None``: a child without angles), and the half turns ``A``, ``B``."""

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


def half_turn(u: np.ndarray) -> np.ndarray:
    """``Rot(u, π) = 2 û ûᵀ − I``."""
    v = np.asarray(u, float) / np.linalg.norm(u)
    return 2.0 * np.outer(v, v) - np.eye(3)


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


def _may_exist(actor: ActorModel, flip: HingeFlip, turned: list[np.ndarray]) -> np.ndarray:
    """``(F,)``: frames where every turned rotation has Euler angles (either branch, any ``2π``
    shift) inside the limits: a cheap filter in front of :func:`other_branch`, which decides."""
    ok = np.ones(turned[0].shape[0], dtype=bool)
    for ids, r in zip(flip.groups, turned):
        lo, hi = actor.lower[list(ids)], actor.upper[list(ids)]
        b = np.arcsin(np.clip(r[:, 0, 2], -1.0, 1.0))
        a = np.arctan2(-r[:, 1, 2], r[:, 2, 2])
        c = np.arctan2(-r[:, 0, 1], r[:, 0, 0])
        fits = np.zeros_like(ok)
        for br in (np.stack([a, b, c], 1), np.stack([a + np.pi, np.pi - b, c + np.pi], 1)):
            k_lo = np.ceil((lo - br) / (2 * np.pi) - 1e-9)
            k_hi = np.floor((hi - br) / (2 * np.pi) + 1e-9)
            fits |= (k_lo <= k_hi).all(axis=1)
        ok &= fits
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
        for n in np.flatnonzero(fitted & _may_exist(actor, flip, alt_m)):
            alt = other_branch(actor, flip, q[n])
            if alt is not None:
                alt_q[int(n)] = alt[0]
        if not alt_q:
            continue
        has = np.zeros(nf, dtype=bool)
        has[list(alt_q)] = True
        rest = np.full((nf, 2), np.inf)
        rest[fitted, 0] = [_wrapped_sq(q[n, idx]) for n in np.flatnonzero(fitted)]
        for n, qa in alt_q.items():
            rest[n, 1] = _wrapped_sq(qa[idx])
        # step[n, a, b]: the motion from state a at frame n - 1 to state b at frame n
        states = [own, alt_m]
        step = np.zeros((nf, 2, 2))
        for sa in (0, 1):
            for sb in (0, 1):
                step[1:, sa, sb] = sum(_geodesic_sq(states[sa][i][:-1], states[sb][i][1:]) for i in range(len(own)))
        # Viterbi over (continuity, rest), compared lexicographically; an unfitted frame starts a new path
        cost: list[list[tuple[float, float]]] = [[(np.inf, np.inf)] * 2 for _ in range(nf)]
        back = np.full((nf, 2), -1, dtype=np.int8)
        for n in np.flatnonzero(fitted):
            for b in (0, 1) if has[n] else (0,):
                if n == 0 or not fitted[n - 1]:
                    cost[n][b] = (0.0, rest[n, b])
                    continue
                cands = [((cost[n - 1][a][0] + step[n, a, b], cost[n - 1][a][1] + rest[n, b]), a)
                         for a in (0, 1) if cost[n - 1][a][0] < np.inf]
                cost[n][b], back[n, b] = min(cands)
        chosen = np.zeros(nf, dtype=np.int8)
        n = nf - 1
        while n >= 0:
            if not fitted[n]:
                n -= 1
                continue
            b = 0 if cost[n][0] <= cost[n][1] else 1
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
