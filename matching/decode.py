"""Chain moves: the decoding step after ICM that makes whole per-joint label sequences optimal.

ICM (:mod:`matching.icm`) changes one node at a time, so it stops in labellings that only a
change of several consecutive nodes could improve. The typical case is a crossing: joint ``j``
takes labels ``…, 41, 40, …`` where the data cost of one frame favoured a label one frame early;
undoing it means moving a run of nodes at once, and every single-node move first raises the
continuity term (eq. 11) by more than it saves on the crossing term (eq. 12).

Block coordinate descent with one joint's chain as the block removes such local minima
exactly: with the labels of every other joint fixed, the energy restricted to joint ``j`` is a
chain,

    E_j(x) = Σ_n [D_j(n, x_n) + Σ_{o≠j} w_o |x_n - x_o(n)|] + Σ_n [w_c1 |(x_{n+1} - x_n) - σ_n|
             + w_c2 max(0, x_n - x_{n+1})],

whose exact minimum the dynamic programme of :mod:`matching.dp` finds over the node's
candidates. Sweeping the joints until none changes never raises the energy (each step is an
exact minimisation of a block that contains the current labelling) and ends in a labelling that
no change of one joint's whole sequence improves; it is also an ICM fixed point, since a
single-node move is a chain move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .costs import pair_cost, pair_terms
from .dp import back_track, chain_plan, chain_table
from .graph import MatchGraph


@dataclass(frozen=True)
class _Block:
    """Joint ``j``'s chain in the graph: its nodes (one per suit frame), labels, the time edges' σ,
    a1, a2, and its cross-joint edges in groups that touch each suit frame at most once (one group
    per other joint and orientation), each ``(frames, their nodes, a1, a2, σ, sign, plain)``; ``plain``:
    eq. 13 edges (``σ = a2 = 0``) on every suit frame in order."""

    nodes: np.ndarray
    labels: np.ndarray
    labf: np.ndarray
    sigma: np.ndarray
    a1: float
    a2: float
    groups: tuple[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, bool], ...]


def _block(g: MatchGraph, j: int) -> _Block:
    J, nm = g.n_joints, g.n_suit
    nodes = np.arange(nm) * J + j
    lab = g.labels[nodes]
    other = g.kind == 1
    groups = []
    for sign, mine, theirs in ((-1.0, g.eu, g.ev), (1.0, g.ev, g.eu)):  # Δ = x_v - x_u
        sel = np.flatnonzero(other & (mine % J == j))
        while sel.size:  # split so that no group holds a frame twice (a fancy += adds a repeated row once)
            n = mine[sel] // J
            first = np.zeros(sel.size, bool)
            first[np.unique(n, return_index=True)[1]] = True
            e = sel[first]
            n = mine[e] // J
            plain = bool(np.array_equal(n, np.arange(nm)) and not g.sigma[e].any() and not g.a2[e].any())
            groups.append((n, theirs[e], g.a1[e][:, None], g.a2[e][:, None], g.sigma[e][:, None], sign, plain))
            sel = sel[~first]
    time = (g.kind == 0) & (g.eu % J == j)
    sigma = np.ones(max(nm - 1, 0))
    a1 = a2 = 0.0
    if time.any():
        order = np.argsort(g.eu[time] // J)
        sigma = g.sigma[time][order]
        a1, a2 = float(g.a1[time][0]), float(g.a2[time][0])
    return _Block(nodes, lab, lab.astype(float), sigma, a1, a2, tuple(groups))


def _unary(g: MatchGraph, b: _Block, cur: np.ndarray) -> np.ndarray:
    """The block's unary: data costs plus every cross-joint term to the other joints' current labels ``cur``.

    A group of eq. 13 edges (``σ = a2 = 0``) on every suit frame in order, the matching graph's case,
    adds ``a1 |x - x_o|`` in place (the same numbers as :func:`~matching.costs.pair_cost`)."""
    un = g.unary[b.nodes].copy()
    tmp = np.empty_like(un)
    for n, theirs, a1, a2, sg, sign, plain in b.groups:
        if plain:
            np.subtract(b.labf, cur[theirs][:, None], out=tmp)
            np.abs(tmp, out=tmp)
            tmp *= a1
            un += tmp
        else:
            un[n] += pair_cost(sign * (b.labf[n] - cur[theirs][:, None]), a1, a2, sg)
    return un


def _chain_of(g: MatchGraph, j: int, choice: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """Labels, unary (with the cross-joint terms to the other joints' current labels), σ, a1, a2 of joint ``j``."""
    b = _block(g, j)
    cur = g.labels[np.arange(g.n_nodes), choice].astype(float)
    return b.labels, _unary(g, b, cur), b.sigma, b.a1, b.a2


def _chain_energy(lab: np.ndarray, un: np.ndarray, idx: np.ndarray, sigma: np.ndarray, a1: float, a2: float) -> float:
    x = lab[np.arange(lab.shape[0]), idx].astype(float)
    cont, cross = pair_terms(np.diff(x), a1, a2, sigma)
    return float(un[np.arange(lab.shape[0]), idx].sum() + cont.sum() + cross.sum())


#: Memory the chain moves may keep for the joints' chain look-ups (bytes; beyond it they are rebuilt each time).
PLAN_BYTES = 64 * 2**20


def monotone_chains(g: MatchGraph, choice: np.ndarray, max_rounds: int = 50) -> tuple[np.ndarray, int]:
    """Improve ``choice`` by exact per-joint chain moves until no joint changes; returns it and the rounds.

    Joints are visited in order, round after round; a joint whose chain problem has not changed
    since it was last solved without improvement (no joint coupled to it by a cross-joint edge
    changed since) is skipped: its exact minimum is the labelling it has. The result is the same as
    re-solving every joint every round. Each joint's chain look-ups (:class:`~matching.dp.ChainPlan`)
    are built once when they fit in :data:`PLAN_BYTES`.
    """
    choice = np.asarray(choice).copy()
    J, nm = g.n_joints, g.n_suit
    if nm < 2:
        return choice, 0
    other = g.kind == 1
    coupled = np.zeros((J, J), bool)
    coupled[g.eu[other] % J, g.ev[other] % J] = True
    coupled |= coupled.T
    settled = np.zeros(J, bool)  # solved, no improvement, nothing coupled changed since
    blocks = [_block(g, j) for j in range(J)]
    plans: dict[int, object] = {}  # each joint's chain look-ups (its labels and σ never change), when small
    keep = g.labels.size * 8 * (2 + 4) <= PLAN_BYTES
    rows = np.arange(g.n_nodes)
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        changed = False
        for j in range(J):
            if settled[j]:
                continue
            b = blocks[j]
            un = _unary(g, b, g.labels[rows, choice].astype(float))
            current = _chain_energy(b.labels, un, choice[b.nodes], b.sigma, b.a1, b.a2)
            plan = plans.get(j)
            if plan is None:
                plan = chain_plan(b.labels, a1=b.a1, a2=b.a2, sigma=b.sigma)
                if keep:
                    plans[j] = plan
            F = chain_table(b.labels, un, a1=b.a1, a2=b.a2, sigma=b.sigma, plan=plan)
            if F[-1].min() < current - 1e-9 * max(1.0, abs(current)):  # back-track only an improvement
                res = back_track(F, b.labels, a1=b.a1, a2=b.a2, sigma=b.sigma)
                # candidate index of the chosen label (the first real copy of that frame)
                choice[b.nodes] = np.argmax((b.labels == res.labels[:, None]) & g.real[b.nodes], axis=1)
                changed = True
                settled[coupled[j]] = False
            settled[j] = True
        if not changed:
            break
    return choice, rounds
