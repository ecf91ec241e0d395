"""A fitted motion as BVH on the actor's own skeleton (for Blender, MotionBuilder, ...).

Our Euler chain maps onto BVH channels directly. BVH poses a joint by ``OFFSET`` (the bone in the
parent's frame) and rotation channels multiplied in the listed order, which is exactly the actor's
``M_j`` (eq. 20): ``OFFSET = o_j``, ``R_j = R_x(θ_{j,x}) R_y(θ_{j,y}) R_z(θ_{j,z})``.

BVH is Y-up by convention (Blender's importer assumes it), so by default the whole motion is
expressed in the Y-up world ``x' = C x`` with ``C`` the +90° rotation about x (``z → y``,
``y → −z``). Conjugating, ``C R_x(a) R_y(b) R_z(c) Cᵀ = R_x(a) R_z(−b) R_y(c)``: every joint is
written with ``CHANNELS 3 Xrotation Zrotation Yrotation`` and values ``(θ_x, −θ_y, θ_z)`` in degrees,
offsets as ``C o_j`` and the root position as ``C X_root``, in the file's ``unit`` (default metres:
Blender's importer takes one BVH unit as one metre at its default scale 1.0, so the actor comes in
at real size; ``cm`` suits MotionBuilder, whose scene unit is the centimetre; ``mm`` is the
project's own unit). The unit and the first frame number are stated on the first line,
``HIERARCHY # unit: m; first_frame: 100``, which the project's reader recognises
(:mod:`wasou_ik.io.bvh`) and Blender and bvhio pass over. The root's rotation
``R_root`` (the free-flyer quaternion) is split into the same XYZ Euler angles
(:func:`wasou_ik.actor.euler.euler_xyz_angles`) and unwrapped over time. With ``up_axis="z"`` the
file keeps our Z-up world and plain ``Xrotation Yrotation Zrotation`` channels.

Leaves (toe ends, head top, hand-less wrists) are written as joints with three zero channels and an
``End Site`` a quarter of their bone further on, so that they keep their names and show as bones.
A frame that was not fitted (``NaN`` angles) cannot be written: :class:`InputError` unless
``hold_missing`` (then the previous fitted frame is repeated and the frames are logged).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..take import up_axis_rotation
from ..units import m_to_mm, mm_per_unit
from .euler import euler_xyz_angles
from .model import ActorModel
from .suit_fit import SuitFit
from .urdf_writer import AXES, revolute_name

log = logging.getLogger(__name__)

#: Length unit of BVH exports: metres import at real size in Blender (scale 1.0).
DEFAULT_BVH_UNIT = "m"


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    x, y, z, w = quat / np.linalg.norm(quat)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _check_conventions(actor: ActorModel) -> None:
    src = actor.urdf_path or "urdf"
    for j in actor.tree.joints:
        if any(v != 0.0 for v in j.rpy):
            raise InputError(src, f"joint {j.name}", "BVH export needs origins without rpy (skeleton_urdf conventions)")
    for joint in actor.rig.joints:
        if actor.rig.parent(joint) is None or not actor.rig.children(joint):
            continue
        for axis in AXES:
            if revolute_name(joint, axis) not in actor.joint_q_index:
                raise InputError(src, f"joint {revolute_name(joint, axis)}",
                                 "missing: BVH export needs the j_rx, j_ry, j_rz chain of skeleton_urdf/README.md")


def bvh_text(actor: ActorModel, fit: SuitFit, up_axis: str = "y", hold_missing: bool = False,
             unit: str = DEFAULT_BVH_UNIT) -> str:
    """The BVH text of ``fit`` on ``actor``'s skeleton (see the module docstring); lengths in ``unit``."""
    _check_conventions(actor)
    per_mm = 1.0 / mm_per_unit(unit, "unit")
    digits = 6 + max(0, round(np.log10(mm_per_unit(unit, "unit"))))  # 1e-6 mm at any unit
    rig = actor.rig
    if up_axis not in ("y", "z"):
        raise InputError("up_axis", "up_axis", f"BVH export writes Y-up or Z-up, not {up_axis!r}")
    c = up_axis_rotation("z", up_axis)
    q = np.array(fit.q, dtype=float)
    bad = np.flatnonzero(~np.isfinite(q).all(axis=1))
    if bad.size:
        if not hold_missing or bad.size == len(q):
            raise InputError(fit.source or "fit", "q", f"{bad.size} frames were not fitted (first: frame "
                             f"{int(fit.frames[bad[0]])}); BVH cannot store missing frames")
        log.warning("%s: holding the previous pose over %d unfitted frames", fit.source, bad.size)
        first_ok = int(np.flatnonzero(np.isfinite(q).all(axis=1))[0])
        for n in range(len(q)):
            if not np.isfinite(q[n]).all():
                q[n] = q[n - 1] if n > 0 and n > first_ok else q[first_ok]
    rest = actor.positions_mm(actor.neutral())
    idx = {j: k for k, j in enumerate(rig.joints)}

    def offset(joint: str) -> np.ndarray:
        parent = rig.parent(joint)
        return per_mm * (c @ (rest[idx[joint]] - (rest[idx[parent]] if parent else rest[idx[joint]])))

    order = "Xrotation Zrotation Yrotation" if up_axis == "y" else "Xrotation Yrotation Zrotation"

    def to_channels(a: np.ndarray, b: np.ndarray, cc: np.ndarray) -> list[np.ndarray]:
        return [a, -b, cc] if up_axis == "y" else [a, b, cc]

    first = int(fit.frames[0]) if len(fit.frames) else 0
    lines = [f"HIERARCHY # unit: {unit}" + (f"; first_frame: {first}" if first else "")]
    columns: list[np.ndarray] = []

    def fmt(v: np.ndarray) -> str:
        return " ".join(f"{x:.{digits}f}" for x in v)

    def emit(joint: str, depth: int) -> None:
        pad = "\t" * depth
        kids = rig.children(joint)
        if rig.parent(joint) is None:
            lines.append(f"ROOT {joint}")
            lines.append(pad + "{")
            lines.append(pad + "\tOFFSET 0.000000 0.000000 0.000000")
            lines.append(pad + f"\tCHANNELS 6 Xposition Yposition Zposition {order}")
            pos = per_mm * (m_to_mm(q[:, 0:3]) @ c.T)
            angles = np.array([euler_xyz_angles(_quat_matrix(qq[3:7])) for qq in q])
            angles = np.unwrap(angles, axis=0)
            columns.extend([pos[:, 0], pos[:, 1], pos[:, 2]])
            columns.extend(np.rad2deg(a) for a in to_channels(*angles.T))
        else:
            lines.append(pad + f"JOINT {joint}")
            lines.append(pad + "{")
            lines.append(pad + f"\tOFFSET {fmt(offset(joint))}")
            lines.append(pad + f"\tCHANNELS 3 {order}")
            if kids:
                th = [q[:, actor.q_index(revolute_name(joint, ax))] for ax in AXES]
                columns.extend(np.rad2deg(a) for a in to_channels(*th))
            else:
                columns.extend([np.zeros(len(q))] * 3)
        for kid in kids:
            emit(kid, depth + 1)
        if not kids:
            tip = 0.25 * offset(joint)
            if not np.linalg.norm(tip) > 0:
                tip = per_mm * (c @ np.array([0.0, 0.0, 10.0]))
            lines.append(pad + "\tEnd Site")
            lines.append(pad + "\t{")
            lines.append(pad + f"\t\tOFFSET {fmt(tip)}")
            lines.append(pad + "\t}")
        lines.append(pad + "}")

    emit(rig.root, 0)
    lines.append("MOTION")
    lines.append(f"Frames: {len(q)}")
    lines.append(f"Frame Time: {1.0 / fit.fps:.10f}")
    data = np.stack(columns, axis=1) if columns else np.zeros((len(q), 0))
    for row in data:  # the root position (3 lengths), then angles in degrees
        lines.append(fmt(row[:3]) + " " + " ".join(f"{v:.6f}" for v in row[3:]))
    return "\n".join(lines) + "\n"


def write_bvh(path: str | Path, actor: ActorModel, fit: SuitFit, up_axis: str = "y",
              hold_missing: bool = False, unit: str = DEFAULT_BVH_UNIT) -> Path:
    """Write :func:`bvh_text` to ``path`` atomically; returns the path."""
    text = bvh_text(actor, fit, up_axis=up_axis, hold_missing=hold_missing, unit=unit)
    with atomic_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
