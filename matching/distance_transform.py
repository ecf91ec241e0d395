"""Min-convolution messages for convex piecewise-linear pairwise terms on sparse sorted labels.

A message from a node with labels ``x`` (sorted, ``K``) and costs ``h(x)`` to a node with labels
``y`` (sorted, ``K``) through ``f(Δ) = a1 |Δ - σ| + a2 max(0, -Δ)`` is

    m(y) = min_x h(x) + f(ε (y - x)),     ε = +1 (forward edge, Δ = y - x) or -1 (backward).

Computed naively this is ``O(K²)``. Because ``f`` is convex and piecewise linear with three pieces
on the integers (``c = ⌈σ⌉``)::

    Δ ≥ c:        a1 (Δ - σ)                 (slope  a1)
    0 ≤ Δ < c:    a1 (σ - Δ)                 (slope -a1, at most c integers)
    Δ ≤ -1:       (a1 + a2)(-Δ) + a1 σ       (slope -(a1 + a2))

each piece is a linear function of ``y - x`` over a *prefix*, a *window* or a *suffix* of the
sorted ``x`` (Felzenszwalb & Huttenlocher's lower-envelope idea for L1 distance transforms,
applied to sparse labels). For a prefix piece ``α (y - x) + β`` over ``x ≤ y - d``::

    min = α y + β + prefix_min(h(x) - α x)[last x ≤ y - d]

and symmetrically for the suffix piece ``α (x - y) + β`` over ``x ≥ y + d`` with a suffix minimum
of ``h(x) + α x``; the window piece looks up the at most ``c`` exact labels ``x = y - ε k``. The
index of "last x ≤ y - d", "first x ≥ y + d" and the exact look-ups depend only on the label
sets, so :func:`plan` computes them once and :func:`apply` costs ``O(K)`` per message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .costs import pair_cost


@dataclass(frozen=True)
class Plan:
    """Precomputed look-ups of a batch of ``R`` directed messages (see module docstring)."""

    ip: np.ndarray  # (R, K) int: last source index with x <= y - dP, or K (none)
    is_: np.ndarray  # (R, K) int: first source index with x >= y + dS, or K (none)
    iw: np.ndarray  # (R, W, K) int: index of x = y - ε k, or K (none)
    alpha_p: np.ndarray
    beta_p: np.ndarray
    alpha_s: np.ndarray
    beta_s: np.ndarray
    cw: np.ndarray  # (R, W) window constants a1 (σ - k), inf beyond c


def window_width(sigma: np.ndarray) -> int:
    """Number of window offsets needed, ``max ⌈σ⌉`` (at least 1 so arrays keep a shape)."""
    if sigma.size == 0:
        return 1
    return max(1, int(np.ceil(float(np.max(sigma)) - 1e-9)))


def _flat(x: np.ndarray, lo: float, span: float) -> np.ndarray:
    """Rows of ``x`` shifted into disjoint value ranges and flattened (for one global search)."""
    return (x - lo + (np.arange(x.shape[0], dtype=float) * span)[:, None]).ravel()


def plan(xs: np.ndarray, ys: np.ndarray, a1: np.ndarray, a2: np.ndarray, sigma: np.ndarray,
         backward: np.ndarray, width: int | None = None) -> Plan:
    """Look-ups for messages from labels ``xs`` to labels ``ys`` (rows = directed edges).

    ``backward[r]`` selects ``Δ = x - y`` (message from the later to the earlier node).
    """
    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    R, K = xs.shape
    sigma = np.maximum(np.asarray(sigma, dtype=float), 0.0)
    a1 = np.asarray(a1, dtype=float)
    a2 = np.asarray(a2, dtype=float)
    c = np.ceil(sigma - 1e-9)
    W = window_width(sigma) if width is None else width
    bw = np.asarray(backward, dtype=bool)
    # prefix piece: forward  x <= y - c : a1 (y - x) - a1 σ ; backward x <= y - 1 : (a1+a2)(y - x) + a1 σ
    dP = np.where(bw, 1.0, c)
    alpha_p = np.where(bw, a1 + a2, a1)
    beta_p = np.where(bw, a1 * sigma, -a1 * sigma)
    # suffix piece: forward  x >= y + 1 : (a1+a2)(x - y) + a1 σ ; backward x >= y + c : a1 (x - y) - a1 σ
    dS = np.where(bw, c, 1.0)
    alpha_s = np.where(bw, a1, a1 + a2)
    beta_s = np.where(bw, -a1 * sigma, a1 * sigma)
    small = np.int16 if K < 32000 else np.int32
    if R == 0:
        z = np.zeros((0, K), small)
        return Plan(z, z, np.zeros((0, W, K), small), alpha_p, beta_p, alpha_s, beta_s, np.zeros((0, W)))
    dmax = float(max(np.max(c), 1.0)) + W + 1.0
    lo = min(float(xs.min()), float(ys.min())) - dmax
    span = max(float(xs.max()), float(ys.max())) + dmax - lo + 1.0
    flat = _flat(xs, lo, span)
    base = (np.arange(R) * K)[:, None]

    def search(q: np.ndarray, side: str) -> np.ndarray:
        return np.searchsorted(flat, _flat(q, lo, span), side=side).reshape(R, K) - base

    ip = search(ys - dP[:, None], "right") - 1
    ip = np.where(ip < 0, K, ip)
    is_ = np.minimum(search(ys + dS[:, None], "left"), K)
    eps = np.where(bw, -1.0, 1.0)
    iw = np.full((R, W, K), K, dtype=small)
    cw = np.full((R, W), np.inf)
    for k in range(W):
        target = ys - (eps * k)[:, None]
        pos = search(target, "left")
        posc = np.minimum(pos, K - 1)
        hit = (pos < K) & (np.take_along_axis(xs, posc, axis=1) == target) & (k < c)[:, None]
        iw[:, k, :] = np.where(hit, pos, K)
        cw[:, k] = np.where(k < c, a1 * (sigma - k), np.inf)
    return Plan(ip.astype(small), is_.astype(small), iw, alpha_p, beta_p, alpha_s, beta_s, cw)


def plan_nodes(labels: np.ndarray, src: np.ndarray, dst: np.ndarray, a1: np.ndarray, a2: np.ndarray,
               sigma: np.ndarray, backward: np.ndarray, width: int | None = None,
               table_bytes: int = 128 * 2**20) -> Plan:
    """:func:`plan` for messages ``labels[src[r]] -> labels[dst[r]]`` between nodes of one graph.

    Labels are integer frames, so when it fits in ``table_bytes`` a per-node rank table
    ``cnt_s(v) = #{x in labels[s] : x <= v}`` replaces the binary searches: "last x <= q" is
    ``cnt(q) - 1``, "first x >= q" is ``cnt(q - 1)``, and ``q`` is present iff
    ``cnt(q) > cnt(q - 1)``. Otherwise it falls back to :func:`plan` in chunks.
    """
    N, K = labels.shape
    R = src.size
    sigma = np.maximum(np.asarray(sigma, dtype=float), 0.0)
    W = window_width(sigma) if width is None else width
    if R == 0:
        return plan(np.zeros((0, K)), np.zeros((0, K)), a1, a2, sigma, backward, width=W)
    c = np.ceil(sigma - 1e-9)
    pad = int(max(float(np.max(c)), 1.0)) + W + 2
    lo = labels.min(axis=1) - pad
    span = int((labels.max(axis=1) - lo).max()) + pad + 1
    small = np.int16 if K < 32000 else np.int32
    if N * span * np.dtype(small).itemsize > table_bytes:
        parts = []
        for a in range(0, R, 20000):
            sl = slice(a, min(a + 20000, R))
            parts.append(plan(labels[src[sl]], labels[dst[sl]], a1[sl], a2[sl], sigma[sl], backward[sl], width=W))
        return Plan(*[np.concatenate([getattr(q, f) for q in parts]) for f in Plan.__dataclass_fields__])
    flat = ((labels - lo[:, None]) + (np.arange(N) * span)[:, None]).ravel()
    hist = np.bincount(flat, minlength=N * span).reshape(N, span).astype(small)
    cnt = np.cumsum(hist, axis=1, dtype=small)  # cnt[s, v - lo_s] = #x <= v
    del hist
    a1 = np.asarray(a1, dtype=float)
    a2 = np.asarray(a2, dtype=float)
    bw = np.asarray(backward, dtype=bool)
    dP = np.where(bw, 1, c).astype(np.int64)
    dS = np.where(bw, c, 1).astype(np.int64)
    alpha_p = np.where(bw, a1 + a2, a1)
    beta_p = np.where(bw, a1 * sigma, -a1 * sigma)
    alpha_s = np.where(bw, a1, a1 + a2)
    beta_s = np.where(bw, -a1 * sigma, a1 * sigma)
    eps = np.where(bw, -1, 1)
    iw = np.full((R, W, K), K, dtype=small)
    cw = np.full((R, W), np.inf)
    ip = np.empty((R, K), dtype=small)
    is_ = np.empty((R, K), dtype=small)
    # cnt[s, 0] = 0 (every label is >= lo_s + pad) and cnt[s, span - 1] = K, so clipping a query
    # into the row is exact for queries below or above the table
    flat_cnt = cnt.ravel()
    itype = np.int32 if N * span < 2**31 else np.int64
    step = 20000
    for a in range(0, R, step):
        sl = slice(a, min(a + step, R))
        rowbase = (src[sl] * span).astype(itype)[:, None]
        rel = (labels[dst[sl]] - lo[src[sl]][:, None]).astype(itype)  # y - lo_s, >= pad

        def count(q: np.ndarray, base: np.ndarray = rowbase) -> np.ndarray:  # #x <= lo_s + q
            np.clip(q, 0, span - 1, out=q)
            q += base
            return flat_cnt.take(q)

        p = count(rel - dP[sl].astype(itype)[:, None]).astype(np.int32) - 1
        ip[sl] = np.where(p < 0, K, p)
        is_[sl] = count(rel + (dS[sl] - 1).astype(itype)[:, None])  # <= K by construction
        for k in range(W):
            rows = np.flatnonzero(k < c[sl])
            if rows.size == 0:
                continue
            q = rel[rows] - (eps[sl][rows] * k).astype(itype)[:, None]
            first = count(q - 1, rowbase[rows])
            hit = count(q, rowbase[rows]) > first
            iw[a + rows, k] = np.where(hit, first, K)
    for k in range(W):
        cw[:, k] = np.where(k < c, a1 * (sigma - k), np.inf)
    return Plan(ip, is_, iw, alpha_p, beta_p, alpha_s, beta_s, cw)


def apply(p: Plan, h: np.ndarray, xs: np.ndarray, ys: np.ndarray,
          rows: np.ndarray | slice = slice(None)) -> np.ndarray:
    """Messages ``m(y)`` (``(R', K)``) for source costs ``h``, source labels ``xs`` and target
    labels ``ys`` (all ``(R', K)``) of the selected ``rows`` of the plan."""
    R, K = h.shape
    return _messages(p, h, xs, ys, rows, (np.arange(R) * (K + 1))[:, None])


def apply_based(p: Plan, h: np.ndarray, xs: np.ndarray, ys: np.ndarray, rows: slice,
                cp: np.ndarray | None = None, cs: np.ndarray | None = None) -> np.ndarray:
    """:func:`apply` for a contiguous block of plan rows whose indices already include the row
    offset ``r (K + 1)`` of the block's flattened buffers; ``cp = α_P y + β_P`` and
    ``cs = -α_S y + β_S`` may be passed precomputed."""
    return _messages(p, h, xs, ys, rows, None, cp, cs)


def _messages(p: Plan, h: np.ndarray, xs: np.ndarray, ys: np.ndarray, rows: np.ndarray | slice,
              base: np.ndarray | None, cp: np.ndarray | None = None,
              cs: np.ndarray | None = None) -> np.ndarray:
    """The shared body of :func:`apply` and :func:`apply_based`: prefix minima of
    ``h − α_P x`` and suffix minima of ``h + α_S x`` looked up at the plan's indices (offset by
    ``base`` per row when given), plus the window pieces ``c_w + h``."""

    def at(idx: np.ndarray) -> np.ndarray:
        return np.take(buf, idx if base is None else idx + base)

    R, K = h.shape
    buf = np.empty((R, K + 1))
    buf[:, K] = np.inf
    ap, as_ = p.alpha_p[rows][:, None], p.alpha_s[rows][:, None]
    np.minimum.accumulate(h - ap * xs, axis=1, out=buf[:, :K])
    m = at(p.ip[rows])
    m += ap * ys + p.beta_p[rows][:, None] if cp is None else cp
    np.minimum.accumulate((h + as_ * xs)[:, ::-1], axis=1, out=buf[:, K - 1::-1])
    s = at(p.is_[rows])
    s += -as_ * ys + p.beta_s[rows][:, None] if cs is None else cs
    np.minimum(m, s, out=m)
    cw = p.cw[rows]
    live = np.isfinite(cw).any(axis=0)
    if live.any():
        buf[:, :K] = h
        iw = p.iw[rows]
        for k in np.flatnonzero(live):
            np.minimum(m, cw[:, k:k + 1] + at(iw[:, k]), out=m)
    return m


def brute_force(xs: np.ndarray, ys: np.ndarray, h: np.ndarray, a1: float, a2: float, sigma: float,
                backward: bool) -> np.ndarray:
    """The ``O(K²)`` reference of one message (for tests)."""
    d = (xs[:, None] - ys[None, :]) if backward else (ys[None, :] - xs[:, None])
    return (h[:, None] + pair_cost(d, a1, a2, sigma)).min(axis=0)
