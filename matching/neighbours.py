"""Per-node neighbour tables of a :class:`~matching.graph.MatchGraph` (shared by the solvers).

For node ``s`` and slot ``q``: the neighbour node ``nb[s, q]`` (``-1`` = empty slot), the
directed message id ``din[s, q]`` that flows from the neighbour into ``s`` (``2e`` for
``u -> v``, ``2e + 1`` for ``v -> u`` of edge ``e = (u, v)``), whether the neighbour comes later in
the node order, the edge's ``a1, a2, σ`` and the sign ``ε`` with ``Δ = ε (x_s - x_nb)`` so that the
edge costs ``a1 |Δ - σ| + a2 max(0, -Δ)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .costs import pair_cost
from .graph import MatchGraph


@dataclass(frozen=True)
class Neighbours:
    """``(N, D)`` per-node slot tables ``nb, din, later, eps, a1, a2, sigma`` (see the module docstring)."""

    nb: np.ndarray
    din: np.ndarray
    later: np.ndarray
    eps: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    sigma: np.ndarray


def neighbour_table(g: MatchGraph) -> Neighbours:
    """Build the ``(N, D)`` tables (``D`` = the largest degree)."""
    E = g.eu.size
    e = np.arange(E)
    node = np.concatenate([g.eu, g.ev])
    nb = np.concatenate([g.ev, g.eu])
    din = np.concatenate([2 * e + 1, 2 * e])
    later = np.concatenate([np.ones(E, bool), np.zeros(E, bool)])
    eps = np.concatenate([-np.ones(E), np.ones(E)])
    a1 = np.concatenate([g.a1, g.a1])
    a2 = np.concatenate([g.a2, g.a2])
    sg = np.concatenate([g.sigma, g.sigma])
    N = g.n_nodes
    deg = np.bincount(node, minlength=N) if E else np.zeros(N, np.int64)
    D = max(int(deg.max()) if N else 0, 1)
    order = np.argsort(node, kind="stable")
    start = np.concatenate([[0], np.cumsum(deg)[:-1]])
    slot = np.arange(2 * E) - start[node[order]]
    rows = node[order]

    def table(vals: np.ndarray, fill: object, dtype: type) -> np.ndarray:
        out = np.full((N, D), fill, dtype=dtype)
        out[rows, slot] = vals[order]
        return out

    return Neighbours(table(nb, -1, np.int64), table(din, 2 * E, np.int64), table(later, False, bool),
                      table(eps, 0.0, float), table(a1, 0.0, float), table(a2, 0.0, float), table(sg, 0.0, float))


def conditional_costs(g: MatchGraph, t: Neighbours, nodes: np.ndarray, choice: np.ndarray,
                      mask: np.ndarray | None = None) -> np.ndarray:
    """``(len(nodes), K)``: unary plus the exact pairwise cost to the neighbours' current labels.

    ``mask`` (``(len(nodes), D)`` bool) restricts which neighbour slots count (default: all).
    """
    xs = g.labels[nodes].astype(float)
    cost = g.unary[nodes].copy()
    nbs = t.nb[nodes]
    for q in range(nbs.shape[1]):
        nbq = nbs[:, q]
        use = nbq >= 0
        if mask is not None:
            use &= mask[:, q]
        if not use.any():
            continue
        xn = np.where(use, g.labels[np.maximum(nbq, 0), choice[np.maximum(nbq, 0)]], 0).astype(float)
        d = t.eps[nodes, q][:, None] * (xs - xn[:, None])
        f = pair_cost(d, t.a1[nodes, q][:, None], t.a2[nodes, q][:, None], t.sigma[nodes, q][:, None])
        cost += np.where(use[:, None], f, 0.0)
    return cost
