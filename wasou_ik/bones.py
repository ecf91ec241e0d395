"""Bone lengths measured on a take: the actor's skeleton as the data sees it.

For a bone from parent joint ``p`` to child joint ``c`` the per-frame length is
``ℓ(n) = ‖X_c(n) − X_p(n)‖`` over the frames where both joints are valid. A bone is summarised
by robust statistics: the median (the length the actor model uses) and the spread, the
interquartile range ``Q3 − Q1`` (a rigid skeleton has a spread near zero; a marker-based take a
few millimetres; a take that is not one skeleton much more).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rig import Rig
from .take import Take


@dataclass(frozen=True)
class BoneStats:
    """Length statistics of one bone, in millimetres."""

    parent: str
    child: str
    median_mm: float
    spread_mm: float
    min_mm: float
    max_mm: float
    valid_frames: int


def bone_lengths(take: Take, rig: Rig) -> dict[str, BoneStats]:
    """Statistics of every bone of ``rig`` on ``take``, keyed by the bone's child joint.

    Joints of the rig that the take lacks are skipped; a bone with no frame where both ends
    are valid gets ``NaN`` statistics and ``valid_frames == 0``.
    """
    out: dict[str, BoneStats] = {}
    names = set(take.joints)
    for parent, child in rig.bones:
        if parent not in names or child not in names:
            continue
        seg = take.joint(child) - take.joint(parent)
        lengths = np.linalg.norm(seg, axis=1)
        lengths = lengths[np.isfinite(lengths)]
        if lengths.size == 0:
            out[child] = BoneStats(parent, child, float("nan"), float("nan"), float("nan"), float("nan"), 0)
            continue
        q1, med, q3 = np.percentile(lengths, [25, 50, 75])
        out[child] = BoneStats(parent, child, float(med), float(q3 - q1), float(lengths.min()),
                               float(lengths.max()), int(lengths.size))
    return out
