"""Candidate labels of every node: the ``k`` nearest kimono samples of the same joint (eq. 1).

Eq. 1 is a weighted L1 distance on 4-D points ``(m_1, m_2, m_3, n)``::

    d_m(n_m, n_c) = w_d Σ_k |m_k - c_k| + w_f |t(n_m) - n_c|

With every coordinate scaled (positions by ``w_d``, the frame coordinate by ``w_f``) it is the
plain L1 (Minkowski ``p = 1``) distance, so :class:`scipy.spatial.cKDTree` with ``p=1`` finds the
``k`` nearest exactly. ``t(n_m)`` is ``n_m`` itself in the paper and the first-pass time map
``τ(n_m)`` in the default preset. Only measured kimono samples are indexed, so candidates never
point at missing samples. A suit node whose own sample is missing gets the ``k`` measured kimono
frames nearest in time to ``t(n_m)`` (its data cost is zero; see :mod:`matching.costs`).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def nearest_candidates(suit: np.ndarray, kimono: np.ndarray, suit_time: np.ndarray, *, w_d: float, w_f: float,
                       k: int, max_distance: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Candidates of one joint.

    Parameters
    ----------
    suit, kimono:
        ``(Nm, 3)`` and ``(Nc, 3)`` mm, NaN = missing; the kimono joint has at least one sample.
    suit_time:
        ``(Nm,)`` the time coordinate ``t(n_m)`` of each suit node, in kimono frame indices.
    k:
        Candidates per node (clipped to the number of measured kimono samples).

    Returns
    -------
    frames, dist:
        ``(Nm, k')`` int kimono frame indices (sorted by frame within each row) and their eq. 1
        distance; ``-1`` / ``inf`` where a candidate was dropped by ``max_distance`` (never the
        nearest one).
    """
    nm = suit.shape[0]
    valid_c = np.flatnonzero(~np.isnan(kimono[:, 0]))
    kk = int(min(k, valid_c.size))
    pts_c = np.column_stack([kimono[valid_c] * w_d, valid_c.astype(float) * w_f])
    valid_m = ~np.isnan(suit[:, 0])
    frames = np.empty((nm, kk), dtype=np.int64)
    dist = np.empty((nm, kk))
    if valid_m.any():
        tree = cKDTree(pts_c)
        q = np.column_stack([suit[valid_m] * w_d, suit_time[valid_m] * w_f])
        d, idx = tree.query(q, k=kk, p=1)
        d = np.asarray(d, dtype=float).reshape(-1, kk)
        idx = np.asarray(idx).reshape(-1, kk)
        frames[valid_m] = valid_c[idx]
        dist[valid_m] = d
    if (~valid_m).any():
        # nearest measured kimono frames in time to t(n_m)
        t = suit_time[~valid_m]
        pos = np.searchsorted(valid_c, t)
        lo = np.clip(pos[:, None] - kk + np.arange(2 * kk)[None, :], 0, valid_c.size - 1)
        cand = valid_c[lo]
        gap = np.abs(cand - t[:, None])
        # unique per row: positions beyond the array edges repeat; push duplicates to the end
        dup = np.zeros_like(gap, dtype=bool)
        dup[:, 1:] = lo[:, 1:] == lo[:, :-1]
        gap = np.where(dup, np.inf, gap)
        order = np.argsort(gap, axis=1, kind="stable")[:, :kk]
        frames[~valid_m] = np.take_along_axis(cand, order, axis=1)
        dist[~valid_m] = 0.0
    order = np.argsort(frames, axis=1, kind="stable")
    frames = np.take_along_axis(frames, order, axis=1)
    dist = np.take_along_axis(dist, order, axis=1)
    if np.isfinite(max_distance):
        best = dist.min(axis=1, keepdims=True)
        drop = (dist > max_distance) & (dist > best)
        frames = np.where(drop, -1, frames)
        dist = np.where(drop, np.inf, dist)
    return frames, dist
