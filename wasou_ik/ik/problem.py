"""The per-frame IK problem as one parametric CasADi NLP, built once (paper §7.2, eq. 24-25).

Unknowns ``x = (t, δ, θ)``:

* ``t`` ∈ R³, root (hip) translation in metres;
* ``δ`` ∈ R³, root rotation *relative to the reference root orientation* as small intrinsic XYZ
  Euler angles, so the root quaternion is ``r = r_ref ⊗ r_x(δ_1) ⊗ r_y(δ_2) ⊗ r_z(δ_3)``: no unit-norm
  constraint, and no gimbal lock near the reference (``|δ_i| ≤ 1.2`` rad);
* ``θ``, the revolute angles, bounded by the URDF's joint limits.

Parameters ``p`` (so the NLP is built and compiled once and every frame only changes numbers):
the reference configuration ``q_ref``, its joint positions ``X^ref`` (mm), the visible targets
``X^c_j`` (mm), a mask ``m_j ∈ [0, 1]`` (1 for a measured target, 0 for one missing in that
frame, ``min(1, σ_v / σ_j)`` for a gap-filled one with its cross-validated σ_j,
:func:`.solution.target_weights`), and the pose
model's prior on the hidden joints: means ``μ_h`` (mm), inverse scales ``1/s_h`` (per mm; 0
switches the term off, the default) and the variance ``γ`` (mm²) of one offset the means may
share (a filled head, the pose model's origin: :func:`.prior_term.prior_residuals`; 0, the
default, none), and the hidden joints' floor heights ``z^{floor}_h`` (mm;
:data:`.floor.NO_FLOOR_MM`, the default, switches it off).

The objective is a sum of squares ``f = ‖r(x)‖²`` (visible residuals and the posture residuals of
:mod:`.posture`), which :mod:`.per_frame` exploits for a cheap Levenberg-Marquardt predictor that
gives IPOPT its start point.

Objective (squared distances rather than the paper's ``Σ ‖X_j − X^c_j‖``: the norm is not
differentiable where a joint reaches its target, which is exactly where the solution lies, and the
hard bound below already enforces the paper's requirement; the square keeps exact Newton steps
well defined):

.. math::

    \\min_x \\; w_v \\sum_{j ∈ J'} m_j^2 ‖X_j(x) − X^c_j‖^2 / σ^2 + P(x)
        + \\min_t \\sum_{h ∈ J∖J'} ‖X_h(x) − μ_h − t‖^2 / s_h^2 + ‖t‖^2 / γ
        + \\sum_{h ∈ J∖J'} \\max(0, z^{floor}_h − X_{h,z}(x))^2 / σ_{floor}^2

subject to the hard bound of §7.2 for every visible joint present in the frame,

.. math::

    g_j(x) = m_j ‖X_j(x) − X^c_j‖^2 ≤ m_j d_j^2

with ``d_j = d`` for a measured target, and written to IPOPT in the visible term's units,
``g_j / σ^2 ≤ m_j d_j^2 / σ^2`` (σ = ``BOUND_UNIT_MM``, :meth:`FrameModel.upper_g`).

**Why the bound is in σ² units.** In mm² the constraint's Hessian per unit multiplier,
``2 m_j J_jᵀ J_j`` with ``J_j = ∂X_j/∂x`` ≈ 10³ mm per rad, is ``σ² = 100`` times that of the joint's
own term in ``f`` (``2 w_v m_j² J_jᵀ J_j / σ²``), and IPOPT's gradient-based scaling divides each
constraint by ``max(1, ‖∇g_j(x_0)‖_∞ / 100)``, ``∇g_j = 2 m_j (X_j − X^c_j)ᵀ J_j``: a factor set by
how far the joint happens to sit from its target at the start. Before convergence the multiplier
estimates have either sign, so a small negative one put a large negative curvature into the
Lagrangian's Hessian: sword frame 210 (its reference's angles jumped by up to 2.0 rad) needed
inertia corrections of 10⁵-10¹⁰, its line search backtracked 6-11 times per iteration and
IPOPT hit its 300 iterations before a retry from the reference solved the frame. In σ² units the
multiplier is a weight on the scale of the visible term's own (1 per ``w_v m_j²``) and ``∇g_j`` stays
below 100 near the targets, so no start-dependent scaling applies: the frame takes 16 iterations,
the dance's slowest frames 134 / 123 → 52 / 39 (mean IPOPT iterations per frame over the five
pairs in :mod:`.per_frame`'s docstring; solutions within 10⁻⁶ of the mm² form's where both converge). A gap-filled target is not a measurement: it has no
bound (``+∞``) and is a soft target, ``‖X_j − X^c_j‖² / σ_j^2`` in the objective (σ_v = σ
above), so where the fill is unsure the priors carry the joint. A missing joint gets the upper bound ``+∞``
(and ``m_j = 0``), and a re-solve "without the bound" sets every upper bound to ``+∞``. ``P`` is the posture term of :mod:`.posture` (the
matched suit pose's prior), the third sum the pose-model prior of :mod:`.prior_term` (weights from
the two priors' uncertainties), the last the floor of :mod:`.floor` (the feet no lower than the
suit take measured them; ``z^{floor}_h`` a parameter, off for the other joints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..units import m_to_mm
from .layout import QLayout
from .posture import SIGMA_MM, PostureWeights, posture_residuals
from .floor import floor_param, floor_residuals
from .prior_term import prior_residuals

#: Bound on the relative root rotation angles δ (rad).
DELTA_BOUND = 1.2

#: Unit of the hard bound's constraint (mm): ``g_j`` is a squared distance over ``BOUND_UNIT_MM²``,
#: the visible term's own σ (module docstring, "Why the bound is in σ² units").
BOUND_UNIT_MM = SIGMA_MM

_MM_PER_M = m_to_mm(1.0)


def quat_mul(p: ca.SX, q: ca.SX) -> ca.SX:
    """Hamilton product of quaternions in (x, y, z, w) order."""
    pv, pw = p[0:3], p[3]
    qv, qw = q[0:3], q[3]
    w = pw * qw - ca.dot(pv, qv)
    v = pw * qv + qw * pv + ca.cross(pv, qv)
    return ca.vertcat(v, w)


def quat_xyz(delta: ca.SX) -> ca.SX:
    """Quaternion (x, y, z, w) of ``R_x(δ_1) R_y(δ_2) R_z(δ_3)``."""
    qx = ca.vertcat(ca.sin(delta[0] / 2), 0, 0, ca.cos(delta[0] / 2))
    qy = ca.vertcat(0, ca.sin(delta[1] / 2), 0, ca.cos(delta[1] / 2))
    qz = ca.vertcat(0, 0, ca.sin(delta[2] / 2), ca.cos(delta[2] / 2))
    return quat_mul(quat_mul(qx, qy), qz)


def _rel_euler_xyz(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Intrinsic XYZ Euler angles of ``R(qa)ᵀ R(qb)`` for unit quaternions in (x, y, z, w) order."""
    ax, ay, az, aw = (float(v) for v in qa)
    bx, by, bz, bw = (float(v) for v in qb)
    na = math.sqrt(ax * ax + ay * ay + az * az + aw * aw)
    nb = math.sqrt(bx * bx + by * by + bz * bz + bw * bw)
    ax, ay, az, aw = -ax / na, -ay / na, -az / na, aw / na  # conjugate of qa
    bx, by, bz, bw = bx / nb, by / nb, bz / nb, bw / nb
    # Hamilton product conj(qa) ⊗ qb
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + bw * ax + ay * bz - az * by
    y = aw * by + bw * ay + az * bx - ax * bz
    z = aw * bz + bw * az + ax * by - ay * bx
    r00 = 1 - 2 * (y * y + z * z)
    r01 = 2 * (x * y - z * w)
    r02 = 2 * (x * z + y * w)
    r12 = 2 * (y * z - x * w)
    r22 = 1 - 2 * (x * x + y * y)
    b = math.asin(max(-1.0, min(1.0, r02)))
    return np.array([math.atan2(-r12, r22), b, math.atan2(-r01, r00)])


