"""Sequential tree-reweighted message passing, TRW-S (Kolmogorov 2006), on the matching MRF.

Energy (eq. 15/19): ``E(x) = Σ_s θ_s(x_s) + Σ_(s,t) θ_st(x_s, x_t)``. Messages ``m_st(x_t)``
flow along every edge in both directions. Nodes are visited in the order ``n_m * J + j`` forward,
then backward; visiting ``s`` computes its belief ``θ̂_s = θ_s + Σ_t m_ts`` and, for every
neighbour ``t`` later in the current direction,

    m_st(x_t) = min_{x_s} [ γ_s θ̂_s(x_s) - m_ts(x_s) + θ_st(x_s, x_t) ],     γ_s = 1 / max(n_in, n_out)

(``n_in`` / ``n_out`` = neighbours before / after ``s``: the number of monotonic chains through
``s``), normalised to ``min m_st = 0``. The minimisation is the O(K) min-convolution of
:mod:`matching.distance_transform`.

Parallel waves: node ``(j, n_m)`` has wave ``n_m + j``. No edge joins two nodes of one wave and
every edge goes from a lower to a higher wave, so processing a whole wave at once (vectorised over
its nodes) gives exactly the sequential result; a sweep is ``N_m + J - 1`` vectorised steps.

Lower bound: for any messages, with ``θ̄_s = θ_s + Σ_t m_ts`` and
``θ̄_st = θ_st - m_ts(x_s) - m_st(x_t)`` the energy of every labelling is
``Σ_s θ̄_s(x_s) + Σ_st θ̄_st(x_s, x_t)``, so ``LB = Σ_s min θ̄_s + Σ_st min θ̄_st ≤ min E``. The
inner ``min_{x_s}`` of ``θ̄_st`` is again a min-convolution, so the bound costs one more sweep's
work. Labels are decoded as in Kolmogorov's paper: in the forward order each node takes
``argmin θ_s(x_s) + Σ_(t earlier) θ_st(x_t*, x_s) + Σ_(t later) m_ts(x_s)``.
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
    """TRW-S solver state for one graph (messages, plans, wave schedule)."""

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
        # directed edges: 2e = u->v (forward), 2e+1 = v->u (backward)
        src = np.empty(2 * E, np.int64)
        dst = np.empty(2 * E, np.int64)
        src[0::2], dst[0::2] = g.eu, g.ev
        src[1::2], dst[1::2] = g.ev, g.eu
        self.src, self.dst = src, dst
        a1 = np.repeat(g.a1, 2)
        a2 = np.repeat(g.a2, 2)
        sg = np.repeat(g.sigma, 2)
        bw = np.tile([False, True], E)
        W = dtf.window_width(g.sigma)
        parts = []
        chunk = 20000
        for lo in range(0, 2 * E, chunk):
            sl = slice(lo, min(lo + chunk, 2 * E))
            parts.append(dtf.plan(g.labels[src[sl]], g.labels[dst[sl]], a1[sl], a2[sl], sg[sl], bw[sl], width=W))
        if parts:
            self.plan = dtf.Plan(*[np.concatenate([getattr(p, f) for p in parts]) for f in
                                   ("ip", "is_", "iw", "alpha_p", "beta_p", "alpha_s", "beta_s", "cw")])
        else:
            self.plan = dtf.plan(np.zeros((0, K)), np.zeros((0, K)), np.zeros(0), np.zeros(0), np.zeros(0),
                                 np.zeros(0, bool), width=1)
        self.msg = np.zeros((2 * E + 1, K))  # last row: the empty slot's zero message
        # schedule: nodes of each wave, and the directed edges leaving a wave in each direction
        order = np.argsort(wave, kind="stable")
        bounds = np.searchsorted(wave[order], np.arange(n_waves + 1))
        self.wave_nodes = [np.sort(order[bounds[w]:bounds[w + 1]]) for w in range(n_waves)]
        fwd = np.arange(0, 2 * E, 2)
        bwd = np.arange(1, 2 * E, 2)
        self.out_fwd = self._group(fwd, wave[src[fwd]], n_waves)
        self.out_bwd = self._group(bwd, wave[src[bwd]], n_waves)

    @staticmethod
    def _group(ids: np.ndarray, key: np.ndarray, n: int) -> list[np.ndarray]:
        order = np.argsort(key, kind="stable")
        b = np.searchsorted(key[order], np.arange(n + 1))
        return [ids[order[b[w]:b[w + 1]]] for w in range(n)]

    def _belief(self, nodes: np.ndarray) -> np.ndarray:
        return self.g.unary[nodes] + self.msg[self.t.din[nodes]].sum(axis=1)

    def _steps(self, groups: list[np.ndarray]) -> list[tuple]:
        """Per wave: (nodes, directed ids, source position in nodes, γ of the sources, reverse ids,
        source labels, target labels) for the messages leaving the wave."""
        out = []
        lab = self.g.labels
        for nodes, d in zip(self.wave_nodes, groups):
            if d.size == 0:
                out.append(None)
                continue
            s = self.src[d]
            pos = np.searchsorted(nodes, s)
            out.append((nodes, d, pos, self.gamma[s][:, None], d ^ 1, s, self.dst[d]))
        return out

    def _send(self, step: tuple | None) -> None:
        if step is None:
            return
        nodes, d, pos, gam, rev, s, t = step
        lab = self.g.labels
        h = gam * self._belief(nodes)[pos] - self.msg[rev]
        m = dtf.apply(self.plan, h, lab[s].astype(float), lab[t].astype(float), rows=d)
        m -= m.min(axis=1, keepdims=True)
        self.msg[d] = m

    def sweep(self) -> None:
        """One forward and one backward pass."""
        if not hasattr(self, "_fwd_steps"):
            self._fwd_steps = self._steps(self.out_fwd)
            self._bwd_steps = self._steps(self.out_bwd)
        for st in self._fwd_steps:
            self._send(st)
        for st in reversed(self._bwd_steps):
            self._send(st)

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
        for nodes, d in zip(self.wave_nodes, self.out_fwd):
            # chains ending here: in-edges of these nodes not continued, and isolated nodes
            if self.isolated[nodes].any():
                iso = nodes[self.isolated[nodes]]
                lb += float(self._belief(iso).min(axis=1).sum())
            if d.size:
                e = d // 2
                u = self.src[d]
                A = self.gamma[u][:, None] * self._belief(u) + M[pair[e]]
                m = dtf.apply(self.plan, A - self.msg[d + 1], g.labels[u].astype(float),
                              g.labels[self.dst[d]].astype(float), rows=d)
                M[e] = m - self.msg[d]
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
            din = np.where(later, t.din[nodes], 2 * self.E)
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
