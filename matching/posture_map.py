"""Posture time map: which suit moment puts the visible joints where the kimono's are, seen from the reference joint.

The IK takes from the matching the suit pose at the matched time, turned by the matching's yaw and
translated so that its reference joint (the head) lands on the kimono's (paper §7.1,
:mod:`wasou_ik.ik.reference`). The map that makes that placement fit best is the one to judge the
MRF's map by. This module estimates it from the visible joints alone:

* the **posture distance** of kimono frame ``c`` and suit frame ``n`` (both after the rigid
  alignment, :mod:`matching.alignment`, so in one heading) is the mean joint distance after the
  translation that puts the two reference joints together,

      d(c, n) = (1/J) Σ_j ‖(k_j(c) − k_ref(c)) − (s_j(n) − s_ref(n))‖;

  without a reference joint, the frame's mean over its joints stands in for it;
* the **posture map** is the slope-constrained DTW (:func:`matching.invariant.dtw_slope`,
  Itakura's local constraint: one suit frame per kimono frame, a pace of 1/2 to 2 suit frames
  per kimono frame, free start and end in the suit) through that table, on every :data:`STEP`-th
  frame of both takes (15 fps at 59.94 fps) and interpolated back: the map that follows time
  whose placed suit poses fit the visible joints best. The same DTW without a slope bound (until
  session 6) held one suit moment for the whole dance take and for walk frames 0-500: a
  near-neutral pose fits the visible joints of a different-looking performance better on average
  than following it (the mean-pose effect; :mod:`wasou_ik.evaluation.match_oracle`), so the
  disagree flag compared the MRF's map with a parked estimate. When no such map exists (the
  kimono take more than twice as long as the suit take) the unconstrained DTW stands in, and the
  correspondence says so (:attr:`matching.Correspondence.notes`: the match summary, the run's
  warnings in ``summary.json``, ``evaluate --json`` and the report).

Unlike :mod:`matching.shape_map` there is no per-frame turn: the IK's reference pose has none
either, and a frame pair that fits only after a turn of its own is not one the IK can use as it is.
Figures against the whole-body oracle (itself slope-constrained) on the five shared pairs:
``scripts/bench_matching.py --case pairs`` and the README. Missing samples are interpolated linearly in time
for this estimate only.
"""

from __future__ import annotations

import warnings

import numpy as np

from .invariant import STEP, dtw_rows, dtw_slope, filled

def relative(x: np.ndarray, reference: int | None) -> np.ndarray:
    """``(N, J, 3)`` joints minus the frame's reference joint (``None``: minus the frame's mean joint)."""
    x = np.asarray(x, float)
    ref = x.mean(axis=1, keepdims=True) if reference is None else x[:, reference:reference + 1]
    return x - ref


def mean_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(Na, Nb)`` mean joint distance (mm) between the frames of ``a`` ``(Na, J, 3)`` and ``b`` ``(Nb, J, 3)``.

    Per joint ``‖a_j − b_j‖² = ‖a_j‖² + ‖b_j‖² − 2 a_j · b_j``, a matrix product (``a`` and ``b``
    are first centred on their common mean, which keeps the cancellation small).
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    c = np.concatenate([a.reshape(-1, 3), b.reshape(-1, 3)]).mean(axis=0)
    a = a - c
    b = b - c
    out = np.zeros((a.shape[0], b.shape[0]))
    for j in range(a.shape[1]):
        aj, bj = a[:, j], b[:, j]
        sq = (aj ** 2).sum(axis=1)[:, None] + (bj ** 2).sum(axis=1)[None, :] - 2.0 * (aj @ bj.T)
        out += np.sqrt(np.maximum(sq, 0.0))
    return out / a.shape[1]


def posture_distance(kimono: np.ndarray, suit: np.ndarray, reference: int | None) -> np.ndarray:
    """``(Nc, Ns)`` posture distance (mm, see the module) of kimono and suit frames in one heading."""
    return mean_distance(relative(kimono, reference), relative(suit, reference))


def posture_map_noted(kimono: np.ndarray, suit: np.ndarray, reference: int | None,
                      step: int = STEP) -> tuple[np.ndarray, str]:
    """:func:`posture_map` and a note: ``""``, or why the unconstrained DTW stood in (the kimono
    take more than twice as long as the suit take: the map may then hold one suit moment)."""
    k = filled(kimono)
    s = filled(suit)
    nc = k.shape[0]
    rows = np.arange(0, nc, step)
    cols = np.arange(0, s.shape[0], step)
    table = posture_distance(k[rows], s[cols], reference)
    note = ""
    try:
        path = dtw_slope(table)
    except ValueError as exc:
        note = (f"posture map: {exc}; the unconstrained DTW stands in (it may hold one suit moment), so the "
                "disagree flag is weaker")
        path = dtw_rows(table)
    return np.interp(np.arange(nc, dtype=float), rows.astype(float), path * step), note


def posture_map(kimono: np.ndarray, suit: np.ndarray, reference: int | None, step: int = STEP) -> np.ndarray:
    """``(Nc,)`` fractional suit row of every kimono row by the posture DTW (see the module); one rate, one heading
    (a :class:`UserWarning` when the unconstrained DTW stands in, :func:`posture_map_noted`)."""
    path, note = posture_map_noted(kimono, suit, reference, step)
    if note:
        warnings.warn(note, stacklevel=2)
    return path
