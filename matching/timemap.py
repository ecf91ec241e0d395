"""First-pass time map ``τ(n_m)``: the estimated kimono time of every suit frame.

The paper's eq. 1 and eq. 11 use raw frame numbers and so pull towards equal speed. The default
preset first solves the shared-warp chain (:mod:`matching.dp`) with ``w_f = 0`` (no pull towards
``n_c = n_m``), a mild continuity weight and a strong crossing penalty (a monotone, DTW-like
warp), then smooths the labels with a centred moving average of ``smooth_frames`` frames and
forces them non-decreasing (running maximum). The result replaces ``n_m`` in eq. 1 and gives the
expected label step ``σ_n = τ(n+1) - τ(n)`` of eq. 11.
"""

from __future__ import annotations

import numpy as np


def smooth_monotone(labels: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average (edges padded by reflection of the slope) made non-decreasing."""
    y = np.asarray(labels, dtype=float)
    n = y.size
    if width <= 1 or n < 3:
        return np.maximum.accumulate(y)
    h = min(width // 2, n - 1)
    # odd extension keeps the local slope at the ends (no flattening of the map)
    left = 2 * y[0] - y[1:h + 1][::-1]
    right = 2 * y[-1] - y[-h - 1:-1][::-1]
    ext = np.concatenate([left, y, right])
    kernel = np.ones(2 * h + 1) / (2 * h + 1)
    sm = np.convolve(ext, kernel, mode="valid")
    return np.maximum.accumulate(sm)


def first_pass(suit: np.ndarray, kimono: np.ndarray, feats: "Features", params: "MatchParams",  # noqa: F821
               pins: dict[tuple[int, int], int] | None = None) -> np.ndarray:
    """``τ``: ``(Nm,)`` fractional kimono index of every suit frame (see module docstring)."""
    from .dp import solve_chain
    from .problem import chain_problem, node_costs

    nm = suit.shape[0]
    t = np.arange(nm, dtype=float)
    w = dict(w_d=params.w_d, w_f=0.0, w_v=params.w_v, w_chi=params.w_chi)
    frames, costs = node_costs(suit, kimono, feats, t, k=int(params.first_pass_k), max_distance=params.max_distance, pins=pins, **w)
    labels, unary = chain_problem(suit, kimono, feats, t, frames, costs, pins=pins, **w)
    J = suit.shape[1]
    res = solve_chain(labels, unary, a1=J * params.first_pass_w_c1, a2=J * params.first_pass_w_c2,
                      sigma=np.ones(max(nm - 1, 0)))
    return smooth_monotone(res.labels, int(params.smooth_frames))
