"""Baselines measured in the same run as the IK (so every claim is a ratio side by side).

* **copy** (paper §7.1 alone): the suit pose at the matched suit time, translated so that the
  reference joints coincide: the copy poses of :func:`wasou_ik.steps.prepare_ik`.
* **pose model** (issue 10): the suit-take pose model of :mod:`wasou_ik.ik.prior_term` alone,
  its predicted hidden joints next to the measured visible ones (``evaluate --json``: ``prior``);
* **COBYLA** (the paper's solver, §7.2): the ``"cobyla"`` solver of :mod:`wasou_ik.ik.solver`
  from the paper's start (the head-aligned copy pose), on a sample of frames (seconds per frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..ik.result import Reconstruction
from ..jsonable import jsonable
from ..steps import IKInput
from .metrics import Figures, figures

if TYPE_CHECKING:
    from ..ik.per_frame import IpoptSettings
    from ..ik.posture import PostureWeights


def sample_indices(n_frames: int, n: int) -> np.ndarray:
    """``n`` evenly spaced rows of ``n_frames`` (all of them when ``n ≥ n_frames``)."""
    if n <= 0 or n_frames == 0:
        return np.zeros(0, dtype=np.int64)
    if n >= n_frames:
        return np.arange(n_frames)
    return np.unique(np.linspace(0, n_frames - 1, n).round().astype(np.int64))


def copy_figures(ik: IKInput, truth_mm: np.ndarray, d_mm: float) -> Figures:
    """The copy baseline's figures against the truth (visible error against the kimono targets)."""
    rig = ik.rig
    vis = [rig.index(j) for j in rig.visible]
    err = np.linalg.norm(ik.copy.positions_mm[:, vis] - ik.targets_mm, axis=2)
    return figures(ik.copy.positions_mm, truth_mm, rig.joints, rig.hidden, rig.visible, d_mm, err)


def pose_model_figures(ik: IKInput, truth_mm: np.ndarray, d_mm: float) -> Figures | None:
    """The pose model alone (no matching, no IK): its hidden joints, the measured visible ones.

    ``None`` when the IK input has no pose model (``prepare_ik(pose_model=False)``)."""
    if ik.prior is None:
        return None
    rig = ik.rig
    pos = np.full((len(ik.targets_mm), len(rig.joints), 3), np.nan)
    pos[:, [rig.index(j) for j in rig.visible]] = ik.targets_mm
    pos[:, [rig.index(j) for j in rig.hidden]] = ik.prior.mean_mm
    err = np.where(np.isfinite(ik.targets_mm).all(axis=2), 0.0, np.nan)
    return figures(pos, truth_mm, rig.joints, rig.hidden, rig.visible, d_mm, err)


@dataclass(frozen=True)
class CobylaComparison:
    """The paper's COBYLA and IPOPT on the same sampled kimono frames (``evaluate --json``
    ``cobyla_vs_ipopt``)."""

    frames: tuple[int, ...]
    cobyla: Figures
    ipopt: Figures

    def as_dict(self) -> dict[str, float | list[int]]:
        """The side-by-side record, JSON-ready."""
        c, i = self.cobyla, self.ipopt
        return jsonable({"frames": list(self.frames),
                         "cobyla_s_per_frame_median": c.seconds_per_frame_median,
                         "ipopt_s_per_frame_median": i.seconds_per_frame_median,
                         "cobyla_within_d_fraction": c.within_d_fraction, "ipopt_within_d_fraction": i.within_d_fraction,
                         "cobyla_occluded_mpjpe_mm": c.occluded_mpjpe_mm, "ipopt_occluded_mpjpe_mm": i.occluded_mpjpe_mm,
                         "cobyla_visible_max_mm": c.visible_max_mm, "ipopt_visible_max_mm": i.visible_max_mm})


def cobyla_comparison(ik: IKInput, rec: Reconstruction, truth_mm: np.ndarray, n: int,
                      weights: PostureWeights | None = None,
                      settings: IpoptSettings | None = None) -> tuple[Figures, CobylaComparison]:
    """COBYLA from the copy pose on ``n`` evenly spaced frames, and the IPOPT result ``rec`` on the
    same frames: COBYLA's figures and the side-by-side record of ``evaluate --json``."""
    from ..ik.solver import IKProblem, make_solver

    rig = ik.rig
    d = rec.d_mm
    from ..steps import posture_weights

    idx = sample_indices(rec.n_frames, n)
    solver = make_solver("cobyla", ik.fk, ik.layout, tuple(rig.joints), tuple(rig.visible),
                         weights if weights is not None else posture_weights(rig), settings=settings)
    problem = IKProblem(ik.copy.q, ik.copy.positions_mm, ik.targets_mm, ik.frames, ik.fps, d, filled=ik.filled,
                        filled_sigma_mm=ik.filled_sigma_mm).subset(idx)
    cr = solver.reconstruct(problem)
    fig = figures(cr.positions, truth_mm[idx], rig.joints, rig.hidden, rig.visible, d, cr.visible_error_mm,
                  ik_flagged_frames=int(cr.ik_flagged.sum()),
                  seconds_per_frame_median=float(np.median(cr.seconds)) if len(idx) else float("nan"))
    ipopt_same = figures(rec.positions[idx], truth_mm[idx], rig.joints, rig.hidden, rig.visible, d,
                         rec.visible_error_mm[idx], seconds_per_frame_median=float(np.median(rec.seconds[idx])))
    return fig, CobylaComparison(tuple(int(f) for f in rec.frames[idx]), fig, ipopt_same)
