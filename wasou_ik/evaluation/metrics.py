"""Error figures against a hidden ground truth, in millimetres: the only home of MPJPE.

For predicted positions ``X̂`` and truth ``X`` (both ``(F, J, 3)``), over the frames where both are
finite:

* per-joint error ``e_j = mean_n ‖X̂_j(n) − X_j(n)‖``;
* occluded MPJPE ``= mean over (n, j ∈ J∖J') of ‖X̂_j(n) − X_j(n)‖``: one mean over all valid
  samples of the hidden joints (:func:`occluded_mpjpe`; not the mean of the per-joint means,
  which weighs a joint seen in few frames as much as one seen in all). Every figure of the
  README, ``wasou-ik evaluate`` and ``summary.json`` uses this definition;
* within d: :func:`wasou_ik.ik.result.within_d` (the IK's own bound check, tolerance
  ``BOUND_TOL_MM``), as the fraction of frames with a visible joint present;
* jitter ``= mean_{n, j} ‖X̂_j(n+1) − 2 X̂_j(n) + X̂_j(n−1)‖`` (mm per frame², the mean joint
  acceleration), the figure that compares per-frame and trajectory modes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from ..ik.result import within_d
from ..jsonable import jsonable


@dataclass(frozen=True)
class Figures:
    """Accuracy of one method on one set of frames."""

    occluded_mpjpe_mm: float
    per_joint_mm: dict[str, float]
    visible_max_mm: float
    within_d_fraction: float
    frames: int
    infeasible_frames: int = 0
    ik_flagged_frames: int = 0
    match_doubtful_frames: int = 0
    jitter_mm: float = float("nan")
    seconds_per_frame_median: float = float("nan")

    def to_dict(self) -> dict:
        """JSON-ready dict (NaN as ``None``)."""
        return jsonable(asdict(self))


def joint_errors(pred: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """``(F, J)`` Euclidean errors, NaN where either side is missing."""
    return np.linalg.norm(np.asarray(pred, float) - np.asarray(truth, float), axis=2)


def occluded_mpjpe(pred: np.ndarray, truth: np.ndarray, joints: Sequence[str], hidden: Sequence[str]) -> float:
    """Occluded MPJPE (mm): the mean of ``‖X̂_j(n) − X_j(n)‖`` over every frame ``n`` and hidden
    joint ``j`` where both are present (NaN when none is)."""
    err = joint_errors(pred, truth)[:, [list(joints).index(j) for j in hidden]]
    return float(np.nanmean(err)) if np.isfinite(err).any() else float("nan")


def per_joint_mm(pred: np.ndarray, truth: np.ndarray, joints: Sequence[str], names: Sequence[str]) -> dict[str, float]:
    """Mean error (mm) of each joint in ``names`` over the frames where both are present."""
    err = joint_errors(pred, truth)
    out = {}
    for j in names:
        e = err[:, list(joints).index(j)]
        out[j] = float(np.nanmean(e)) if np.isfinite(e).any() else float("nan")
    return out


def within_d_fraction(visible_error_mm: np.ndarray, d_mm: float) -> float:
    """Fraction of the frames with a visible joint present that have every one within ``d``."""
    ve = np.asarray(visible_error_mm, float)
    rows = np.isfinite(ve).any(axis=1)
    return float(within_d(ve, d_mm).sum() / rows.sum()) if rows.any() else float("nan")


def jitter_mm(pred: np.ndarray) -> float:
    """Mean joint acceleration ``‖X(n+1) − 2X(n) + X(n−1)‖`` over all joints and frames (mm/frame²)."""
    pred = np.asarray(pred, float)
    if pred.shape[0] < 3:
        return float("nan")
    acc = np.linalg.norm(pred[2:] - 2 * pred[1:-1] + pred[:-2], axis=2)
    return float(np.nanmean(acc))


def figures(pred: np.ndarray, truth: np.ndarray, joints: tuple[str, ...], hidden: tuple[str, ...],
            visible: tuple[str, ...], d_mm: float, visible_error_mm: np.ndarray | None = None,
            infeasible_frames: int = 0, ik_flagged_frames: int = 0, match_doubtful_frames: int = 0,
            seconds_per_frame_median: float = float("nan")) -> Figures:
    """Accuracy figures of ``pred`` against ``truth``.

    ``visible_error_mm`` (``(F, |J'|)``) is the distance to the *targets*; when omitted it is
    measured against ``truth`` on the visible joints.
    """
    joints = tuple(joints)
    vis = [joints.index(j) for j in visible]
    ve = joint_errors(pred, truth)[:, vis] if visible_error_mm is None else np.asarray(visible_error_mm, float)
    vmax = float(np.nanmax(ve)) if np.isfinite(ve).any() else float("nan")
    return Figures(occluded_mpjpe_mm=occluded_mpjpe(pred, truth, joints, hidden),
                   per_joint_mm=per_joint_mm(pred, truth, joints, hidden), visible_max_mm=vmax,
                   within_d_fraction=within_d_fraction(ve, d_mm), frames=int(pred.shape[0]), infeasible_frames=int(infeasible_frames),
                   ik_flagged_frames=int(ik_flagged_frames),
                   match_doubtful_frames=int(match_doubtful_frames), jitter_mm=jitter_mm(pred),
                   seconds_per_frame_median=float(seconds_per_frame_median))
