"""Error figures against a hidden ground truth, in millimetres.

For predicted positions ``X̂`` and truth ``X`` (both ``(F, J, 3)``), over the frames where both are
finite:

* per-joint error ``e_j = mean_n ‖X̂_j(n) − X_j(n)‖``;
* occluded MPJPE ``= mean over (n, j ∈ J∖J') of ‖X̂_j(n) − X_j(n)‖`` (one mean over all valid
  samples of the hidden joints);
* jitter ``= mean_{n, j} ‖X̂_j(n+1) − 2 X̂_j(n) + X̂_j(n−1)‖`` (mm per frame², the mean joint
  acceleration), the figure that compares per-frame and trajectory modes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Figures:
    """Accuracy of one method on one set of frames."""

    occluded_mpjpe_mm: float
    per_joint_mm: dict[str, float]
    visible_max_mm: float
    within_d_fraction: float
    frames: int
    infeasible_frames: int = 0
    flagged_frames: int = 0
    jitter_mm: float = float("nan")
    seconds_per_frame_median: float = float("nan")

    def to_dict(self) -> dict:
        """JSON-ready dict (NaN as ``None``)."""
        d = asdict(self)
        return _clean(d)


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def joint_errors(pred: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """``(F, J)`` Euclidean errors, NaN where either side is missing."""
    return np.linalg.norm(np.asarray(pred, float) - np.asarray(truth, float), axis=2)


def jitter_mm(pred: np.ndarray) -> float:
    """Mean joint acceleration ``‖X(n+1) − 2X(n) + X(n−1)‖`` over all joints and frames (mm/frame²)."""
    pred = np.asarray(pred, float)
    if pred.shape[0] < 3:
        return float("nan")
    acc = np.linalg.norm(pred[2:] - 2 * pred[1:-1] + pred[:-2], axis=2)
    return float(np.nanmean(acc))


def figures(pred: np.ndarray, truth: np.ndarray, joints: tuple[str, ...], hidden: tuple[str, ...],
            visible: tuple[str, ...], d_mm: float, visible_error_mm: np.ndarray | None = None,
            infeasible_frames: int = 0, flagged_frames: int = 0,
            seconds_per_frame_median: float = float("nan")) -> Figures:
    """Accuracy figures of ``pred`` against ``truth``.

    ``visible_error_mm`` (``(F, |J'|)``) is the distance to the *targets*; when omitted it is
    measured against ``truth`` on the visible joints.
    """
    err = joint_errors(pred, truth)
    hid = [joints.index(j) for j in hidden]
    vis = [joints.index(j) for j in visible]
    per_joint = {j: float(np.nanmean(err[:, joints.index(j)])) if np.isfinite(err[:, joints.index(j)]).any()
                 else float("nan") for j in hidden}
    occ = float(np.nanmean(err[:, hid])) if np.isfinite(err[:, hid]).any() else float("nan")
    ve = err[:, vis] if visible_error_mm is None else np.asarray(visible_error_mm, float)
    present = np.isfinite(ve)
    vmax = float(np.nanmax(ve)) if present.any() else float("nan")
    rows = present.any(axis=1)
    ok = np.where(present, ve <= d_mm + 1e-3, True).all(axis=1) & rows
    within = float(ok.sum() / rows.sum()) if rows.any() else float("nan")
    return Figures(occluded_mpjpe_mm=occ, per_joint_mm=per_joint, visible_max_mm=vmax,
                   within_d_fraction=within, frames=int(pred.shape[0]), infeasible_frames=int(infeasible_frames),
                   flagged_frames=int(flagged_frames), jitter_mm=jitter_mm(pred),
                   seconds_per_frame_median=float(seconds_per_frame_median))
