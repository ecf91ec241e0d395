"""A closed-form configuration from joint positions: the robust start of the suit fit.

Walking the rig from the root, each joint ``j`` gets a world rotation ``W_j`` that turns its rest
bone offsets ``o_c`` (children ``c`` with non-zero length whose positions are known) onto the
measured bones ``d_c = X_c − X_j``:

* two or more non-collinear bones: Kabsch, ``W_j = argmin_W Σ_c ‖W o_c − d_c‖²`` (the exact pose of a
  rigid group);
* one bone: the smallest rotation taking ``W_{parent} o_c`` onto ``d_c`` applied to ``W_{parent}``
  (the twist about the bone is kept from the parent);
* none: ``W_j = W_{parent}``.

A joint whose single bone ends at a hinge (knee, elbow: angles with narrow limits) is then
twisted about that bone so that the hinge can reach its own child within its limits (the thigh
or upper-arm twist, in closed form: :func:`_hinge_twist`), because the smallest rotation leaves the hinge's
plane wherever the rest pose had it.

The local rotation ``R_j = W_{parent}ᵀ W_j`` is split into XYZ Euler angles
(:func:`wasou_ik.actor.euler.euler_xyz_angles`; of its two branches and ``2π`` shifts the one
that violates the limits least, :func:`~wasou_ik.actor.euler.angles_within`), clipped to the joint limits and re-composed so
that the children continue from the clipped pose. The root translation is the measured root.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..units import mm_to_m
from .euler import angles_within, euler_xyz_angles, euler_xyz_matrix
from .model import ActorModel
from .rotation_fit import kabsch, min_rotation
from .urdf_writer import AXES, revolute_name


def _group_rotation(base: np.ndarray, rest: list[np.ndarray], meas: list[np.ndarray]) -> np.ndarray:
    if not rest:
        return base
    a, b = np.array(rest), np.array(meas)
    if len(rest) >= 2:
        n = np.linalg.norm(a, axis=1)
        cross = max(np.linalg.norm(np.cross(a[i], a[k])) / (n[i] * n[k])
                    for i in range(len(a)) for k in range(i + 1, len(a)))
        if cross > 0.05:
            return kabsch(a, b)
    k = int(np.argmax(np.linalg.norm(a, axis=1)))
    return min_rotation(base @ a[k], b[k]) @ base


def initial_configuration(actor: ActorModel, targets_mm: np.ndarray, valid: np.ndarray,
                          rest_offsets_m: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """A configuration placing the rig near ``targets_mm`` ``(J, 3)`` where ``valid`` ``(J,)``."""
    rig = actor.rig
    rest = rest_offsets_m if rest_offsets_m is not None else rest_offsets(actor)
    x = mm_to_m(np.asarray(targets_mm, dtype=float))
    idx = {j: k for k, j in enumerate(rig.joints)}
    q = actor.neutral()
    world: dict[str, np.ndarray] = {}
    hinges = hinge_joints(actor)
    root = rig.root
    if valid[idx[root]]:
        q[0:3] = x[idx[root]]
    elif valid.any():
        p0 = mm_to_m(actor.positions_mm(actor.neutral()))
        q[0:3] = np.mean(x[valid] - p0[valid], axis=0)
    for joint in rig.joints:
        parent = rig.parent(joint)
        base = np.eye(3) if parent is None else world[parent]
        kids = [c for c in rig.children(joint) if valid[idx[c]] and np.linalg.norm(rest[c]) > 1e-9]
        if not rig.children(joint):
            world[joint] = base
            continue
        if not valid[idx[joint]] and parent is not None:
            world[joint] = base
            continue
        origin = x[idx[joint]] if valid[idx[joint]] else q[0:3]
        w = _group_rotation(base, [rest[c] for c in kids], [x[idx[c]] - origin for c in kids])
        if len(kids) == 1 and kids[0] in hinges and valid[idx[kids[0]]]:
            w = _hinge_twist(actor, kids[0], w, x[idx[kids[0]]] - origin, x, valid, idx, rest)
        if parent is None:
            q[3:7] = pin.Quaternion(w).normalized().coeffs()
            world[joint] = w
            continue
        ids = _euler_ids(actor, joint)
        if ids is None:  # not the j_rx, j_ry, j_rz chain (a hand-edited URDF): leave it at rest
            world[joint] = base
            continue
        clipped = angles_within(euler_xyz_angles(base.T @ w), actor.lower[ids], actor.upper[ids])
        q[ids] = clipped
        world[joint] = base @ euler_xyz_matrix(*clipped)
    return q


def _euler_ids(actor: ActorModel, joint: str) -> list[int] | None:
    """Indices in ``q`` of ``θ_{joint,x}, θ_{joint,y}, θ_{joint,z}``, or ``None`` without that chain."""
    ids = [actor.joint_q_index.get(revolute_name(joint, axis)) for axis in AXES]
    return None if any(i is None for i in ids) else ids


def hinge_joints(actor: ActorModel) -> set[str]:
    """Rotating rig joints with at least one angle narrower than ``±π`` (knees, elbows)."""
    out = set()
    for joint in actor.rig.joints:
        ids = _euler_ids(actor, joint)
        if ids is not None and any(actor.lower[i] > -np.pi or actor.upper[i] < np.pi for i in ids):
            out.add(joint)
    return out


def _clipped_child(actor: ActorModel, child: str, w_parent: np.ndarray, x: np.ndarray, valid: np.ndarray,
                   idx: dict[str, int], rest: dict[str, np.ndarray]) -> tuple[float, np.ndarray]:
    """Squared error of ``child``'s bones after its local rotation is clipped to its limits."""
    rig = actor.rig
    kids = [c for c in rig.children(child) if valid[idx[c]] and np.linalg.norm(rest[c]) > 1e-9]
    if not kids:
        return 0.0, w_parent
    origin = x[idx[child]]
    meas = [x[idx[c]] - origin for c in kids]
    w = _group_rotation(w_parent, [rest[c] for c in kids], meas)
    ids = _euler_ids(actor, child)
    if ids is None:
        return 0.0, w_parent
    clipped = angles_within(euler_xyz_angles(w_parent.T @ w), actor.lower[ids], actor.upper[ids])
    wc = w_parent @ euler_xyz_matrix(*clipped)
    err = sum(float(np.sum((wc @ rest[c] - m) ** 2)) for c, m in zip(kids, meas))
    return err, wc


