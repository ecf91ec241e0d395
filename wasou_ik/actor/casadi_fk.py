"""Forward kinematics of the actor as a CasADi function, generated from the Pinocchio model.

The PyPI ``pin`` wheel has no ``pinocchio.casadi``; this module rebuilds the kinematic chain
symbolically from the model's own data so that IPOPT gets exact derivatives.

For every Pinocchio joint ``i`` (``i = 1 … njoints−1``, parents first) the world placement is

    ᵒM_i = ᵒM_{λ(i)} · ᴾM_i · M_i(q_i)                     (eq. 20–22)

with ``λ(i) = model.parents[i]``, ``ᴾM_i = model.jointPlacements[i]`` (the constant offset ``t_j``
of eq. 20: the bone vector in the parent frame) and the joint motion

* free-flyer (the root, ``q[0:3]`` translation, ``q[3:7]`` quaternion ``(x, y, z, w)``):
  ``M = [R(x,y,z,w)  p; 0 1]`` with ``R`` the unit-quaternion rotation matrix
  ``R = I + 2w[v]ₓ + 2[v]ₓ²``, ``v = (x, y, z)`` (the quaternion is assumed unit, as Pinocchio does);
* revolute about x, y or z (``JointModelRX/RY/RZ``) or about a unit axis ``a``
  (``JointModelRevoluteUnaligned``): ``M = [exp(θ[a]ₓ)  0; 0 1]``, by Rodrigues
  ``exp(θ[a]ₓ) = I + sin θ [a]ₓ + (1 − cos θ)[a]ₓ²``;
* continuous (unbounded) revolute (``JointModelRUBX/RUBY/RUBZ``, ``…RevoluteUnboundedUnaligned``),
  stored as ``q = (cos θ, sin θ)``: the same Rodrigues formula with those two entries;
* prismatic along x, y, z or a unit axis ``a``: ``M = [I  θ a; 0 1]``.

Chaining the three revolute joints ``j_rx, j_ry, j_rz`` of one rig joint gives
``R_j = R_x(θ_{j,x}) R_y(θ_{j,y}) R_z(θ_{j,z})`` (intrinsic XYZ Euler). A rig joint's position is that
of its body frame: ``ᵒM_f = ᵒM_{parentJoint(f)} · model.frames[f].placement`` (leaves hang from
fixed joints, which Pinocchio folds into frame placements). The result ``P`` is ``(3, J)``,
metres, rig order: column ``k`` is ``X_{j_k}`` of eq. (22) with ``M_world = I``.

The function is built from ``SX`` graphs, so it expands for IPOPT with exact derivatives.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import InputError
from .model import ActorModel


def _skew(v):
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def _rot_cs(axis: np.ndarray, cos, sin) -> ca.SX:
    """Rodrigues: ``exp(θ[a]ₓ) = I + sin θ [a]ₓ + (1 − cos θ)[a]ₓ²`` for a unit axis ``a``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    k = ca.DM(np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]))
    return ca.SX.eye(3) + sin * k + (1 - cos) * (k @ k)


def _rot_axis(axis: np.ndarray, theta) -> ca.SX:
    return _rot_cs(axis, ca.cos(theta), ca.sin(theta))


def quaternion_matrix(quat) -> ca.SX:
    """Rotation matrix of the unit quaternion ``(x, y, z, w)`` (Pinocchio's storage order)."""
    v = quat[0:3]
    w = quat[3]
    s = _skew(v)
    return ca.SX.eye(3) + 2 * w * s + 2 * (s @ s)


def joint_motion(joint: pin.JointModel, q: ca.SX) -> tuple[ca.SX, ca.SX]:
    """``(R, p)`` of the joint motion ``M_i(q_i)`` for one Pinocchio joint model."""
    kind = joint.shortname()
    i = joint.idx_q
    if kind == "JointModelFreeFlyer":
        return quaternion_matrix(q[i + 3:i + 7]), q[i:i + 3]
    if kind in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        axis = np.eye(3)["XYZ".index(kind[-1])]
        return _rot_axis(axis, q[i]), ca.SX.zeros(3)
    if kind == "JointModelRevoluteUnaligned":
        return _rot_axis(np.array(joint.extract().axis), q[i]), ca.SX.zeros(3)
    if kind in ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ"):  # continuous: q = (cos θ, sin θ)
        axis = np.eye(3)["XYZ".index(kind[-1])]
        return _rot_cs(axis, q[i], q[i + 1]), ca.SX.zeros(3)
    if kind == "JointModelRevoluteUnboundedUnaligned":
        return _rot_cs(np.array(joint.extract().axis), q[i], q[i + 1]), ca.SX.zeros(3)
    if kind in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        axis = np.eye(3)["XYZ".index(kind[-1])]
        return ca.SX.eye(3), ca.DM(axis) * q[i]
    if kind == "JointModelPrismaticUnaligned":
        return ca.SX.eye(3), ca.DM(np.array(joint.extract().axis)) * q[i]
    raise InputError("urdf", f"joint {joint.id}", f"joint type {kind} is not supported by the CasADi kinematics")


def casadi_fk_expr(actor: ActorModel, q: ca.SX) -> ca.SX:
    """The ``(3, J)`` SX expression of the rig joint positions (metres) for symbolic ``q``."""
    model = actor.model
    rot: list = [ca.SX.eye(3)]
    pos: list = [ca.SX.zeros(3)]
    for i in range(1, model.njoints):
        parent = model.parents[i]
        place = model.jointPlacements[i]
        r0 = rot[parent] @ ca.DM(place.rotation)
        p0 = pos[parent] + rot[parent] @ ca.DM(place.translation)
        rj, pj = joint_motion(model.joints[i], q)
        rot.append(r0 @ rj)
        pos.append(p0 + r0 @ pj)
    cols = []
    for fid in actor.frame_ids:
        frame = model.frames[fid]
        j = frame.parentJoint
        cols.append(pos[j] + rot[j] @ ca.DM(frame.placement.translation))
    return ca.horzcat(*cols)


def casadi_fk(actor: ActorModel) -> ca.Function:
    """``ca.Function("fk", [q (nq)], [P (3, J) metres])``: rig joint positions in rig order."""
    q = ca.SX.sym("q", actor.nq)
    return ca.Function("fk", [q], [casadi_fk_expr(actor, q)], ["q"], ["P"])
