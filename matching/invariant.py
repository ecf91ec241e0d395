"""Heading-invariant first pass: a time map that does not care where the actor faces or stands.

Before the takes are aligned (:mod:`matching.alignment`), eq. 1's position distance is
meaningless for a turned or shifted take. This pass compares what a turn about the vertical axis
and a shift on the floor leave unchanged, per frame and over the visible joints:

* the height of every joint (its coordinate along the vertical axis), ``J`` values;
* the distance between every pair of joints, ``J (J - 1) / 2`` values;
* the speed of every joint (eq. 5, mm/frame at the matching rate), ``J`` values;

and takes the frame-to-frame cost
``c(n_m, n_c) = w_d (Σ_j |h_j - h'_j| + Σ_{j<k} |d_jk - d'_jk|) + w_v Σ_j |s_j - s'_j|``
with the paper's ``w_d`` and ``w_v`` (the same balance as eq. 10). Missing samples are
interpolated linearly in time for this pass only (its map only seeds the rigid fit).

The map is a DTW over the full cost matrix at a quarter of the matching rate (``STEP``; every
suit frame is on the path, the kimono's start and end are free; steps (1,0), (0,1), (1,1), the
two non-diagonal ones costing ``J · first_pass_w_c1`` extra: the first pass's continuity weight,
so that a neutral pose close to every frame cannot hold the whole path),
computed row by row: with ``b_j = c_ij + min(A_{i-1,j}, A_{i-1,j-1})`` and ``C`` the running
sum of row ``i``, ``A_ij = C_j + min_{j' ≤ j}(b_j' - C_j')``. ``τ₀(n_m)`` is the mean kimono
frame the path pairs with suit frame ``n_m``, brought back to the matching rate.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

#: Decimation of this pass (frames of the matching rate per pass frame): 15 fps at 59.94 fps,
#: enough to localise a movement for the rigid fit, and 16 times fewer DTW cells.
STEP = 4


def filled(x: np.ndarray) -> np.ndarray:
    """Missing samples of ``(N, J, 3)`` interpolated linearly in time per joint (edges held)."""
    out = np.array(x, dtype=float)
    n = np.arange(out.shape[0])
    for j in range(out.shape[1]):
        ok = ~np.isnan(out[:, j, 0])
        if ok.any() and not ok.all():
            for d in range(3):
                out[:, j, d] = np.interp(n, n[ok], out[ok, j, d])
    return out


def features(positions: np.ndarray, speed: np.ndarray, up: int, w_d: float, w_v: float) -> np.ndarray:
    """``(N, F)`` weighted heading-invariant features (see the module docstring)."""
    x = filled(positions)
    J = x.shape[1]
    h = x[:, :, up]
    iu, ju = np.triu_indices(J, 1)
    d = np.linalg.norm(x[:, iu] - x[:, ju], axis=2)
    s = np.array(speed, dtype=float)
    n = np.arange(s.shape[0])
    for j in range(J):
        ok = np.isfinite(s[:, j])
        s[:, j] = np.interp(n, n[ok], s[ok, j]) if ok.any() else 0.0
    return np.column_stack([w_d * h, w_d * d, w_v * s])


def dtw_rows(cost: np.ndarray, step_cost: float = 0.0, fixed_ends: bool = False) -> np.ndarray:
    """Mean column of the minimum-cost monotone path through ``cost`` (R, C) for every row.

    Steps (1, 1), (1, 0) and (0, 1); each (1, 0) or (0, 1) step adds ``step_cost`` (a path that
    holds one column for many rows pays for it; without it, a column close to every row, such
    as a neutral pose, can take the whole path). Every row is on the path; the path starts in
    any column of row 0 and ends in any column of the last row, or at the corners
    (``fixed_ends``).
    """
    R, C = cost.shape
    lam = float(step_cost)
    move = np.zeros((R, C), np.int8)  # 0 diagonal, 1 vertical (same column), 2 horizontal (same row)
    if fixed_ends:
        acc = np.cumsum(cost[0] + lam) - lam
        move[0, 1:] = 2
    else:
        acc = np.array(cost[0], dtype=float)
    move[0, 0] = 1
    prev_diag = np.empty(C)
    for i in range(1, R):
        prev_diag[0] = np.inf
        prev_diag[1:] = acc[:-1]
        vert = acc + lam <= prev_diag
        b = cost[i] + np.where(vert, acc + lam, prev_diag)
        csum = np.cumsum(cost[i] + lam)
        row = np.minimum.accumulate(b - csum) + csum
        move[i] = np.where(row < b - 1e-9 * np.abs(b), 2, np.where(vert, 1, 0))
        acc = row
    i, j = R - 1, (C - 1 if fixed_ends else int(np.argmin(acc)))
    total = np.zeros(R)
    count = np.zeros(R)
    while True:
        total[i] += j
        count[i] += 1
        m = move[i, j]
        if m == 2 and j > 0:
            j -= 1
        elif i == 0:
            break
        elif m == 0:
            i, j = i - 1, j - 1
        else:
            i -= 1
    return total / count


def invariant_map(suit: np.ndarray, kimono: np.ndarray, suit_speed: np.ndarray, kimono_speed: np.ndarray, *,
                  up: int, w_d: float, w_v: float, step_cost: float = 0.0) -> np.ndarray:
    """``τ₀``: ``(Nm,)`` fractional kimono index of every suit frame at the matching rate."""
    fs = features(suit, suit_speed, up, w_d, w_v)[::STEP]
    fk = features(kimono, kimono_speed, up, w_d, w_v)[::STEP]
    cost = cdist(fs, fk, metric="cityblock")
    coarse = dtw_rows(cost, step_cost=step_cost) * STEP
    n = np.arange(suit.shape[0], dtype=float)
    return np.interp(n, np.arange(fs.shape[0]) * STEP, coarse)
