"""Sanity checks on a freshly loaded take: length unit and a leading T-pose.

Unit: the femur (``*_pelvis`` → ``*_knee``) of an adult is 250–650 mm
(:data:`wasou_ik.units.FEMUR_RANGE_MM`). A median femur outside that range under the declared
unit means the unit is wrong; :func:`check_unit` raises :class:`UnitError` naming the unit under
which the femur would be plausible (:func:`wasou_ik.units.suggest_unit`).

Bones: after the unit, every bone of the rig (keyed by its child joint, sides folded) must have a
median length within :data:`BONE_RANGES_MM` (the long bones of an adult, with wide margins:
the shared takes measure femur 390-477, tibia 375-498, upper arm 240-275, forearm 185-257 mm)
and every other bone at most :data:`MAX_BONE_MM` (the shared takes: 274 mm at most).
:func:`check_bones` raises :class:`InputError` naming the bone. A corrupt OFFSET or marker
(a forearm of 1e6) is refused here rather than bent into an absurd skeleton.

T-pose: a frame is a T-pose when both arms are straight out to the side: the upper arm
(shoulder → elbow) and the forearm (elbow → wrist) make less than 20° with the horizontal plane,
the two arms point in opposite directions (cosine < −0.8) and the wrists are farther apart than
the shoulders plus both arms' lengths times 0.8. :func:`tpose_frames` tests frame 0, where
converters prepend one.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, UnitError
from ..rig import Rig
from ..sides import side_stem
from .points import SourcePoints
from ..take import POSITION_LIMIT_MM, Take
from ..units import FEMUR_RANGE_MM, mm_per_unit, suggest_unit

_FEMURS = (("left_pelvis", "left_knee"), ("right_pelvis", "right_knee"))

#: Plausible median lengths (mm) of the long bones, keyed by the child joint without its side.
BONE_RANGES_MM: dict[str, tuple[float, float]] = {
    "knee": FEMUR_RANGE_MM,  # femur: pelvis -> knee
    "ankle": (250.0, 600.0),  # tibia: knee -> ankle
    "elbow": (150.0, 450.0),  # upper arm: shoulder -> elbow
    "wrist": (120.0, 400.0),  # forearm: elbow -> wrist
}
#: Longest plausible median of any other bone (mm).
MAX_BONE_MM = 600.0


def femur_median_mm(take: Take) -> float | None:
    """Median femur length (mm) over both legs and all frames, ``None`` without those joints."""
    lengths = []
    for p, c in _FEMURS:
        if p in take.joints and c in take.joints:
            lengths.append(np.linalg.norm(take.joint(c) - take.joint(p), axis=1))
    if not lengths:
        return None
    values = np.concatenate(lengths)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else None


def check_unit(take: Take, unit: str) -> None:
    """Raise :class:`UnitError` when the femur is implausible under ``unit`` (module docstring)."""
    femur = femur_median_mm(take)
    if femur is None:
        return
    lo, hi = FEMUR_RANGE_MM
    if lo <= femur <= hi:
        return
    hint = suggest_unit(femur, mm_per_unit(unit))
    value = femur / mm_per_unit(unit)
    advice = f"; the file is probably in {hint} (pass unit={hint})" if hint else "; no known unit makes it plausible"
    raise UnitError(take.source, "unit",
                    f"femur (pelvis->knee) median is {value:.4g} {unit}"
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

    for child, b in bone_lengths(take, rig).items():
        if not b.valid_frames or not np.isfinite(b.median_mm):
            continue
        key = side_stem(child)
        lo, hi = BONE_RANGES_MM.get(key, (0.0, MAX_BONE_MM))
        if not lo <= b.median_mm <= hi:
            raise InputError(take.source, f"bone {b.parent}->{child}",
                             f"median length {b.median_mm:.4g} mm over {b.valid_frames} frames is outside the "
                             f"plausible {lo:.0f}-{hi:.0f} mm (a corrupt offset or marker?)")


def _horizontal_deg(v: np.ndarray, up: np.ndarray) -> float:
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0:
        return 90.0
    return float(np.degrees(np.arcsin(min(1.0, abs(v @ up) / n))))


def is_tpose(take: Take, row: int) -> bool:
    """Whether row ``row`` of ``take`` (rig joint names, any up axis) is a T-pose."""
    need = [f"{s}_{j}" for s in ("left", "right") for j in ("shoulder", "elbow", "wrist")]
    if not all(j in take.joints for j in need) or take.n_frames <= row:
        return False
    up = np.eye(3)["xyz".index(take.up_axis)]
    p = {j: take.positions[row, take.index(j)] for j in need}
    arms = {}
    for s in ("left", "right"):
        upper = p[f"{s}_elbow"] - p[f"{s}_shoulder"]
        fore = p[f"{s}_wrist"] - p[f"{s}_elbow"]
        if max(_horizontal_deg(upper, up), _horizontal_deg(fore, up)) > 20.0:
            return False
        arms[s] = (upper + fore, np.linalg.norm(upper) + np.linalg.norm(fore))
    a, b = arms["left"][0], arms["right"][0]
    cos = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    span = np.linalg.norm(p["left_wrist"] - p["right_wrist"])
    shoulders = np.linalg.norm(p["left_shoulder"] - p["right_shoulder"])
    return bool(cos < -0.8 and span > shoulders + 0.8 * (arms["left"][1] + arms["right"][1]))


def tpose_frames(take: Take) -> list[int]:
    """Frame numbers (source numbering) of a leading T-pose: ``[first_frame]`` or ``[]``."""
    return [take.first_frame] if is_tpose(take, 0) else []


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
