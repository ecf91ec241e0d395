"""Sequential tree-reweighted message passing, TRW-S (Kolmogorov 2006), on the matching MRF.

Energy (eq. 15/19): ``E(x) = Σ_s θ_s(x_s) + Σ_(s,t) θ_st(x_s, x_t)``. Messages ``m_st(x_t)``
flow along every edge in both directions. Nodes are visited in the order ``n_m * J + j`` forward,
then backward; visiting ``s`` computes its belief ``θ̂_s = θ_s + Σ_t m_ts`` and, for every
neighbour ``t`` later in the current direction,

    m_st(x_t) = min_{x_s} [ γ_s θ̂_s(x_s) - m_ts(x_s) + θ_st(x_s, x_t) ],     γ_s = 1 / max(n_in, n_out)

(``n_in`` / ``n_out`` = neighbours before / after ``s``: the number of monotonic chains through
``s``), normalised to ``min m_st = 0`` after every sweep. The minimisation is the O(K) min-convolution of
:mod:`matching.distance_transform`.

Parallel waves: node ``(j, n_m)`` has wave ``n_m + j``. No edge joins two nodes of one wave and
every edge goes from a lower to a higher wave, so processing a whole wave at once (vectorised over
its nodes) gives exactly the sequential result; a sweep is ``N_m + J - 1`` vectorised steps.

Lower bound (the TRW bound): the graph is cut into monotonic chains, pairing at every node its
k-th edge from an earlier node with its k-th edge to a later one, so that exactly
``max(n_in, n_out) = 1/γ_s`` chains pass through ``s``. Chain ``T`` receives ``γ_s θ̂_s`` of each
of its nodes and ``θ̄_st = θ_st - m_ts(x_s) - m_st(x_t)`` of each of its edges; these pieces sum to
``E(x)`` for every labelling ``x`` whatever the messages, so ``LB = Σ_T min_x E_T(x) ≤ min E``.
Each chain minimum is an exact dynamic programme whose steps are again min-convolutions, so the
bound costs about one sweep. Labels are decoded as in Kolmogorov's paper: in the forward order
each node takes ``argmin θ_s(x_s) + Σ_(t earlier) θ_st(x_t*, x_s) + Σ_(t later) m_ts(x_s)``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from . import distance_transform as dtf
from .graph import MatchGraph
from .neighbours import Neighbours, conditional_costs, neighbour_table

log = logging.getLogger(__name__)


@dataclass
class TRWSResult:
    """Labels (candidate index per node), lower bound and its history, sweeps run."""

    choice: np.ndarray
    lower_bound: float
    iterations: int
    bounds: list[float] = field(default_factory=list)


class TRWS:
    """TRW-S solver state for one graph (messages, plans, wave schedule).

    Directed edge ``2e`` is ``u -> v`` and ``2e + 1`` is ``v -> u`` of edge ``e = (u, v)``.
    Messages and plan rows are stored in *slot* order: the forward messages leaving wave 0, wave 1,
    ..., then the backward ones, so that each vectorised step works on a contiguous block (views,
    no gathers) and its look-up indices can be pre-offset into the step's flattened buffers.
    """

    #: Cache the per-row constants ``α y + β`` when they take at most this many bytes.
    cache_bytes: int = 256 * 2**20

    def __init__(self, g: MatchGraph, table: Neighbours | None = None) -> None:
        self.g = g
        self.t = neighbour_table(g) if table is None else table
        N, K = g.labels.shape
        E = g.eu.size
        self.E = E
        J = g.n_joints
        node = np.arange(N)
        wave = node // J + node % J
        self.wave = wave
        n_waves = int(wave.max()) + 1 if N else 0
        out_later = np.bincount(g.eu, minlength=N) if E else np.zeros(N, int)
        in_earlier = np.bincount(g.ev, minlength=N) if E else np.zeros(N, int)
        self.gamma = 1.0 / np.maximum(np.maximum(out_later, in_earlier), 1)
        src = np.empty(2 * E, np.int64)
        dst = np.empty(2 * E, np.int64)
        src[0::2], dst[0::2] = g.eu, g.ev
        src[1::2], dst[1::2] = g.ev, g.eu
        order = np.argsort(wave, kind="stable")
        bounds = np.searchsorted(wave[order], np.arange(n_waves + 1))
        self.wave_nodes = [np.sort(order[bounds[w]:bounds[w + 1]]) for w in range(n_waves)]
        fwd = np.arange(0, 2 * E, 2)
        bwd = np.arange(1, 2 * E, 2)
        out_fwd = self._group(fwd, wave[src[fwd]], n_waves)
        out_bwd = self._group(bwd, wave[src[bwd]], n_waves)
        # slot order: forward groups by wave, then backward groups by wave
        seq = np.concatenate(out_fwd + out_bwd) if E else np.zeros(0, np.int64)
        self.slot = np.empty(2 * E + 1, np.int64)
        self.slot[seq] = np.arange(2 * E)
        self.slot[2 * E] = 2 * E  # the empty neighbour slot -> the zero row
        sizes = [d.size for d in out_fwd + out_bwd]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.src, self.dst = src[seq], dst[seq]  # by slot
        self.din = self.slot[self.t.din]  # neighbour table -> slots
        a1, a2, sg = np.repeat(g.a1, 2)[seq], np.repeat(g.a2, 2)[seq], np.repeat(g.sigma, 2)[seq]
        bw = (seq % 2 == 1)
        W = dtf.window_width(g.sigma)
        p = dtf.plan_nodes(g.labels, self.src, self.dst, a1, a2, sg, bw, width=W)
        # pre-offset indices by the row's position within its step (flattened (rows, K+1) buffers)
        local = np.arange(2 * E) - np.repeat(starts[:-1], sizes)
        top = (max(sizes) if sizes else 1) * (K + 1)
        itype = np.int16 if top < 32000 else np.int32
        off = (local * (K + 1))[:, None]
        self.plan = dtf.Plan((p.ip + off).astype(itype), (p.is_ + off).astype(itype),
                             (p.iw + off[:, :, None]).astype(itype), p.alpha_p, p.beta_p, p.alpha_s, p.beta_s, p.cw)
        self.msg = np.zeros((2 * E + 1, K))  # by slot; last row: the empty slot's zero message
        self.cache = None
        if 2 * (2 * E) * K * 8 <= self.cache_bytes and E:
            ys = g.labels[self.dst].astype(float)
            self.cache = (p.alpha_p[:, None] * ys + p.beta_p[:, None], -p.alpha_s[:, None] * ys + p.beta_s[:, None])
        self.rev_slot = self.slot[np.concatenate([seq ^ 1, [2 * E]])] if E else np.array([0])
        nf = len(out_fwd)
        self.fwd_steps = [self._step(self.wave_nodes[w], starts[w], starts[w + 1]) for w in range(n_waves)]
        self.bwd_steps = [self._step(self.wave_nodes[w], starts[nf + w], starts[nf + w + 1]) for w in range(n_waves)]

    @staticmethod
    def _group(ids: np.ndarray, key: np.ndarray, n: int) -> list[np.ndarray]:
        order = np.argsort(key, kind="stable")
        b = np.searchsorted(key[order], np.arange(n + 1))
        return [ids[order[b[w]:b[w + 1]]] for w in range(n)]

    def _step(self, nodes: np.ndarray, lo: int, hi: int) -> tuple | None:
        if hi <= lo:
            return None
        s = self.src[lo:hi]
        return (nodes, slice(int(lo), int(hi)), np.searchsorted(nodes, s), self.gamma[s][:, None], s, self.dst[lo:hi],
                self.din[nodes], self.rev_slot[lo:hi])

    def _belief(self, nodes: np.ndarray) -> np.ndarray:
        return self.g.unary[nodes] + self.msg[self.din[nodes]].sum(axis=1)

    def _message(self, sl: slice, h: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        lab = self.g.labels
        cp = cs = None
        if self.cache is not None:
            cp, cs = self.cache[0][sl], self.cache[1][sl]
        return dtf.apply_based(self.plan, h, lab[s], lab[t], sl, cp, cs)

    def _send(self, step: tuple | None) -> None:
        if step is None:
            return
        nodes, sl, pos, gam, s, t, din, rev = step
        bel = self.g.unary[nodes] + self.msg[din].sum(axis=1)
        h = gam * bel[pos] - self.msg[rev]
        self.msg[sl] = self._message(sl, h, s, t)

    def sweep(self) -> None:
        """One forward and one backward pass."""
        for st in self.fwd_steps:
            self._send(st)
        for st in reversed(self.bwd_steps):
            self._send(st)
        # normalise (min m = 0) once per sweep: a constant per message changes no minimiser
        self.msg[:-1] -= self.msg[:-1].min(axis=1, keepdims=True)

    def _chains(self) -> None:
        """Pair, at every node, its k-th edge from an earlier node with its k-th edge to a later one.

        This decomposes the graph into monotonic chains with exactly ``max(n_in, n_out) = 1/γ_s``
        chains through node ``s`` (a node without edges is a chain of its own).
        """
        g = self.g
        E = self.E
        N = g.n_nodes

        def rank(key: np.ndarray) -> np.ndarray:
            order = np.argsort(key, kind="stable")
            r = np.empty(key.size, np.int64)
            start = np.searchsorted(key[order], key[order], side="left")
            r[order] = np.arange(key.size) - start
            return r

        in_rank = rank(g.ev)  # edge e as the in-edge of ev[e]
        out_rank = rank(g.eu)  # edge e as the out-edge of eu[e]
        self.pair_in = np.full(E, -1, np.int64)  # edge continuing into edge e at eu[e]
        lookup = np.full((N, max(int(in_rank.max()) + 1 if E else 1, 1)), -1, np.int64)
        if E:
            lookup[g.ev, in_rank] = np.arange(E)
            cand = np.where(out_rank < lookup.shape[1], lookup[g.eu, np.minimum(out_rank, lookup.shape[1] - 1)], -1)
            self.pair_in = cand
        continued = np.zeros(E, bool)
        continued[self.pair_in[self.pair_in >= 0]] = True
        self.terminal_in = ~continued  # in-edges whose chain ends at ev[e]
        deg = (np.bincount(g.eu, minlength=N) + np.bincount(g.ev, minlength=N)) if E else np.zeros(N, int)
        self.isolated = deg == 0

    def lower_bound(self) -> float:
        """The TRW bound ``Σ_T min E_T`` over the monotonic chains of :meth:`_chains`.

        Chain ``T`` gets ``γ_s θ̂_s`` of each of its nodes and ``θ̄_st = θ_st - m_ts(x_s) - m_st(x_t)``
        of each of its edges; these pieces sum to ``E(x)`` for every labelling, so the sum of the
        chains' minima (each an exact dynamic programme with min-convolutions) bounds ``min E``.
        """
        g = self.g
        if not hasattr(self, "pair_in"):
            self._chains()
        K = g.n_labels
        M = np.zeros((self.E + 1, K))  # chain DP value entering ev[e] through e; last row zero
        pair = np.where(self.pair_in >= 0, self.pair_in, self.E)
        lb = 0.0
        seq_of_slot = np.empty(2 * self.E, np.int64)
        seq_of_slot[self.slot[:-1]] = np.arange(2 * self.E)
        for nodes, step in zip(self.wave_nodes, self.fwd_steps):
            # chains ending here: in-edges of these nodes not continued, and isolated nodes
            if self.isolated[nodes].any():
                iso = nodes[self.isolated[nodes]]
                lb += float(self._belief(iso).min(axis=1).sum())
            if step is not None:
                _, sl, pos, gam, u, v, _, rev = step
                e = seq_of_slot[sl] // 2
                A = gam * self._belief(nodes)[pos] + M[pair[e]]
                m = self._message(sl, A - self.msg[rev], u, v)
                M[e] = m - self.msg[sl]
            # chains ending at this wave (their M entries were completed by earlier waves)
            ends = self._terminal_edges(nodes)
            if ends.size:
                v = g.ev[ends]
                lb += float((self.gamma[v][:, None] * self._belief(v) + M[ends]).min(axis=1).sum())
        return lb

    def _terminal_edges(self, nodes: np.ndarray) -> np.ndarray:
        if not hasattr(self, "_term_by_wave"):
            ids = np.flatnonzero(self.terminal_in)
            self._term_by_wave = self._group(ids, self.wave[self.g.ev[ids]], len(self.wave_nodes))
        if nodes.size == 0:
            return np.zeros(0, np.int64)
        return self._term_by_wave[int(self.wave[nodes[0]])]

    def decode(self) -> np.ndarray:
        """Labels in forward order: exact costs to decided earlier neighbours, messages from later ones."""
        g, t = self.g, self.t
        choice = np.zeros(g.n_nodes, dtype=np.int64)
        for nodes in self.wave_nodes:
            earlier = ~t.later[nodes] & (t.nb[nodes] >= 0)
            cost = conditional_costs(g, t, nodes, choice, mask=earlier)
            later = t.later[nodes] & (t.nb[nodes] >= 0)
            din = np.where(later, self.din[nodes], 2 * self.E)
            cost += self.msg[din].sum(axis=1)
            choice[nodes] = cost.argmin(axis=1)
        return choice

    def run(self, iterations: int, tolerance: float = 1e-6, bound_every: int = 5) -> TRWSResult:
        """Up to ``iterations`` sweeps. The bound is evaluated every ``bound_every`` sweeps and after
        the last; the run stops early when it gains less than ``tolerance`` (relative)."""
        history: list[float] = []
        it = 0
        for it in range(1, iterations + 1):
            self.sweep()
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
         bound_every: int = 5) -> TRWSResult:
    """Run TRW-S on ``g`` (see :class:`TRWS`)."""
    return TRWS(g, table).run(iterations, tolerance, bound_every)
