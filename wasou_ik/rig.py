"""Rigs: the joint model a take is mapped onto.

A rig is a named tree of joints with a root, the joints that stay visible under the kimono
(the paper's J'), and the reference joint j_re onto which the suit pose is translated (§7.1).
Rigs are TOML files (see ``wasou_ik/data/rigs/paper25.toml``)::

    name = "paper25"
    root = "hip"
    reference = "head"
    visible = ["head", "right_wrist", "left_wrist", "right_ankle", "left_ankle"]
    [parents]
    hip = ""
    right_pelvis = "hip"
    ...

The joint order of a rig is the order of its ``[parents]`` table; parents come before children.

**IK data** (optional tables; the shipped ``paper25.toml`` has every one, with its tuning record):

* ``feet = ["left_ankle", "right_ankle"]``: two visible joints whose midpoint, seen from the
  reference joint, gives the body axis used to re-orient the reference pose
  (:mod:`wasou_ik.ik.orientation`); without it the IK starts from the head-aligned pose.
* ``[posture]``: the posture weight ``a_j`` (per rad²) of each rotating joint's angles
  (:mod:`wasou_ik.ik.posture`); the root's entry is the root-rotation weight ``a_δ``.
* ``[limits]``: per rotating joint, ``{x = [lo, hi], y = ..., z = ...}`` in degrees on the joint's
  intrinsic XYZ Euler angles (written into a generated actor URDF); an angle not listed is free
  (``±WIDE_LIMIT_RAD``). Without the table every angle is free.
* ``[rest]``: per bone (keyed by its child joint), ``{direction = [x, y, z], length_mm = L}``: the
  rest-pose (T-pose) direction in the parent's frame (x forward, y left, z up; normalised on
  load) and a typical adult length (the default actor). A bone without it gets the suit take's
  median direction when the actor is measured, and no default actor.

**Sides** (optional): ``[sides]`` states the rig's left/right mirror pairs, one entry per pair,
``left joint = "its right partner"``::

    [sides]
    ThighL = "ThighR"
    Arm_01 = "Arm_02"

Each joint must be a joint of the rig and appear in one pair only. These pairs are used as
written, before the name rule of :mod:`wasou_ik.sides` (which still pairs the joints the table
does not name): a rig whose names do not say their side, or say it misleadingly (a studio naming
sides from the camera's view), states them here. Every left/right question about a rig's joints
(IK body frame and heading pair, the limbs of :mod:`wasou_ik.roles`, plausibility checks, report
drawings) goes through :meth:`Rig.lateral_pairs` / :meth:`Rig.side`.

A rig that lacks some IK tables gets the defaults below; :meth:`Rig.ik_defaults_warning` names the
joints and the defaults in one line (logged by the IK and put in the run summary).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from .data_files import TableKind, read_table, shipped
from .errors import InputError
from .sides import lateral_pairs, name_side


DEFAULT_RIG = "paper25"

#: Posture weight (per rad²) of a rotating joint without a ``[posture]`` entry.
DEFAULT_ANGLE_WEIGHT = 1.0
#: Root-rotation weight ``a_δ`` (per rad²) when the root has no ``[posture]`` entry.
DEFAULT_ROOT_ROTATION_WEIGHT = 50.0
#: Limit of an Euler angle without an entry in ``[limits]`` (radians): ±2π, effectively free but
#: finite, so that box-constrained solvers have bounds.
WIDE_LIMIT_RAD = 2.0 * math.pi
#: Axes of a rotating joint's three revolute joints, in composition order (``R_x R_y R_z``).
EULER_AXES: tuple[str, ...] = ("x", "y", "z")

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class Rig:
    """A joint tree with the kimono's visible joints and the alignment reference.

    Attributes
    ----------
    name:
        Rig name (``paper25`` for the paper's Table 1).
    joints:
        Joint names; every parent precedes its children.
    parents:
        Parent name of each joint, ``None`` for the root (same order as ``joints``).
    visible:
        Joints measurable under the kimono (J' ⊂ J).
    reference:
        Reference joint j_re ∈ J' for the rigid alignment of §7.1.
    source:
        File the rig was read from.
    feet:
        Two visible joints for the re-orientation's body axis, or ``None``.
    posture:
        ``(joint, a_j)`` per rad² from ``[posture]`` (the root's entry is ``a_δ``).
    limits:
        ``(joint, axis, lower, upper)`` radians from ``[limits]``; ``None`` when the rig has no
        ``[limits]`` table.
    rest:
        ``(joint, unit direction, typical length mm)`` per bone from ``[rest]`` (length NaN when
        not given).
    sides:
        ``(left, right)`` mirror pairs stated in ``[sides]`` (used before the name rule).
    """

    name: str
    joints: tuple[str, ...]
    parents: tuple[str | None, ...]
    visible: tuple[str, ...]
    reference: str
    source: str = ""
    feet: tuple[str, str] | None = None
    posture: tuple[tuple[str, float], ...] = ()
    limits: tuple[tuple[str, str, float, float], ...] | None = None
    rest: tuple[tuple[str, tuple[float, float, float], float], ...] = ()
    sides: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        src = self.source or self.name
        if len(set(self.joints)) != len(self.joints):
            raise InputError(src, "parents", "duplicate joint names")
        roots = [j for j, p in zip(self.joints, self.parents) if p is None]
        if len(roots) != 1:
            raise InputError(src, "parents", f"exactly one root needed, found {roots or 'none'}")
        seen: set[str] = set()
        for j, p in zip(self.joints, self.parents):
            if p is not None and p not in seen:
                raise InputError(src, f"parents.{j}",
                                 f"parent {p!r} is unknown or listed after its child (cycles are not allowed)")
            seen.add(j)
        for j in self.visible:
            if j not in seen:
                raise InputError(src, "visible", f"{j!r} is not a joint of the rig")
        if self.reference not in self.visible:
            raise InputError(src, "reference", f"{self.reference!r} must be one of the visible joints {list(self.visible)}")
        if self.feet is not None:
            if len(self.feet) != 2 or len(set(self.feet)) != 2:
                raise InputError(src, "feet", f"must name two different joints, got {list(self.feet)}")
            for f in self.feet:
                if f not in self.visible or f == self.reference:
                    raise InputError(src, "feet", f"{f!r} must be a visible joint other than the reference "
                                     f"(visible: {list(self.visible)})")
        rotating = set(self.rotating)
        for j, w in self.posture:
            if j not in seen:
                raise InputError(src, f"posture.{j}", "not a joint of the rig")
            if j != self.root and j not in rotating:
                raise InputError(src, f"posture.{j}", "a leaf joint has no angles to weigh")
            if not (math.isfinite(w) and w >= 0):
                raise InputError(src, f"posture.{j}", f"weight must be a finite number >= 0, got {w!r}")
        for j, axis, lo, hi in self.limits or ():
            if j not in rotating:
                raise InputError(src, f"limits.{j}", "not a rotating joint of the rig (only joints with "
                                 "children and a parent have angles)")
            if axis not in EULER_AXES:
                raise InputError(src, f"limits.{j}.{axis}", "axis must be x, y or z")
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise InputError(src, f"limits.{j}.{axis}", f"needs [lower, upper] with lower <= upper, got "
                                 f"[{lo / _DEG:g}, {hi / _DEG:g}] degrees")
        for j, d, length in self.rest:
            if j not in seen or j == self.root:
                raise InputError(src, f"rest.{j}", "not a bone of the rig (a bone is keyed by its child joint)")
            if not (math.isnan(length) or (math.isfinite(length) and length >= 0)):
                raise InputError(src, f"rest.{j}.length_mm", f"must be a length >= 0 in mm, got {length!r}")
        paired: dict[str, str] = {}
        for left, right in self.sides:
            for j in (left, right):
                if j not in seen:
                    raise InputError(src, f"sides.{left}", f"{j!r} is not a joint of the rig")
            if left == right:
                raise InputError(src, f"sides.{left}", "a joint cannot be its own mirror partner")
            for j in (left, right):
                if j in paired:
                    raise InputError(src, f"sides.{left}", f"{j!r} is already in the pair {paired[j]}; "
                                     "pairs must be disjoint")
                paired[j] = f"{left} = {right!r}"

    @property
    def root(self) -> str:
        """The root joint (``hip`` on the paper's rig)."""
        return self.joints[self.parents.index(None)]

    @property
    def hidden(self) -> tuple[str, ...]:
        """Joints the kimono hides: J \\ J'."""
        return tuple(j for j in self.joints if j not in self.visible)

    def parent(self, joint: str) -> str | None:
        """Parent of ``joint`` (``None`` for the root)."""
        return self.parents[self.index(joint)]

    def children(self, joint: str) -> tuple[str, ...]:
        """Direct children of ``joint`` in rig order."""
        return tuple(j for j, p in zip(self.joints, self.parents) if p == joint)

    def index(self, joint: str) -> int:
        """Position of ``joint`` in :attr:`joints`."""
        try:
            return self.joints.index(joint)
        except ValueError:
            raise InputError(self.source or self.name, "joints",
                             f"no joint {joint!r} in rig {self.name}") from None

    @property
    def parent_indices(self) -> tuple[int, ...]:
        """Index of each joint's parent, ``-1`` for the root."""
        return tuple(-1 if p is None else self.joints.index(p) for p in self.parents)

    @property
    def bones(self) -> tuple[tuple[str, str], ...]:
        """``(parent, child)`` for every non-root joint, in rig order (a bone is keyed by its child)."""
        return tuple((p, j) for j, p in zip(self.joints, self.parents) if p is not None)

    @property
    def rotating(self) -> tuple[str, ...]:
        """Non-root joints with at least one child: the joints with three Euler angles each."""
        has_child = {p for p in self.parents if p is not None}
        return tuple(j for j, p in zip(self.joints, self.parents) if p is not None and j in has_child)

    # ------------------------------------------------------------------ sides
    def lateral_pairs(self, among: Iterable[str] | None = None) -> tuple[tuple[str, str], ...]:
        """``(left, right)`` mirror pairs of the rig with both members in ``among`` (default: every
        joint), in rig order of the left members: the ``[sides]`` table first, then the name rule
        (:func:`wasou_ik.sides.lateral_pairs`)."""
        return lateral_pairs(self.joints, among, explicit=self.sides)

    def side(self, joint: str) -> int:
        """``+1`` left, ``-1`` right, ``0`` neither: ``[sides]`` first, then the name rule
        (:func:`wasou_ik.sides.name_side`)."""
        return name_side(joint, self.sides)

    # ------------------------------------------------------------------ IK data
    def posture_weight(self, joint: str) -> float:
        """``a_j`` of a rotating joint (per rad²), :data:`DEFAULT_ANGLE_WEIGHT` without an entry."""
        return dict(self.posture).get(joint, DEFAULT_ANGLE_WEIGHT)

    @property
    def root_rotation_weight(self) -> float:
        """``a_δ`` (per rad²): the root's ``[posture]`` entry, else :data:`DEFAULT_ROOT_ROTATION_WEIGHT`."""
        return dict(self.posture).get(self.root, DEFAULT_ROOT_ROTATION_WEIGHT)

    def joint_limit(self, joint: str, axis: str) -> tuple[float, float]:
        """``(lower, upper)`` radians of ``θ_{joint,axis}``: ``[limits]``, else ``±WIDE_LIMIT_RAD``."""
        for j, a, lo, hi in self.limits or ():
            if j == joint and a == axis:
                return lo, hi
        return -WIDE_LIMIT_RAD, WIDE_LIMIT_RAD

    def rest_direction(self, joint: str) -> tuple[float, float, float] | None:
        """Unit rest direction of the bone ending at ``joint`` (``[rest]``), or ``None``."""
        for j, d, _length in self.rest:
            if j == joint:
                return d
        return None

    def typical_length_mm(self, joint: str) -> float | None:
        """Typical length (mm) of the bone ending at ``joint`` (``[rest]``), or ``None``."""
        for j, _d, length in self.rest:
            if j == joint and not math.isnan(length):
                return length
        return None

    def ik_defaults(self) -> tuple[str, ...]:
        """What the IK takes from the defaults because this rig does not say it, one phrase each
        naming the joints (empty for a rig with every IK table, such as ``paper25``)."""
        out: list[str] = []
        named: list[tuple[str, ...]] = []

        def names(joints: list[str]) -> str:
            key = tuple(joints)
            if key in named:
                return "the same joints"
            named.append(key)
            return ", ".join(joints)

        weighted = dict(self.posture)
        no_weight = [j for j in self.rotating if j not in weighted]
        if no_weight:
            out.append(f"posture weight {DEFAULT_ANGLE_WEIGHT:g}/rad² for {names(no_weight)}")
        if self.root not in weighted:
            out.append(f"root rotation weight {DEFAULT_ROOT_ROTATION_WEIGHT:g}/rad² for {self.root}")
        if self.limits is None and self.rotating:
            out.append(f"joint limits ±{WIDE_LIMIT_RAD / _DEG:g}° for {names(list(self.rotating))}")
        no_rest = [c for _p, c in self.bones if self.rest_direction(c) is None]
        if no_rest:
            out.append(f"rest directions of the suit take for the bones to {names(no_rest)}")
        if self.feet is None:
            out.append("no re-orientation of the reference pose (no feet)")
        return tuple(out)

    def ik_defaults_warning(self) -> str | None:
        """One line naming the joints and the defaults the IK uses for them, or ``None``."""
        parts = self.ik_defaults()
        if not parts:
            return None
        return (f"rig {self.name} ({self.source or self.name}) lacks IK data, defaults used: " + "; ".join(parts)
                + " (feet, [posture], [limits], [rest]: see wasou_ik/data/rigs/paper25.toml)")

    @property
    def edges(self) -> tuple[tuple[int, int], ...]:
        """Bones as ``(parent_index, child_index)`` pairs (skeleton edges for drawing)."""
        idx = {j: i for i, j in enumerate(self.joints)}
        return tuple((idx[p], idx[c]) for p, c in self.bones)


def parse_rig(data: dict, source: str) -> Rig:
    """A :class:`Rig` from the parsed TOML table ``data``; errors name ``source`` and the key."""
    known = {"name", "root", "reference", "visible", "parents", "feet", "posture", "limits", "rest", "sides"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(source, unknown[0], f"unknown key; a rig file has {', '.join(sorted(known))}")
    for key in ("name", "parents", "visible", "reference"):
        if key not in data:
            raise InputError(source, key, "missing")
    parents_tab = data["parents"]
    if not isinstance(parents_tab, dict) or not parents_tab:
        raise InputError(source, "parents", "must be a table joint = \"parent\"")
    joints = tuple(str(j) for j in parents_tab)
    parents = tuple((str(p) or None) for p in parents_tab.values())
    rig = Rig(name=str(data["name"]), joints=joints, parents=parents,
              visible=tuple(str(v) for v in data["visible"]), reference=str(data["reference"]),
              source=source, feet=_feet(data, source), posture=_posture(data, source),
              limits=_limits(data, source), rest=_rest(data, source), sides=_sides(data, source))
    if "root" in data and data["root"] != rig.root:
        raise InputError(source, "root", f"says {data['root']!r} but the tree's root is {rig.root!r}")
    return rig


def _number(value: object, source: str, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, field, f"must be a number, got {value!r}")
    return float(value)


def _table(data: dict, key: str, source: str) -> dict:
    tab = data.get(key, {})
    if not isinstance(tab, dict):
        raise InputError(source, key, "must be a table")
    return tab


def _feet(data: dict, source: str) -> tuple[str, str] | None:
    if "feet" not in data:
        return None
    feet = data["feet"]
    if not isinstance(feet, list) or len(feet) != 2 or not all(isinstance(f, str) for f in feet):
        raise InputError(source, "feet", f"must be a list of two joint names, got {feet!r}")
    return (feet[0], feet[1])


def _sides(data: dict, source: str) -> tuple[tuple[str, str], ...]:
    out = []
    for left, right in _table(data, "sides", source).items():
        if not isinstance(right, str) or not right:
            raise InputError(source, f"sides.{left}", f"must name the right partner as a string, got {right!r}")
        out.append((str(left), right))
    return tuple(out)


def _posture(data: dict, source: str) -> tuple[tuple[str, float], ...]:
    tab = _table(data, "posture", source)
    return tuple((str(j), _number(w, source, f"posture.{j}")) for j, w in tab.items())


def _limits(data: dict, source: str) -> tuple[tuple[str, str, float, float], ...] | None:
    if "limits" not in data:
        return None
    out = []
    for j, axes in _table(data, "limits", source).items():
        if not isinstance(axes, dict):
            raise InputError(source, f"limits.{j}", "must be a table {x = [lo, hi], y = [lo, hi], z = [lo, hi]} "
                             "(degrees)")
        for axis, pair in axes.items():
            field = f"limits.{j}.{axis}"
            if not isinstance(pair, list) or len(pair) != 2:
                raise InputError(source, field, f"must be [lower, upper] in degrees, got {pair!r}")
            out.append((str(j), str(axis), _number(pair[0], source, field) * _DEG,
                        _number(pair[1], source, field) * _DEG))
    return tuple(out)


def _rest(data: dict, source: str) -> tuple[tuple[str, tuple[float, float, float], float], ...]:
    out = []
    for j, entry in _table(data, "rest", source).items():
        if not isinstance(entry, dict) or "direction" not in entry:
            raise InputError(source, f"rest.{j}", "must be a table {direction = [x, y, z], length_mm = L}")
        extra = sorted(set(entry) - {"direction", "length_mm"})
        if extra:
            raise InputError(source, f"rest.{j}.{extra[0]}", "unknown key; a rest entry has direction, length_mm")
        d = entry["direction"]
        if not isinstance(d, list) or len(d) != 3:
            raise InputError(source, f"rest.{j}.direction", f"must be [x, y, z], got {d!r}")
        v = [_number(c, source, f"rest.{j}.direction") for c in d]
        norm = math.sqrt(sum(c * c for c in v))
        if not (math.isfinite(norm) and norm > 0):
            raise InputError(source, f"rest.{j}.direction", f"must be a finite non-zero vector, got {d!r}")
        length = _number(entry["length_mm"], source, f"rest.{j}.length_mm") if "length_mm" in entry else math.nan
        out.append((str(j), _unit(v), length))
    return tuple(out)


def _unit(v: list[float]) -> tuple[float, float, float]:
    """``v / ‖v‖`` with numpy's arithmetic (the rest directions' historical values, bit for bit)."""
    a = np.asarray(v, dtype=float)
    a = a / np.linalg.norm(a)
    return (float(a[0]), float(a[1]), float(a[2]))


#: How rig tables are found and named in errors (:mod:`wasou_ik.data_files`).
RIG_TABLES = TableKind(folder="rigs", prefix="rig", field="rig", what="rig", unknown_source="rig", unknown_field="rig")


def shipped_rigs() -> tuple[str, ...]:
    """Names of the rigs shipped with wasou-ik."""
    return shipped(RIG_TABLES)


def load_rig(name_or_path: str | Path | None = None) -> Rig:
    """A shipped rig by name (default ``paper25``) or a rig TOML file by path."""
    if name_or_path is None:
        name_or_path = DEFAULT_RIG
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise InputError("rig", "rig", f"must be a rig name or a TOML path, got {name_or_path!r}")
    data, source = read_table(name_or_path, RIG_TABLES)
    return parse_rig(data, source)
