"""Sequential tree-reweighted message passing, TRW-S (Kolmogorov 2006), on the matching MRF.

Energy (eq. 15/19): ``E(x) = Σ_s θ_s(x_s) + Σ_(s,t) θ_st(x_s, x_t)``. Messages ``m_st(x_t)``
flow along every edge in both directions. Nodes are visited in a fixed order, forward then
backward; visiting ``s`` computes its belief ``θ̂_s = θ_s + Σ_t m_ts`` and, for every neighbour
``t`` later in the current direction,

    m_st(x_t) = min_{x_s} [ γ_s θ̂_s(x_s) - m_ts(x_s) + θ_st(x_s, x_t) ],     γ_s = 1 / max(n_in, n_out)

(``n_in`` / ``n_out`` = neighbours before / after ``s``: the number of monotonic chains through
``s``), normalised to ``min m_st = 0`` every few sweeps (a constant per message changes neither
minimiser nor bound; it only keeps the numbers small). The minimisation is the O(K)
min-convolution of :mod:`matching.distance_transform`.

Order and parallel waves: node ``(j, n_m)`` has wave ``(n_m mod S) + j`` for a segment length
``S`` (``S = N_m``, one segment, gives the plain order "suit frame, then joint"). Edges point
from the lower to the higher wave; no edge joins two nodes of one wave (time neighbours differ
by 1 in ``n_m mod S`` or sit at a segment boundary, cross-joint neighbours differ in ``j``), so
"by wave, then by node number" is a total order of the nodes, and processing a whole wave at once
(vectorised over its nodes) gives exactly the sequential result of that order. With ``S < N_m``
the segments run side by side (a time edge across a boundary points from the later segment's
first frame back to the earlier one's last frame), so a sweep is ``S + J - 1`` vectorised steps
instead of ``N_m + J - 1``. TRW-S is valid for any node order (Kolmogorov 2006, §4); the order only
changes which monotonic chains cover the graph.

One step (one wave, one direction) builds, for its ``R`` messages, the source costs
``h = γ_s θ̂_s - m_ts`` and a buffer of three blocks ``[prefix-min(h - α_P x), suffix-min(h +
α_S x), h]``; every piece of every message is then a single look-up into that buffer
plus a constant (``α_P y + β_P``, ``-α_S y + β_S``, or the window constant), precomputed once
(or, for graphs whose constants would exceed :attr:`TRWS.cache_bytes`, made per step from the
labels), and the message is the minimum over the pieces: about a dozen numpy calls per step.

Lower bound (the TRW bound): the graph is cut into monotonic chains, pairing at every node its
k-th edge from an earlier node with its k-th edge to a later one, so that exactly
``max(n_in, n_out) = 1/γ_s`` chains pass through ``s``. Chain ``T`` receives ``γ_s θ̂_s`` of each
of its nodes and ``θ̄_st = θ_st - m_ts(x_s) - m_st(x_t)`` of each of its edges; these pieces sum to
``E(x)`` for every labelling ``x`` whatever the messages, so ``LB = Σ_T min_x E_T(x) ≤ min E``.
Each chain minimum is an exact dynamic programme whose steps are again min-convolutions, so the
bound costs about half a sweep. Labels are decoded as in Kolmogorov's paper, in the plain order
"suit frame, then joint": each node takes
``argmin θ_s(x_s) + Σ_(t earlier) θ_st(x_t*, x_s) + Σ_(t later) m_ts(x_s)``.

Tightness: every pairwise term ``a1 |Δ - σ| + a2 max(0, -Δ)`` is convex in the label difference
``Δ`` (a sum of convex functions), hence submodular (Monge) on the sorted labels of each node,
so the LP relaxation that TRW-S solves is tight: its bound converges to the optimum (the tests
check it against brute force on graphs with cycles). On the matching graph it converges slowly:
each node's unary is split over 3-5 monotonic chains, one of them its joint's time chain and
the others short cross-joint chains inside one suit frame, and agreement between them takes
many sweeps (paper-size case, default preset: gap 14 % after 10 sweeps, 1 % after 100, 0.4 %
after 200; ``scripts/bench_matching.py --curve``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from . import distance_transform as dtf
from .costs import pair_cost
from .graph import MatchGraph
from .neighbours import Neighbours, neighbour_table

log = logging.getLogger(__name__)


@dataclass
class TRWSResult:
    """Labels (candidate index per node), lower bound and its history, sweeps run."""

    choice: np.ndarray
    lower_bound: float
    iterations: int
    bounds: list[float] = field(default_factory=list)


@dataclass
class _Step:
    """Precomputed arrays of one vectorised step (one wave, one direction)."""

    din: np.ndarray  # (n, D + 1) rows of ``ext`` summed into the beliefs of the step's source nodes
    lo: int  # message slots lo:hi
    hi: int
    pos: np.ndarray  # (R,) source node of each message, as an index into the step's nodes
    gam: np.ndarray  # (n, 1) γ of the step's source nodes
    rev: np.ndarray  # (R,) slot of the reverse message m_ts
    idx: np.ndarray  # (2, R, K) prefix / suffix look-ups into the flattened buffer
    const: np.ndarray | None  # (2, R, K) piece constants (None: computed on the fly)
    ax: np.ndarray | None  # (2, R, K): α_P x and α_S x reversed (None: computed on the fly)
    lin: tuple | None  # without ``const``: (src, dst, α_P, β_P, α_S, β_S) to compute them per step
    win: list  # per window offset k: (r_k, K) look-ups and (r_k, 1) constants a1 (σ - k) of the first r_k messages


class TRWS:
    """TRW-S solver state for one graph (messages, plans, wave schedule).

    Directed edge ``2e`` is ``u -> v`` and ``2e + 1`` is ``v -> u`` of edge ``e = (u, v)`` (the
    cost orientation of :mod:`matching.graph`). Messages live in *slot* order: the forward messages
    leaving wave 0, wave 1, ..., then the backward ones, so that each step writes a contiguous
    block. ``ext`` holds the messages (rows ``0 .. 2E-1``), a zero row (``2E``) and the unary costs
    (rows ``2E + 1 + s``), so that a belief is one gather and one sum.

    Parameters
    ----------
    segment:
        Segment length ``S`` of the node order (see the module docstring); ``None``:
        :attr:`segment_default`; ``S >= N_m`` is the plain order "suit frame, then joint".
    """

    #: Default segment length of the node order (see the module docstring): long enough that a
    #: pass still carries information far along time, short enough that steps are large.
    segment_default: int = 64

    #: Precompute the per-message constants when they take at most this many bytes.
    cache_bytes: int = 256 * 2**20

    def __init__(self, g: MatchGraph, table: Neighbours | None = None, segment: int | None = None) -> None:
        self.g = g
        self.t = neighbour_table(g) if table is None else table
        N, K = g.labels.shape
        self.K = K
        E = g.eu.size
        self.E = E
        J = g.n_joints
        S = self.segment_default if segment is None else int(segment)
        S = max(2, min(S, max(g.n_suit, 2)))
        self.segment = S
        node = np.arange(N)
        wave = (node // J) % S + node % J
        self.wave = wave
        n_waves = int(wave.max()) + 1 if N else 0
        e = np.arange(E)
        up = wave[g.eu] < wave[g.ev]  # edge e is traversed u -> v in the forward pass
        self.early = np.where(up, g.eu, g.ev)
        self.late = np.where(up, g.ev, g.eu)
        n_out = np.bincount(self.early, minlength=N) if E else np.zeros(N, int)
        n_in = np.bincount(self.late, minlength=N) if E else np.zeros(N, int)
        self.gamma = 1.0 / np.maximum(np.maximum(n_out, n_in), 1)
        src = np.empty(2 * E, np.int64)
        dst = np.empty(2 * E, np.int64)
        src[0::2], dst[0::2] = g.eu, g.ev
        src[1::2], dst[1::2] = g.ev, g.eu
        fwd = 2 * e + (~up)  # directed ids early -> late
        bwd = fwd ^ 1
        # within a step, messages with more window pieces (⌈σ⌉, see distance_transform) come first
        W = dtf.window_width(g.sigma)
        nwin = np.repeat(np.clip(np.ceil(g.sigma - 1e-9), 0, W).astype(np.int64), 2)
        out_fwd = self._group(fwd, (W + 1) * wave[src[fwd]] + W - nwin[fwd], (W + 1) * n_waves)
        out_bwd = self._group(bwd, (W + 1) * wave[src[bwd]] + W - nwin[bwd], (W + 1) * n_waves)
        out_fwd = [np.concatenate(out_fwd[(W + 1) * w:(W + 1) * (w + 1)]) for w in range(n_waves)]
        out_bwd = [np.concatenate(out_bwd[(W + 1) * w:(W + 1) * (w + 1)]) for w in range(n_waves)]
        seq = np.concatenate(out_fwd + out_bwd) if E else np.zeros(0, np.int64)  # slot -> directed id
        self.seq = seq
        slot = np.empty(2 * E + 1, np.int64)
        slot[seq] = np.arange(2 * E)
        slot[2 * E] = 2 * E  # the empty neighbour slot -> the zero row
        self.slot = slot
        sizes = [d.size for d in out_fwd + out_bwd]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.src, self.dst = src[seq], dst[seq]  # by slot
        self.ext = np.zeros((2 * E + 1 + N, K))
        self.ext[2 * E + 1:] = g.unary
        self.msg = self.ext[:2 * E]
        din = slot[self.t.din]  # (N, D) incoming message slots
        self.din_ext = np.concatenate([din, (2 * E + 1 + node)[:, None]], axis=1)
        self.rev_slot = slot[seq ^ 1] if E else np.zeros(0, np.int64)
        self.rmax = max(sizes) if sizes else 1
        self._plan(g, seq, starts, sizes, n_waves)

    @staticmethod
    def _group(ids: np.ndarray, key: np.ndarray, n: int) -> list[np.ndarray]:
        order = np.argsort(key, kind="stable")
        b = np.searchsorted(key[order], np.arange(n + 1))
        return [ids[order[b[w]:b[w + 1]]] for w in range(n)]

    def _plan(self, g: MatchGraph, seq: np.ndarray, starts: np.ndarray, sizes: list[int], n_waves: int) -> None:
        """Look-ups and constants of every message, cut into the steps.

        Within a step the messages with a window piece (time edges with ``σ > 0``) come first, so
        that the window look-ups are made for them only.
        """
        E, K, Rm = self.E, self.K, self.rmax
        a1, a2, sg = g.a1[seq // 2], g.a2[seq // 2], g.sigma[seq // 2]
        bw = (seq % 2 == 1)
        W = dtf.window_width(g.sigma)
        p = dtf.plan_nodes(g.labels, self.src, self.dst, a1, a2, sg, bw, width=W)
        blk = Rm * (K + 1)
        # take() converts other index types to intp on every call: keep intp when it fits the budget
        itype = np.intp if 2 * 2 * E * K * 8 <= self.cache_bytes else np.int32
        self.buf = np.empty((3, Rm, K + 1))
        self.buf[:, :, K] = np.inf
        self.flat = self.buf.reshape(-1)
        self.vals = np.empty(2 * Rm * K)
        self.wvals = np.empty(Rm * K)
        local = (np.arange(2 * E) - np.repeat(starts[:-1], sizes)) * (K + 1) if E else np.zeros(0, np.int64)
        self.p = p
        self.n_win = np.isfinite(p.cw).sum(axis=1) if E else np.zeros(0, int)  # window pieces per message
        big = 4 * 2 * E * K * 8 <= self.cache_bytes
        self.constants_cached = big  # piece constants precomputed (True) or made per step (False)
        if big:
            self.const, self.ax = self._constants(slice(0, 2 * E))
        else:  # computed per step from the labels (less memory, a few more passes per step)
            self.labf = g.labels.astype(float)
            self.tmp = np.empty((2, Rm, K))
        steps: list[_Step | None] = []
        for w_i in range(2 * n_waves):
            lo, hi = int(starts[w_i]), int(starts[w_i + 1])
            if hi <= lo:
                steps.append(None)
                continue
            sl = slice(lo, hi)
            off = local[sl][:, None]
            idx = np.empty((2, hi - lo, K), itype)
            idx[0] = off + p.ip[sl]
            is_ = p.is_[sl]
            idx[1] = blk + off + is_  # K: none -> the inf column
            nw = self.n_win[sl]
            win = []  # window piece k of the first r_k messages (sorted by their number of pieces)
            for k in range(W):
                rk = int((nw > k).sum())
                if rk:
                    look = 2 * blk + off[:rk] + p.iw[lo:lo + rk, k].astype(itype)
                    win.append((look, p.cw[lo:lo + rk, k][:, None].copy()))
            s = self.src[sl]
            nodes, pos = np.unique(s, return_inverse=True)
            const = ax = lin = None
            if big:
                const, ax = self.const[:, sl], self.ax[:, sl]
            else:
                lin = (self.src[sl], self.dst[sl], p.alpha_p[sl][:, None], p.beta_p[sl][:, None],
                       p.alpha_s[sl][:, None], p.beta_s[sl][:, None])
            steps.append(_Step(self.din_ext[nodes], lo, hi, pos.reshape(-1), self.gamma[nodes][:, None],
                               self.rev_slot[sl], idx, const, ax, lin, win))
        self.fwd_steps = steps[:n_waves]
        self.bwd_steps = steps[n_waves:]
        self.n_waves = n_waves
        self.p = dtf.Plan(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0, 0)), p.alpha_p, p.beta_p, p.alpha_s,
                          p.beta_s, p.cw)  # the look-ups now live in the steps

    def _constants(self, sl: slice) -> tuple[np.ndarray, np.ndarray]:
        """``(2, R, K)`` piece constants ``α_P y + β_P``, ``-α_S y + β_S`` and source terms
        ``-α_P x``, ``α_S x``."""
        p, K = self.p, self.K
        R = sl.stop - sl.start
        labf = self.g.labels.astype(float)
        const = np.empty((2, R, K))
        ax = np.empty((2, R, K))
        ys = np.take(labf, self.dst[sl], axis=0, out=ax[1])
        np.multiply(ys, p.alpha_p[sl][:, None], out=const[0])
        const[0] += p.beta_p[sl][:, None]
        np.multiply(ys, -p.alpha_s[sl][:, None], out=const[1])
        const[1] += p.beta_s[sl][:, None]
        xs = np.take(labf, self.src[sl], axis=0, out=ax[1])
        np.multiply(xs, -p.alpha_p[sl][:, None], out=ax[0])
        ax[1] *= p.alpha_s[sl][:, None]
        return const, ax

    def _minconv(self, st: _Step, out: np.ndarray) -> None:
        """Messages of step ``st`` from the source costs already in ``buf[2, :R, :K]`` into ``out``."""
        K = self.K
        R = st.hi - st.lo
        buf = self.buf
        h = buf[2, :R, :K]
        b0, b1 = buf[0, :R, :K], buf[1, :R, :K]
        if st.lin is None:
            np.add(h[None], st.ax, out=buf[:2, :R, :K])  # h - α_P x, h + α_S x
        else:
            src, dst, ap, bp, as_, bs = st.lin
            xs = np.take(self.labf, src, axis=0, out=self.tmp[0, :R])
            np.multiply(xs, ap, out=b0)
            np.subtract(h, b0, out=b0)
            np.multiply(xs, as_, out=b1)
            b1 += h
        np.fmin.accumulate(b0, axis=1, out=b0)  # prefix minima
        b1 = b1[:, ::-1]
        np.fmin.accumulate(b1, axis=1, out=b1)  # suffix minima
        vals = self.vals[:2 * R * K].reshape(2, R, K)
        np.take(self.flat, st.idx, out=vals, mode="wrap")
        if st.lin is None:
            vals += st.const
        else:
            ys = np.take(self.labf, dst, axis=0, out=self.tmp[0, :R])
            c = self.tmp[1, :R]
            np.multiply(ys, ap, out=c)
            c += bp
            vals[0] += c
            np.multiply(ys, as_, out=c)
            np.subtract(bs, c, out=c)
            vals[1] += c
        np.minimum(vals[0], vals[1], out=out)
        for widx, wc in st.win:
            rk = widx.shape[0]
            wv = self.wvals[:rk * K].reshape(rk, K)
            np.take(self.flat, widx, out=wv, mode="wrap")
            wv += wc
            head = out[:rk]
            np.minimum(head, wv, out=head)

    def _source(self, st: _Step, extra: np.ndarray | None = None) -> None:
        """``h = γ_s θ̂_s (+ extra) - m_ts`` of the step's messages into ``buf[2, :R, :K]``."""
        R = st.hi - st.lo
        h = self.buf[2, :R, :self.K]
        bel = self.ext[st.din].sum(axis=1)
        bel *= st.gam
        np.take(bel, st.pos, axis=0, out=h)
        if extra is not None:
            h += extra
        h -= self.ext[st.rev]

    def sweep(self, normalise: bool = True) -> None:
        """One forward and one backward pass; ``normalise``: shift every message to ``min m = 0``."""
        msg = self.msg
        for st in self.fwd_steps:
            if st is not None:
                self._source(st)
                self._minconv(st, msg[st.lo:st.hi])
        for st in reversed(self.bwd_steps):
            if st is not None:
                self._source(st)
                self._minconv(st, msg[st.lo:st.hi])
        if normalise:  # a constant per message changes no minimiser and no bound: only the range
            msg -= msg.min(axis=1, keepdims=True)

    def _belief(self, nodes: np.ndarray) -> np.ndarray:
        return self.ext[self.din_ext[nodes]].sum(axis=1)

    def _chains(self) -> None:
        """Pair, at every node, its k-th forward message in with its k-th forward message out.

        This decomposes the graph into monotonic chains with exactly ``max(n_in, n_out) = 1/γ_s``
        chains through node ``s`` (a node without edges is a chain of its own). Pairs are formed
        in edge order, so the time edges (numbered first) continue each other.
        """
        E, N = self.E, self.g.n_nodes
        fslots = np.arange(E)  # forward slots come first
        e_of = self.seq[fslots] // 2
        s_of, d_of = self.src[fslots], self.dst[fslots]

        def rank(key: np.ndarray) -> np.ndarray:
            order = np.lexsort((e_of, key))
            r = np.empty(key.size, np.int64)
            start = np.searchsorted(key[order], key[order], side="left")
            r[order] = np.arange(key.size) - start
            return r

        in_rank, out_rank = rank(d_of), rank(s_of)
        width = int(in_rank.max()) + 1 if E else 1
        lookup = np.full((N, width), E, np.int64)  # E: the zero row of the bound's DP table
        self.pair = np.full(E, E, np.int64)
        if E:
            lookup[d_of, in_rank] = fslots
            ok = out_rank < width
            self.pair[ok] = lookup[s_of[ok], out_rank[ok]]
        continued = np.zeros(E, bool)
        used = self.pair[self.pair < E]
        continued[used] = True
        term = np.flatnonzero(~continued)  # forward slots whose chain ends at their target
        self._term_by_wave = self._group(term, self.wave[d_of[term]], self.n_waves)
        deg = (np.bincount(self.g.eu, minlength=N) + np.bincount(self.g.ev, minlength=N)) if E else np.zeros(N, int)
        iso = np.flatnonzero(deg == 0)
        self._iso_by_wave = self._group(iso, self.wave[iso], self.n_waves)

    def lower_bound(self) -> float:
        """The TRW bound ``Σ_T min E_T`` over the monotonic chains of :meth:`_chains`.

        Chain ``T`` gets ``γ_s θ̂_s`` of each of its nodes and ``θ̄_st = θ_st - m_ts(x_s) - m_st(x_t)``
        of each of its edges; these pieces sum to ``E(x)`` for every labelling, so the sum of the
        chains' minima (each an exact dynamic programme with min-convolutions) bounds ``min E``.
        ``M[q]`` is the chain's DP value entering the target of forward message ``q``.
        """
        if not hasattr(self, "pair"):
            self._chains()
        M = np.zeros((self.E + 1, self.K))  # by forward slot (0 .. E-1); row E: chain start
        lb = 0.0
        for w, st in enumerate(self.fwd_steps):
            iso = self._iso_by_wave[w]
            if iso.size:
                lb += float(self._belief(iso).min(axis=1).sum())
            if st is not None:
                self._source(st, M[self.pair[st.lo:st.hi]])
                out = M[st.lo:st.hi]
                self._minconv(st, out)
                out -= self.msg[st.lo:st.hi]
            ends = self._term_by_wave[w]
            if ends.size:
                v = self.dst[ends]
                lb += float((self.gamma[v][:, None] * self._belief(v) + M[ends]).min(axis=1).sum())
        return lb

    def decode(self) -> np.ndarray:
        """Labels in the plain order "suit frame, then joint" (whatever the segment length):
        ``argmin θ_s + Σ_(t earlier) θ_st(x_t*, ·) + Σ_(t later) m_ts``, one wave at a time."""
        g, t = self.g, self.t
        J, N = g.n_joints, g.n_nodes
        choice = np.zeros(N, dtype=np.int64)
        node = np.arange(N)
        wave = node // J + node % J
        n_waves = int(wave.max()) + 1 if N else 0
        order = np.argsort(wave, kind="stable")
        bounds = np.searchsorted(wave[order], np.arange(n_waves + 1))
        has = t.nb >= 0
        nb = np.maximum(t.nb, 0)
        earlier = has & (wave[nb] < wave[:, None])
        rows = np.where(has & ~earlier, self.slot[t.din], 2 * self.E)  # later neighbours' messages
        rows = np.concatenate([rows, (2 * self.E + 1 + node)[:, None]], axis=1)  # and the unary
        a1 = np.where(earlier, t.a1, 0.0)[:, :, None]
        a2 = np.where(earlier, t.a2, 0.0)[:, :, None]
        eps, sg = t.eps[:, :, None], t.sigma[:, :, None]
        xs = g.labels.astype(float)
        for w in range(n_waves):
            nodes = order[bounds[w]:bounds[w + 1]]
            cost = self.ext[rows[nodes]].sum(axis=1)
            nbs = nb[nodes]
            xn = g.labels[nbs, choice[nbs]].astype(float)
            d = xs[nodes][:, None, :] - xn[:, :, None]
            d *= eps[nodes]
            cost += pair_cost(d, a1[nodes], a2[nodes], sg[nodes]).sum(axis=1)
            choice[nodes] = cost.argmin(axis=1)
        return choice

    def run(self, iterations: int, tolerance: float = 1e-6, bound_every: int = 5) -> TRWSResult:
        """Up to ``iterations`` sweeps. The bound is evaluated every ``bound_every`` sweeps and after
        the last; the run stops early when it gains less than ``tolerance`` (relative)."""
        history: list[float] = []
        it = 0
        for it in range(1, iterations + 1):
            self.sweep(normalise=it % 4 == 0)
            if it % max(bound_every, 1) == 0 or it == iterations:
                lb = self.lower_bound()
                history.append(lb)
                log.debug("TRW-S sweep %d: lower bound %.6g", it, lb)
                if len(history) >= 2 and history[-1] - history[-2] <= tolerance * max(1.0, abs(history[-1])):
                    break
        if not history:
            history.append(self.lower_bound())
        return TRWSResult(self.decode(), max(history), it, history)


def trws(g: MatchGraph, iterations: int = 10, tolerance: float = 1e-6, table: Neighbours | None = None,
         bound_every: int = 5, segment: int | None = None) -> TRWSResult:
    """Run TRW-S on ``g`` (see :class:`TRWS`)."""
    return TRWS(g, table, segment).run(iterations, tolerance, bound_every)
