"""Test helpers for the IK tests: an actor on the paper25 rig and its CasADi FK.

Uses the actor engineer's ``wasou_ik.actor`` API when it is there (``load_actor``/``casadi_fk``);
otherwise builds the Pinocchio model from the shipped URDF writer and an independent CasADi FK
written here from the model's placements (the second implementation the tests compare with).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from wasou_ik.rig import Rig, load_rig


def _rot_axis(axis: np.ndarray, a: ca.SX) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    x, y, z = (float(v) for v in axis)
    if (x, y, z) == (1.0, 0.0, 0.0):
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if (x, y, z) == (0.0, 1.0, 0.0):
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _quat_to_rot(qv: ca.SX) -> ca.SX:
    x, y, z, w = qv[0], qv[1], qv[2], qv[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def toy_casadi_fk(model, joint_names: tuple[str, ...]) -> ca.Function:
    """FK ``q -> (3, J)`` metres of the frames named ``joint_names`` (body frames of the links)."""
    q = ca.SX.sym("q", model.nq)
    R = [None] * model.njoints
    p = [None] * model.njoints
    R[0], p[0] = ca.SX.eye(3), ca.SX.zeros(3)
    for i in range(1, model.njoints):
        par = model.parents[i]
        M = model.jointPlacements[i]
        Rp = R[par] @ ca.DM(M.rotation)
        pp = p[par] + R[par] @ ca.DM(M.translation)
        short = model.joints[i].shortname()
        iq = model.idx_qs[i]
        if short == "JointModelFreeFlyer":
            pp = pp + Rp @ q[iq:iq + 3]
            Rp = Rp @ _quat_to_rot(q[iq + 3:iq + 7])
        else:
            axis = {"JointModelRX": [1, 0, 0], "JointModelRY": [0, 1, 0], "JointModelRZ": [0, 0, 1]}[short]
            Rp = Rp @ _rot_axis(np.array(axis, float), q[iq])
        R[i], p[i] = Rp, pp
    cols = []
    for name in joint_names:
        fid = model.getFrameId(name)
        fr = model.frames[fid]
        cols.append(p[fr.parentJoint] + R[fr.parentJoint] @ ca.DM(fr.placement.translation))
    return ca.Function("fk", [q], [ca.horzcat(*cols)])


def make_actor(rig: Rig | None = None, offsets_mm: dict | None = None):
    """``(actor, fk)``: the default actor on the paper25 rig (or given bone offsets) and its CasADi FK."""
    from wasou_ik.actor import load_actor
    from wasou_ik.actor.casadi_fk import casadi_fk
    from wasou_ik.actor.template import typical_offsets_mm
    from wasou_ik.actor.urdf_writer import urdf_text

    rig = rig or load_rig("paper25")
    text = urdf_text(rig, offsets_mm or typical_offsets_mm(rig))
    actor = load_actor(rig=rig, text=text)
    return actor, casadi_fk(actor)


def smooth_motion(model, n: int, rng: np.random.Generator, fps: float = 60.0, amp: float = 0.4,
                  speed: float = 1.0) -> np.ndarray:
    """``(n, nq)`` a smooth random motion: every angle a sum of two sinusoids, the root walking along x."""
    t = np.arange(n) / fps * speed
    nr = model.nq - 7
    f1, f2 = rng.uniform(0.3, 1.2, nr), rng.uniform(1.0, 2.5, nr)
    ph1, ph2 = rng.uniform(0, 2 * np.pi, nr), rng.uniform(0, 2 * np.pi, nr)
    a0 = rng.normal(0, 0.2, nr)
    q = np.zeros((n, model.nq))
    q[:, 7:] = a0 + amp * (0.7 * np.sin(2 * np.pi * f1 * t[:, None] + ph1) + 0.3 * np.sin(2 * np.pi * f2 * t[:, None] + ph2))
    lo, hi = np.array(model.lowerPositionLimit)[7:], np.array(model.upperPositionLimit)[7:]
    q[:, 7:] = np.clip(q[:, 7:], lo + 1e-3, hi - 1e-3)
    q[:, 0] = 0.8 * t
    q[:, 2] = 1.0 + 0.02 * np.sin(2 * np.pi * 1.5 * t)
    yaw = 0.3 * np.sin(2 * np.pi * 0.2 * t)
    q[:, 5] = np.sin(yaw / 2)
    q[:, 6] = np.cos(yaw / 2)
    return q


def random_q(model, rng: np.random.Generator, scale: float = 0.3) -> np.ndarray:
    """A configuration near the rest pose (angles ~ N(0, scale²)), within the joint limits."""
    q = np.zeros(model.nq)
    q[0:3] = rng.normal(0, 0.3, 3) + np.array([0, 0, 1.0])
    ax = rng.normal(0, 1, 3)
    ax /= np.linalg.norm(ax)
    ang = rng.normal(0, 0.5)
    q[3:6] = np.sin(ang / 2) * ax
    q[6] = np.cos(ang / 2)
    q[7:] = rng.normal(0, scale, model.nq - 7)
    lo, hi = np.array(model.lowerPositionLimit)[7:], np.array(model.upperPositionLimit)[7:]
    q[7:] = np.clip(q[7:], lo + 1e-3, hi - 1e-3)
    return q
