"""Sanity checks on a freshly loaded take: length unit and a leading T-pose.

Every joint these checks need is found from the rig by its role (:mod:`wasou_ik.roles`: the
legs and arms from the rig's left/right pairs, visible joints and tree), never by a ``paper25``
name, so a renamed or reordered rig gets the same verdicts. A rig whose roles cannot be found is
named in one warning line (:func:`wasou_ik.roles.body_roles`) and the check that needs them is skipped.

Unit: the femur (a leg's hip socket → knee, ``paper25``'s ``*_pelvis`` → ``*_knee``) of an adult is
250–650 mm (:data:`wasou_ik.units.FEMUR_RANGE_MM`). A median femur outside that range under the declared
unit means the unit is wrong; :func:`check_unit` raises :class:`UnitError` naming the unit under
which the femur would be plausible (:func:`wasou_ik.units.suggest_unit`).

Bones: after the unit, every bone of the rig must have a median length within
:data:`BONE_RANGES_MM` when it has a role there (the long bones of an adult, with wide margins:
the shared takes measure femur 390-477, tibia 375-498, upper arm 240-275, forearm 185-257 mm)
and every other bone at most :data:`MAX_BONE_MM` (the shared takes: 274 mm at most).
:func:`check_bones` raises :class:`InputError` naming the bone. A corrupt OFFSET or marker
(a forearm of 1e6) is refused here rather than bent into an absurd skeleton.

T-pose: a frame is a T-pose when both arms are straight out to the side: the upper arm
(shoulder → elbow) and the forearm (elbow → wrist) make less than 20° with the horizontal plane,
the two arms point in opposite directions (cosine < −0.8) and the wrists are farther apart than
the shoulders plus both arms' lengths times 0.8. :func:`tpose_frames` tests frame 0, where
converters prepend one.

The functions take the ``rig`` the take is mapped onto (default: :data:`wasou_ik.rig.DEFAULT_RIG`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, UnitError
from ..rig import Rig, load_rig
from ..roles import FEMUR, FOREARM, TIBIA, UPPER_ARM, body_roles
from .points import SourcePoints
from ..take import POSITION_LIMIT_MM, Take
from ..units import FEMUR_RANGE_MM, mm_per_unit, suggest_unit

#: Plausible median lengths (mm) of the long bones, keyed by their role (:mod:`wasou_ik.roles`).
BONE_RANGES_MM: dict[str, tuple[float, float]] = {
    FEMUR: FEMUR_RANGE_MM,  # hip socket -> knee
    TIBIA: (250.0, 600.0),  # knee -> ankle
    UPPER_ARM: (150.0, 450.0),  # shoulder -> elbow
    FOREARM: (120.0, 400.0),  # elbow -> wrist
}
#: Longest plausible median of any other bone (mm).
MAX_BONE_MM = 600.0


def femur_median_mm(take: Take, rig: Rig | None = None) -> float | None:
    """Median femur length (mm) over both legs of ``rig`` and all frames of ``take``, ``None``
    without those joints (or when the rig's legs cannot be found)."""
    lengths = []
    for p, c in body_roles(rig or load_rig()).femurs():
        if p in take.joints and c in take.joints:
            lengths.append(np.linalg.norm(take.joint(c) - take.joint(p), axis=1))
    if not lengths:
        return None
    values = np.concatenate(lengths)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else None


def check_unit(take: Take, unit: str, rig: Rig | None = None) -> None:
    """Raise :class:`UnitError` when the femur is implausible under ``unit`` (module docstring)."""
    rig = rig or load_rig()
    femur = femur_median_mm(take, rig)
    if femur is None:
        return
    lo, hi = FEMUR_RANGE_MM
    if lo <= femur <= hi:
        return
    hint = suggest_unit(femur, mm_per_unit(unit))
    value = femur / mm_per_unit(unit)
    advice = f"; the file is probably in {hint} (pass unit={hint})" if hint else "; no known unit makes it plausible"
    bones = ", ".join(f"{top}->{knee}" for top, knee in body_roles(rig).femurs())
    raise UnitError(take.source, "unit",
                    f"femur ({bones}) median is {value:.4g} {unit}"
                    f"{'' if mm_per_unit(unit) == 1.0 else f' = {femur:.4g} mm'}, outside the plausible "
                    f"{lo:.0f}-{hi:.0f} mm{advice}")


def check_points(points: SourcePoints, scale: float) -> None:
    """Refuse a file whose own points (mapped or not) hold infinities or absurd values.

    ``scale`` is mm per file unit. Every coordinate must be NaN (missing) or finite with
    ``|x · scale| ≤`` :data:`wasou_ik.take.POSITION_LIMIT_MM`; a BVH cannot express a missing
    sample, so a NaN there (a ``nan`` OFFSET or channel) is refused too. Checked before the
    values are scaled, so nothing overflows.
    """
    pos = np.asarray(points.positions, dtype=np.float64)
    if not pos.size:
        return
    with np.errstate(invalid="ignore", over="ignore"):
        bad = np.isinf(pos) | (np.abs(np.nan_to_num(pos, nan=0.0, posinf=0.0, neginf=0.0)) > POSITION_LIMIT_MM / scale)
    if points.fmt == "bvh":
        bad |= np.isnan(pos)
    if bad.any():
        f, j, _ = np.argwhere(bad)[0]
        n = int(bad.any(axis=2).sum())
        kind = "not finite or" if points.fmt == "bvh" else "infinite or"
        raise InputError(points.source, f"point {points.names[j]}",
                         f"{n} sample(s) {kind} beyond ±{POSITION_LIMIT_MM:g} mm (first: row {f}, value "
                         f"{pos[f, j].tolist()}); the file is corrupt")


def check_bones(take: Take, rig: Rig) -> None:
    """Raise :class:`InputError` when a bone's median length is implausible (module docstring)."""
    from ..bones import bone_lengths

    roles = body_roles(rig).bone_roles()
    for child, b in bone_lengths(take, rig).items():
        if not b.valid_frames or not np.isfinite(b.median_mm):
            continue
        lo, hi = BONE_RANGES_MM.get(roles.get(child, ""), (0.0, MAX_BONE_MM))
        if not lo <= b.median_mm <= hi:
            raise InputError(take.source, f"bone {b.parent}->{child}",
                             f"median length {b.median_mm:.4g} mm over {b.valid_frames} frames is outside the "
                             f"plausible {lo:.0f}-{hi:.0f} mm (a corrupt offset or marker?)")


def _horizontal_deg(v: np.ndarray, up: np.ndarray) -> float:
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0:
        return 90.0
    return float(np.degrees(np.arcsin(min(1.0, abs(v @ up) / n))))


def is_tpose(take: Take, row: int, rig: Rig | None = None) -> bool:
    """Whether row ``row`` of ``take`` (joints of ``rig``, any up axis) is a T-pose (module
    docstring); ``False`` when the rig's arms cannot be found or the take lacks their joints."""
    arms_of = body_roles(rig or load_rig()).arms
    if arms_of is None or take.n_frames <= row:
        return False
    if not all(j in take.joints for arm in arms_of for j in (arm.top, arm.middle, arm.end)):
        return False
    up = np.eye(3)["xyz".index(take.up_axis)]

    def at(j: str) -> np.ndarray:
        return take.positions[row, take.index(j)]

    arms = []
    for arm in arms_of:
        upper = at(arm.middle) - at(arm.top)
        fore = at(arm.end) - at(arm.middle)
        if max(_horizontal_deg(upper, up), _horizontal_deg(fore, up)) > 20.0:
            return False
        arms.append((upper + fore, np.linalg.norm(upper) + np.linalg.norm(fore)))
    (a, la), (b, lb) = arms
    cos = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    left, right = arms_of
    span = np.linalg.norm(at(left.end) - at(right.end))
    shoulders = np.linalg.norm(at(left.top) - at(right.top))
    return bool(cos < -0.8 and span > shoulders + 0.8 * (la + lb))


def tpose_frames(take: Take, rig: Rig | None = None) -> list[int]:
    """Frame numbers (source numbering) of a leading T-pose: ``[first_frame]`` or ``[]``."""
    return [take.first_frame] if is_tpose(take, 0, rig) else []


def drop_leading_tpose(take: Take) -> Take:
    """``take`` without the T-pose frames recorded in ``take.meta.tpose_frames`` that open it.

    The leading run ``first_frame, first_frame + 1, …`` of those frames is cropped off, unless
    it covers the whole take (then the take is returned as it is).
    """
    tpose = set(take.meta.tpose_frames)
    lead = 0
    while take.first_frame + lead in tpose:
        lead += 1
    if lead and lead < take.n_frames:
        return take.crop(take.first_frame + lead, None)
    return take