def hinge_axis(actor: ActorModel, joint: str) -> int:
    """Index (0, 1, 2 = x, y, z) of the hinge's flexion angle: its limited angle of widest range."""
    best, best_range = 0, -1.0
    for k, axis in enumerate(AXES):
        i = actor.q_index(revolute_name(joint, axis))
        lo, hi = actor.lower[i], actor.upper[i]
        if lo > -np.pi or hi < np.pi:
            if hi - lo > best_range:
                best, best_range = k, hi - lo
    return best


def _hinge_twist(actor: ActorModel, child: str, w: np.ndarray, bone: np.ndarray, x: np.ndarray,
                 valid: np.ndarray, idx: dict[str, int], rest: dict[str, np.ndarray]) -> np.ndarray:
    """``w`` twisted about ``bone`` so that the hinge ``child`` reaches its child by flexion.

    With ``W(ψ) = exp(ψ b̂) W`` the hinge's flexion axis is ``F = W f`` (``f`` the unit axis of its
    flexion angle) and the grandchild's measured direction is ``g``. Flexion about ``f`` moves the
    hinge's rest bone ``o`` on the cone ``f·u = f·o``, so ψ must satisfy
    ``F · exp(−ψ b̂) g = f·o``; by Rodrigues this is ``A cos ψ + B sin ψ + C = f·o`` with
    ``A = F·g − (b̂·g)(F·b̂)``, ``B = −F·(b̂×g)``, ``C = (b̂·g)(F·b̂)``: ``ψ = atan2(B, A) ± acos((f·o − C)/√(A²+B²))``.
    Of the (up to two) roots the one whose clipped hinge pose best reaches the grandchild wins.
    """
    kids = [c for c in actor.rig.children(child) if valid[idx[c]] and np.linalg.norm(rest[c]) > 1e-9]
    if not kids:
        return w
    b = bone / np.linalg.norm(bone)
    g = x[idx[kids[0]]] - x[idx[child]]
    g = g / np.linalg.norm(g)
    o = rest[kids[0]] / np.linalg.norm(rest[kids[0]])
    f = np.eye(3)[hinge_axis(actor, child)]
    big_f = w @ f
    fb, bg = float(big_f @ b), float(b @ g)
    a_, b_, c_ = float(big_f @ g) - bg * fb, -float(big_f @ np.cross(b, g)), bg * fb
    amp = float(np.hypot(a_, b_))
    if amp < 1e-12:
        return w
    base = float(np.arctan2(b_, a_))
    rhs = float(f @ o) - c_
    delta = float(np.arccos(np.clip(rhs / amp, -1.0, 1.0)))
    cands = [pin.exp3(b * (base + s * delta)) @ w for s in (1.0, -1.0)]
    return min(cands, key=lambda wc: _clipped_child(actor, child, wc, x, valid, idx, rest)[0])


def rest_offsets(actor: ActorModel) -> dict[str, np.ndarray]:
    """Rest offset (metres, parent frame = world frame at the neutral pose) of each rig bone."""
    p = mm_to_m(actor.positions_mm(actor.neutral()))
    idx = {j: k for k, j in enumerate(actor.rig.joints)}
    return {c: p[idx[c]] - p[idx[pa]] for pa, c in actor.rig.bones}