@dataclass(frozen=True)
class ParamLayout:
    """Slices of the parameter vector ``p``."""

    nq: int
    n_joints: int
    n_visible: int
    n_hidden: int = 0

    @property
    def q_ref(self) -> slice:
        return slice(0, self.nq)

    @property
    def x_ref(self) -> slice:
        return slice(self.nq, self.nq + 3 * self.n_joints)

    @property
    def targets(self) -> slice:
        s = self.nq + 3 * self.n_joints
        return slice(s, s + 3 * self.n_visible)

    @property
    def mask(self) -> slice:
        s = self.nq + 3 * self.n_joints + 3 * self.n_visible
        return slice(s, s + self.n_visible)

    @property
    def prior(self) -> slice:
        s = self.nq + 3 * self.n_joints + 4 * self.n_visible
        return slice(s, s + 3 * self.n_hidden)

    @property
    def prior_scale(self) -> slice:
        s = self.nq + 3 * self.n_joints + 4 * self.n_visible + 3 * self.n_hidden
        return slice(s, s + self.n_hidden)

    @property
    def floor(self) -> slice:
        s = self.nq + 3 * self.n_joints + 4 * self.n_visible + 4 * self.n_hidden
        return slice(s, s + self.n_hidden)

    @property
    def prior_shift(self) -> slice:
        s = self.nq + 3 * self.n_joints + 4 * self.n_visible + 5 * self.n_hidden
        return slice(s, s + 1)

    @property
    def size(self) -> int:
        return self.nq + 3 * self.n_joints + 4 * self.n_visible + 5 * self.n_hidden + 1


