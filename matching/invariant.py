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


#: Local slope bounds of :func:`dtw_slope` (Itakura 1975): suit frames per second-take frame.
SLOPE_MIN, SLOPE_MAX = 0.5, 2.0


def dtw_slope(cost: np.ndarray) -> np.ndarray:
    """Column of every row on the minimum-cost path through ``cost`` (R, C) whose slope lies in [1/2, 2].

    Itakura's local constraint (F. Itakura, "Minimum prediction residual principle applied to
    speech recognition", IEEE Trans. ASSP 23, 1975; Rabiner & Juang 1993, §4.7): the path gives
    every row ``i`` exactly one column ``τ(i)``, with steps ``τ(i) − τ(i − 1) ∈ {0, 1, 2}`` and no two
    0-steps in a row. So no column is held for more than two rows and none is skipped by more
    than one: over any stretch the path advances by between 1/2 and 2 columns per row
    (:data:`SLOPE_MIN`, :data:`SLOPE_MAX`), and a column close to every row (a neutral pose) cannot
    take the path, which a DTW with (1, 0) steps allows (:func:`dtw_rows`). The cost of a path is
    ``Σ_i cost(i, τ(i))``, one cell per row (every row weighs the same); the start column and the
    end column are free (the rows are a part of the columns' take, or all of it).

    Dynamic programme over two states per cell: ``A⁺(i, j)``, the best path reaching ``(i, j)`` by
    an advance (or starting there), and ``A⁰(i, j)``, by a 0-step (only after an advance):

        A⁺(i, j) = c(i, j) + min(A⁺, A⁰)(i − 1, j − 1 or j − 2),    A⁰(i, j) = c(i, j) + A⁺(i − 1, j),

    ``A⁺(0, j) = c(0, j)``, ``A⁰(0, j) = ∞``; the end is ``argmin_j min(A⁺, A⁰)(R − 1, j)``. Every
    row is one vectorised update, ``O(R C)`` time and ``R C`` bytes of back pointers.

    Raises ``ValueError`` when no such path exists (``C < ⌊(R − 1) / 2⌋ + 1``: the rows' take is more
    than twice as long as the columns' and cannot be covered at slope ≥ 1/2).
    """
    cost = np.asarray(cost, float)
    R, C = cost.shape
    need = (R - 1) // 2 + 1
    if C < need:
        raise ValueError(f"no path of slope >= {SLOPE_MIN}: {R} rows need at least {need} columns, got {C}")
    inf = np.inf
    adv = np.array(cost[0], dtype=float)
    hold = np.full(C, inf)
    # back pointer of A⁺: 0 start, 1 from j-1, 2 from j-2 (+4 when that predecessor was a hold)
    back = np.zeros((R, C), np.int8)
    for i in range(1, R):
        best = np.minimum(adv, hold)
        from_hold = hold < adv
        p1 = np.full(C, inf)
        p1[1:] = best[:-1]
        p2 = np.full(C, inf)
        p2[2:] = best[:-2]
        use2 = p2 < p1
        prev = np.where(use2, p2, p1)
        fh = np.zeros(C, bool)
        fh[1:] = from_hold[:-1]
        fh2 = np.zeros(C, bool)
        fh2[2:] = from_hold[:-2]
        back[i] = np.where(use2, 2 + 4 * fh2, 1 + 4 * fh)
        hold = cost[i] + adv
        adv = cost[i] + prev
    last = np.minimum(adv, hold)
    j = int(np.argmin(last))
    if not np.isfinite(last[j]):
        raise ValueError("no path of slope in [1/2, 2] through the table")
    state_hold = bool(hold[j] < adv[j])
    out = np.zeros(R, np.int64)
    for i in range(R - 1, -1, -1):
        out[i] = j
        if i == 0:
            break
        if state_hold:  # came from A⁺ at (i - 1, j)
            state_hold = False
            continue
        b = int(back[i, j])
        j -= b & 3
        state_hold = bool(b & 4)
    return out.astype(float)


def invariant_map(suit: np.ndarray, kimono: np.ndarray, suit_speed: np.ndarray, kimono_speed: np.ndarray, *,
                  up: int, w_d: float, w_v: float, step_cost: float = 0.0) -> np.ndarray:
    """``τ₀``: ``(Nm,)`` fractional kimono index of every suit frame at the matching rate."""
    fs = features(suit, suit_speed, up, w_d, w_v)[::STEP]
    fk = features(kimono, kimono_speed, up, w_d, w_v)[::STEP]
    cost = cdist(fs, fk, metric="cityblock")
    coarse = dtw_rows(cost, step_cost=step_cost) * STEP
    n = np.arange(suit.shape[0], dtype=float)
    return np.interp(n, np.arange(fs.shape[0]) * STEP, coarse)
