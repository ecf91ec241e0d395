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


@dataclass(frozen=True)
class ChainPlan:
    """The look-ups of :func:`solve_chain` for one chain's labels and pairwise weights (they do not
    depend on the unary costs, so a chain solved again with other unaries reuses them).

    ``chunks`` holds, per run of up to 1024 frames ``a .. b-1 -> a+1 .. b``: ``(a, idx, const, ax0,
    ax1)``, the indices into the ``[prefix-min(F − α_P x), suffix-min(F + α_S x) reversed, F]`` buffer,
    the constants added to them and the two ``α x`` terms."""

    chunks: tuple[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray], ...]


def chain_plan(labels: np.ndarray, *, a1: float, a2: float, sigma: np.ndarray) -> ChainPlan:
    """:class:`ChainPlan` of a chain with ``labels`` ``(Nm, L)`` and pairwise ``a1 |Δ - σ_n| + a2 max(0, -Δ)``
    (about ``Nm · L · (2 + W) · 16`` bytes, ``W`` the window width of :mod:`matching.distance_transform`)."""
    return ChainPlan(tuple(_chunks(labels, a1, a2, sigma)))


def _chunks(labels: np.ndarray, a1: float, a2: float, sigma: np.ndarray):
    """The chunks of :class:`ChainPlan`, one at a time (a chain solved once holds one chunk only)."""
    nm, L = labels.shape
    xs_all = labels.astype(float)
    sigma = np.asarray(sigma, float)
    W = dtf.window_width(sigma)
    chunk = 1024
    for a in range(0, nm - 1, chunk):
        b = min(a + chunk, nm - 1)
        # the plan of frames a..b-1 -> a+1..b: one look-up per piece into ``buf`` (see
        # :mod:`matching.trws`): [prefix-min(F - α_P x), suffix-min(F + α_S x) reversed, F]
        n = b - a
        xs, ys = xs_all[a:b], xs_all[a + 1:b + 1]
        p = dtf.plan_nodes(labels[a:b + 1], np.arange(n), np.arange(1, n + 1), np.full(n, a1), np.full(n, a2),
                           sigma[a:b], np.zeros(n, bool), width=W)  # rank tables (= dtf.plan, faster)
        idx = np.empty((n, 2 + W, L), np.intp)
        idx[:, 0] = p.ip
        is_ = p.is_.astype(np.intp)
        idx[:, 1] = (L + 1) + np.where(is_ < L, L - 1 - is_, L)
        for k in range(W):
            idx[:, 2 + k] = 2 * (L + 1) + p.iw[:, k]
        const = np.empty((n, 2 + W, L))
        const[:, 0] = p.alpha_p[:, None] * ys + p.beta_p[:, None]
        const[:, 1] = -p.alpha_s[:, None] * ys + p.beta_s[:, None]
        const[:, 2:] = p.cw[:, :, None]
        ax0 = p.alpha_p[:, None] * xs
        ax1 = (p.alpha_s[:, None] * xs)[:, ::-1]
        yield a, idx, const, ax0, ax1


def solve_chain(labels: np.ndarray, unary: np.ndarray, *, a1: float, a2: float, sigma: np.ndarray,
                plan: ChainPlan | None = None) -> ChainResult:
    """Minimise the chain energy exactly.

    ``labels`` ``(Nm, L)`` sorted kimono indices (padding as a repeated last label with unary
    :data:`PAD_COST`), ``unary`` ``(Nm, L)``, pairwise ``a1 |Δ - σ_n| + a2 max(0, -Δ)``; ``plan``:
    :func:`chain_plan` of the same labels and weights, when the chain is solved more than once.
    :func:`chain_table` (the forward recursion) then :func:`back_track`.
    """
    F = chain_table(labels, unary, a1=a1, a2=a2, sigma=sigma, plan=plan)
    return back_track(F, labels, a1=a1, a2=a2, sigma=sigma)


def chain_table(labels: np.ndarray, unary: np.ndarray, *, a1: float, a2: float, sigma: np.ndarray,
                plan: ChainPlan | None = None) -> np.ndarray:
    """``(Nm, L)`` the forward recursion ``F_{n+1}(y) = U_{n+1}(y) + min_x [F_n(x) + f_n(y - x)]``,
    ``F_0 = U_0`` (arguments as :func:`solve_chain`); the chain's minimum is ``F[-1].min()``."""
    nm, L = labels.shape
    sigma = np.asarray(sigma, float)
    # frame n's block [prefix-min(F_n - α_P x), suffix-min(F_n + α_S x) reversed, F_n], each with an
    # inf column (the "none" look-up): F_n lives in its block, so no copy per frame
    Z = np.empty((nm, 3, L + 1))
    Z[:, :, L] = np.inf
    Z[0, 2, :L] = unary[0]
    v = np.empty((3 + dtf.window_width(sigma), L))
    m = np.empty(L)
    for a, idx, const, ax0, ax1 in (_chunks(labels, a1, a2, sigma) if plan is None else plan.chunks):
        vv = v[:idx.shape[1]]
        for i in range(idx.shape[0]):
            z = Z[a + i]
            h = z[2, :L]
            np.subtract(h, ax0[i], out=z[0, :L])
            np.add(h[::-1], ax1[i], out=z[1, :L])
            np.fmin.accumulate(z[:2, :L], axis=1, out=z[:2, :L])
            np.take(z.reshape(-1), idx[i], out=vv)
            vv += const[i]
            np.minimum.reduce(vv, axis=0, out=m)
            np.add(unary[a + i + 1], m, out=Z[a + i + 1, 2, :L])
    return Z[:, 2, :L]


def back_track(F: np.ndarray, labels: np.ndarray, *, a1: float, a2: float, sigma: np.ndarray) -> ChainResult:
    """The labels of the chain's minimum from its :func:`chain_table` ``F``: the last frame's
    ``argmin F``, then ``x_n = argmin_x F_n(x) + f_n(x_{n+1} - x)`` backwards (first index on ties)."""
    nm, L = labels.shape
    xs_all = labels.astype(float)
    sigma = np.asarray(sigma, float)
    out = np.empty(nm, dtype=np.int64)
    out[-1] = int(np.argmin(F[-1]))
    energy = float(F[-1, out[-1]])
    d = np.empty(L)
    c = np.empty(L)
    for n in range(nm - 2, -1, -1):  # f = a1 |d - σ_n| + a2 max(0, -d), d = x_(n+1) - x (pair_cost, inlined)
        np.subtract(labels[n + 1, out[n + 1]], xs_all[n], out=d)
        np.subtract(d, sigma[n], out=c)
        np.abs(c, out=c)
        c *= a1
        np.negative(d, out=d)
        np.maximum(0.0, d, out=d)
        d *= a2
        c += d
        c += F[n]
        out[n] = int(c.argmin())
    return ChainResult(labels[np.arange(nm), out], energy)