class FrameModel:
    """Symbolic pieces of one frame: ``x → q``, objective and constraints (built once).

    Attributes
    ----------
    nx, np_:
        Sizes of ``x`` and ``p``.
    terms:
        ``ca.Function("terms", [x, p], [f, g, e])``: objective, constraint vector (``m_j e_j² / σ_b²``,
        dimensionless; :meth:`upper_g` gives its upper bounds) and the visible distances ``e_j`` (mm); SX, so it can be expanded and mapped over frames.
    lbx, ubx:
        Variable bounds.
    shared_shift:
        Whether the prior term minimises over one offset common to its means (the ``γ`` of the
        parameter vector, :func:`.prior_term.prior_residuals`). ``False`` (the default; takes
        without a filled head) builds the plain term and ignores ``γ``: the hidden joints stay
        uncoupled in the residual Jacobian, which keeps the solve as fast as before the offset.
    """

    def __init__(self, fk: ca.Function, layout: QLayout, joints: tuple[str, ...], visible: tuple[str, ...],
                 weights: PostureWeights, shared_shift: bool = False) -> None:
        self.layout = layout
        self.shared_shift = bool(shared_shift)
        self.joints = tuple(joints)
        self.visible = tuple(visible)
        self.weights = weights
        self.vis_cols = [self.joints.index(j) for j in self.visible]
        self.hidden_cols = [i for i, j in enumerate(self.joints) if j not in self.visible]
        nq, nr = layout.nq, layout.n_rev
        self.nx = 6 + nr
        self.params = ParamLayout(nq=nq, n_joints=len(self.joints), n_visible=len(self.visible),
                                  n_hidden=len(self.hidden_cols))
        self.np_ = self.params.size
        x = ca.SX.sym("x", self.nx)
        p = ca.SX.sym("p", self.np_)
        q_ref = p[self.params.q_ref]
        x_ref = ca.reshape(p[self.params.x_ref], 3, len(self.joints))
        tgt = ca.reshape(p[self.params.targets], 3, len(self.visible))
        mask = p[self.params.mask]
        q = self.q_expr(x, q_ref)
        pos = _MM_PER_M * fk(q)  # (3, J) mm
        ev = pos[:, self.vis_cols] - tgt  # (3, V) mm
        e2 = ca.sum1(ev**2).T  # (V,) mm²
        mrow = ca.vec(ca.repmat(mask.T, 3, 1))  # mask per coordinate, column-major like vec(ev)
        r_vis = np.sqrt(weights.visible) / SIGMA_MM * mrow * ca.vec(ev)
        r_post = posture_residuals(x[6:], q_ref[7:], x[3:6], pos, x_ref, layout.rev_joint_names(),
                                   self.hidden_cols, weights)
        mu = ca.reshape(p[self.params.prior], 3, len(self.hidden_cols))
        inv_s = p[self.params.prior_scale]
        r_prior = prior_residuals(pos[:, self.hidden_cols], mu, inv_s, p[self.params.prior_shift] if self.shared_shift else 0.0)
        r_floor = floor_residuals(pos[2, self.hidden_cols].T, p[self.params.floor])
        r = ca.vertcat(r_vis, r_post, r_prior, r_floor)
        self.bound_unit_mm = float(BOUND_UNIT_MM)
        g = mask * e2 / self.bound_unit_mm**2
        self.terms = ca.Function("terms", [x, p], [ca.sumsqr(r), g, ca.sqrt(e2 + 1e-300)])
        # residuals and their Jacobian for the Levenberg-Marquardt predictor (f = ‖r‖²)
        self.residuals = ca.Function("residuals", [x, p], [r, ca.jacobian(r, x)])
        self.q_of_x = ca.Function("q_of_x", [x, q_ref], [q])
        lbx = np.full(self.nx, -np.inf)
        ubx = np.full(self.nx, np.inf)
        lbx[3:6], ubx[3:6] = -DELTA_BOUND, DELTA_BOUND
        lbx[6:], ubx[6:] = layout.lower[7:], layout.upper[7:]
        self.lbx, self.ubx = lbx, ubx

    def upper_g(self, weight: np.ndarray, bound_mm: np.ndarray, bounded: np.ndarray) -> np.ndarray:
        """``(V,)`` upper bounds of :attr:`terms`' ``g``: ``m_j d_j² / σ_b²`` where ``bounded``, ``+∞``
        elsewhere (``weight`` the mask values ``m_j``, ``bound_mm`` the ``d_j``)."""
        b = np.where(bounded, np.asarray(bound_mm, float), 0.0)
        return np.where(bounded, np.asarray(weight, float) * b**2 / self.bound_unit_mm**2, np.inf)

    @staticmethod
    def q_expr(x: ca.SX, q_ref: ca.SX) -> ca.SX:
        """``q(x; q_ref) = (t, r_ref ⊗ r(δ), θ)``."""
        return ca.vertcat(x[0:3], quat_mul(q_ref[3:7], quat_xyz(x[3:6])), x[6:])

    # ------------------------------------------------------------------ numeric helpers
    def x_from_q(self, q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
        """Unknowns ``x`` that reproduce configuration ``q`` relative to ``q_ref`` (δ clipped to its bound).

        ``δ`` = intrinsic XYZ angles of ``R = R(r_ref)ᵀ R(r)``: with ``R = R_x(a) R_y(b) R_z(c)``,
        ``b = asin(R_02)``, ``a = atan2(−R_12, R_22)``, ``c = atan2(−R_01, R_00)`` (plain floats: this
        runs once per frame and scipy's Rotation objects cost more than the formula).
        """
        delta = np.clip(_rel_euler_xyz(q_ref[3:7], q[3:7]), -DELTA_BOUND, DELTA_BOUND)
        theta = np.clip(q[7:], self.lbx[6:], self.ubx[6:])
        return np.concatenate([q[0:3], delta, theta])

    def in_chart(self, q: np.ndarray, q_ref: np.ndarray) -> bool:
        """Whether ``q``'s root rotation relative to ``q_ref``'s lies inside the ``δ`` box
        (``|δ_i| ≤ DELTA_BOUND``): otherwise :meth:`x_from_q` clips ``δ`` and its ``x`` is another pose."""
        return bool(np.all(np.abs(_rel_euler_xyz(q_ref[3:7], q[3:7])) <= DELTA_BOUND))

    def q_from_x(self, x: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
        """Configuration ``q`` of unknowns ``x`` (numeric)."""
        return np.array(self.q_of_x(x, q_ref)).ravel()

    def pack(self, q_ref: np.ndarray, x_ref_mm: np.ndarray, targets_mm: np.ndarray, prior_mm: np.ndarray | None = None,
             prior_inv_s: np.ndarray | None = None,
             target_weight: np.ndarray | None = None,
             floor_mm: np.ndarray | None = None, prior_shift_var: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Parameter vector and presence mask for one frame; NaN targets become masked zeros.

        ``x_ref_mm`` is ``(J, 3)``, ``targets_mm`` ``(V, 3)`` in the order of ``visible``;
        ``target_weight`` ``(V,)`` the mask value ``m_j`` of each present target (default 1);
        ``floor_mm`` ``(H,)`` the hidden joints' floor heights (:mod:`.floor`; NaN or ``None``: none);
        ``prior_shift_var`` the prior's common-offset variance ``γ`` (mm²; 0 or NaN: none).
        """
        present = np.isfinite(targets_mm).all(axis=1)
        tg = np.where(present[:, None], targets_mm, 0.0)
        # ca.reshape(.., 3, J) is column-major: row-major (J, 3) ravel puts joint k at 3k:3k+3
        nh = len(self.hidden_cols)
        mu = np.zeros((nh, 3)) if prior_mm is None else np.asarray(prior_mm, float)
        inv_s = np.zeros(nh) if prior_inv_s is None else np.asarray(prior_inv_s, float)
        usable = np.isfinite(mu).all(axis=1) & np.isfinite(inv_s)
        p = np.concatenate([np.asarray(q_ref, float), np.asarray(x_ref_mm, float).ravel(), tg.ravel(),
                            present * (1.0 if target_weight is None else np.asarray(target_weight, float)),
                            np.where(usable[:, None], mu, 0.0).ravel(),
                            np.where(usable, inv_s, 0.0), floor_param(floor_mm, nh),
                            [float(prior_shift_var) if np.isfinite(prior_shift_var) else 0.0]])
        return p, present
