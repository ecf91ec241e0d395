"""Rig + rest bone offsets -> URDF text in the ``skeleton_urdf/`` conventions.

Structure (see ``skeleton_urdf/README.md``):

* one link per rig joint, named after it; the root link (``hip``) gets its free-flyer at load time;
* a *rotating* joint ``j`` (one with children) hangs from its parent link by three revolute joints
  ``j_rx``, ``j_ry``, ``j_rz`` with axes x, y, z, in that order, separated by the zero-length
  links ``j_rx_link`` and ``j_ry_link``. The first of them carries the rest offset, so the local
  transform of eq. (20) is ``M_j = [R_x(θ_{j,x}) R_y(θ_{j,y}) R_z(θ_{j,z})  t_j; 0 1]`` with
  ``t_j = o_j`` (metres) — intrinsic XYZ Euler angles;
* a leaf joint (no children: toe ends, head top, wrists of a hand-less rig) rotates nothing and hangs
  by the fixed joint ``j_fixed`` at its offset;
* limits come from the rig (its ``[limits]`` table, :meth:`wasou_ik.rig.Rig.joint_limit`).

Lengths enter in millimetres and are written in metres through :func:`wasou_ik.units.mm_to_m`.
"""

from __future__ import annotations

from typing import Mapping
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from ..errors import InputError
from ..rig import EULER_AXES, Rig
from ..units import mm_to_m

AXES: tuple[str, ...] = EULER_AXES
_AXIS_VEC = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}


def rotating_joints(rig: Rig) -> tuple[str, ...]:
    """Non-root rig joints with at least one child: each gets three revolute joints."""
    return rig.rotating


def leaf_joints(rig: Rig) -> tuple[str, ...]:
    """Rig joints without children: each hangs by a fixed joint."""
    return tuple(j for j in rig.joints if not rig.children(j))


def revolute_name(joint: str, axis: str) -> str:
    """URDF name of the revolute joint for ``θ_{joint,axis}`` (``right_knee_ry``)."""
    return f"{joint}_r{axis}"


def _num(x: float) -> str:
    v = float(x)
    if v == 0.0:
        return "0"
    return repr(v)


def urdf_text(rig: Rig, offsets_mm: Mapping[str, np.ndarray], name: str = "actor",
              comment: str = "") -> str:
    """The URDF of the actor with rest bone offsets ``offsets_mm`` (child joint -> (3,) mm).

    Raises :class:`InputError` when an offset is missing or not finite.
    """
    src = "offsets"
    lines = ['<?xml version="1.0"?>']
    if comment:
        lines.append("<!-- " + escape(comment.replace("--", "- -")) + " -->")
    lines.append(f"<robot name={quoteattr(name)}>")
    lines.append(f"  <!-- wasou-ik actor on rig {escape(rig.name)}: conventions in skeleton_urdf/README.md -->")
    for joint in rig.joints:
        lines.append(f"  <link name={quoteattr(joint)}/>")
    rotating = set(rotating_joints(rig))
    for parent, child in rig.bones:
        if child not in offsets_mm:
            raise InputError(src, child, f"no rest offset for the bone {parent} -> {child}")
        off = np.asarray(offsets_mm[child], dtype=float).reshape(3)
        if not np.all(np.isfinite(off)):
            raise InputError(src, child, f"rest offset {off.tolist()} is not finite")
        xyz = " ".join(_num(v) for v in mm_to_m(off))
        length = float(np.linalg.norm(off))
        lines.append(f"  <!-- bone {parent} -> {child}: {length:.3f} mm -->")
        if child not in rotating:
            lines.append(f"  <joint name={quoteattr(child + '_fixed')} type=\"fixed\">")
            lines.append(f"    <parent link={quoteattr(parent)}/><child link={quoteattr(child)}/>")
            lines.append(f"    <origin xyz=\"{xyz}\" rpy=\"0 0 0\"/>")
            lines.append("  </joint>")
            continue
        links = [parent, f"{child}_rx_link", f"{child}_ry_link", child]
        for link in links[1:3]:
            lines.append(f"  <link name={quoteattr(link)}/>")
        for k, axis in enumerate(AXES):
            lo, hi = rig.joint_limit(child, axis)
            lines.append(f"  <joint name={quoteattr(revolute_name(child, axis))} type=\"revolute\">")
            lines.append(f"    <parent link={quoteattr(links[k])}/><child link={quoteattr(links[k + 1])}/>")
            origin = xyz if k == 0 else "0 0 0"
            lines.append(f"    <origin xyz=\"{origin}\" rpy=\"0 0 0\"/>")
            lines.append(f"    <axis xyz=\"{_AXIS_VEC[axis]}\"/>")
            lines.append(f"    <limit lower=\"{_num(lo)}\" upper=\"{_num(hi)}\" effort=\"100\" velocity=\"20\"/>")
            lines.append("  </joint>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
