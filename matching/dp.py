"""Exact matching for one shared time warp: dynamic programming over (suit frame, kimono frame).

When every joint must follow the same timing (``w_o -> ∞`` in eq. 13) all joints of suit frame
``n_m`` take one label ``y_n`` and the MRF collapses to a chain::

    E(y) = Σ_n U_n(y_n) + Σ_n J · [w_c1 |(y_{n+1} - y_n) - σ_n| + w_c2 max(0, y_n - y_{n+1})]

with ``U_n(y) = Σ_j D_j(n, y)`` (eq. 10 for every joint) and the same continuity / crossing terms
as eq. 11-12 (``σ_n = 1``, or the first-pass slope). The chain is minimised exactly by the
forward recursion ``F_{n+1}(y) = U_{n+1}(y) + min_x [F_n(x) + f_n(y - x)]`` (min-convolutions of
:mod:`matching.distance_transform`, ``O(L)`` per frame) and back-tracking.

Labels of frame ``n`` are the union of the joints' candidates (eq. 1 nearest neighbours); for a
joint whose own kimono sample at ``y`` is missing, ``D_j(n, y)`` is interpolated from the joint's
nearest measured frames (:func:`matching.problem.chain_problem`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import distance_transform as dtf


@dataclass
class ChainResult:
    """Optimal labels (kimono indices, one per suit frame) and the chain's minimum energy."""

    labels: np.ndarray
    energy: float


def chain_labels(frames: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Sorted union of the joints' candidate frames per suit frame.

    Returns ``(labels, real)``, both ``(Nm, L)``; rows with fewer labels are padded with copies
    of their last label (``real`` False there).
    """
    big = np.iinfo(np.int64).max
    allf = np.concatenate(list(frames), axis=1)
    allf = np.sort(np.where(allf < 0, big, allf), axis=1)
    dup = np.zeros_like(allf, dtype=bool)
    dup[:, 1:] = allf[:, 1:] == allf[:, :-1]
    allf = np.sort(np.where(dup, big, allf), axis=1)
    real = allf != big
    L = int(real.sum(axis=1).max())
    allf, real = allf[:, :L], real[:, :L]
    last = np.where(real, allf, -1).max(axis=1, keepdims=True)
    return np.where(real, allf, last), real


def solve_chain(labels: np.ndarray, unary: np.ndarray, *, a1: float, a2: float, sigma: np.ndarray) -> ChainResult:
    """Minimise the chain energy exactly.

    ``labels`` ``(Nm, L)`` sorted kimono indices (padding as a repeated last label with unary
    :data:`PAD_COST`), ``unary`` ``(Nm, L)``, pairwise ``a1 |Δ - σ_n| + a2 max(0, -Δ)``.
    """
    nm, L = labels.shape
    xs_all = labels.astype(float)
    F = np.empty((nm, L))
    F[0] = unary[0]
    if nm > 1:
        p = dtf.plan(xs_all[:-1], xs_all[1:], np.full(nm - 1, a1), np.full(nm - 1, a2), np.asarray(sigma, float),
                     np.zeros(nm - 1, bool))
        for n in range(nm - 1):
            m = dtf.apply(p, F[n:n + 1], xs_all[n:n + 1], xs_all[n + 1:n + 2], rows=slice(n, n + 1))[0]
            F[n + 1] = unary[n + 1] + m
    out = np.empty(nm, dtype=np.int64)
    out[-1] = int(np.argmin(F[-1]))
    energy = float(F[-1, out[-1]])
    for n in range(nm - 2, -1, -1):
        d = labels[n + 1, out[n + 1]] - labels[n].astype(float)
        f = a1 * np.abs(d - sigma[n]) + a2 * np.maximum(0.0, -d)
        out[n] = int(np.argmin(F[n] + f))
    return ChainResult(labels[np.arange(nm), out], energy)
