"""Iterated conditional modes (Besag 1986), the paper's second stage (§8.2.1).

Each node in turn takes the label minimising its unary cost plus the pairwise costs to its
neighbours' current labels; sweeps repeat until no node changes, so the energy never increases.
Nodes are updated colour by colour with the colouring ``(n_m + j) mod max(J, 2)``: time
neighbours and cross-joint neighbours always differ in colour, so the nodes of one colour are
independent and update together (the same result as some sequential order). Only nodes with a
neighbour that changed since their last visit are revisited.
"""

from __future__ import annotations

import numpy as np

from .graph import MatchGraph
from .neighbours import Neighbours, conditional_costs, neighbour_table


def icm(g: MatchGraph, choice: np.ndarray, table: Neighbours | None = None, max_sweeps: int = 10_000) -> tuple[np.ndarray, int]:
    """Improve ``choice`` (``(N,)`` candidate indices) to a local optimum; returns it and the sweeps run."""
    t = neighbour_table(g) if table is None else table
    choice = np.asarray(choice).copy()
    J = g.n_joints
    node = np.arange(g.n_nodes)
    colour = ((node // J) + (node % J)) % max(J, 2)
    groups = [np.flatnonzero(colour == c) for c in range(max(J, 2))]
    active = np.ones(g.n_nodes, dtype=bool)  # nodes whose neighbourhood changed since their last visit
    sweeps = 0
    while sweeps < max_sweeps and active.any():
        sweeps += 1
        for group in groups:
            nodes = group[active[group]]
            if nodes.size == 0:
                continue
            active[nodes] = False
            cost = conditional_costs(g, t, nodes, choice)
            cur = cost[np.arange(nodes.size), choice[nodes]]
            best = cost.argmin(axis=1)
            better = cost[np.arange(nodes.size), best] < cur - 1e-9 * np.maximum(1.0, np.abs(cur))
            moved = nodes[better]
            choice[moved] = best[better]
            nb = t.nb[moved].ravel()
            active[nb[nb >= 0]] = True
    return choice, sweeps
