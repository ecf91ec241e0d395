"""The cost terms of the matching MRF (eq. 9-14) and the energy of a labelling (eq. 15/19).

Data cost of node (joint j, suit frame n_m) taking kimono frame n_c, eq. 10::

    D_m(n_m, n_c) = d_m(n_m, n_c) + w_v d_v(n_m, n_c) + w_χ d_χ(n_m, n_c)

with ``d_m`` eq. 1, ``d_χ = |χ_m(n_m) - χ_c(n_c)|`` (eq. 9) and, since the paper prints no formula
for it, ``d_v = |‖v_m(n_m)‖ - ‖v_c(n_c)‖|``, the difference of speeds (eq. 2, 5). A feature that is
unknown on either side (missing neighbours, zero speed for χ) contributes 0. A node whose suit
sample is missing has no data cost (0) but keeps its pairwise terms.

Pairwise along time within a joint (n_m -> n_m + 1, labels ``n_c``, ``n'_c``), eq. 11 + eq. 12::

    w_c1 |(n'_c - n_c) - σ| + w_c2 max(0, n_c - n'_c)

where ``σ = 1`` in the paper (eq. 11 is ``|(n_c - n_m) - (n'_c - (n_m + 1))|``) and
``σ = τ(n_m + 1) - τ(n_m)`` with a first-pass time map. Across joints at the same suit frame,
eq. 13: ``w_o |n_c - n_c,o|`` for every pair of joints. Every pairwise term is
``f(Δ) = a1 |Δ - σ| + a2 max(0, -Δ)`` of the label difference ``Δ`` (:func:`pair_cost`), a convex
piecewise-linear function, which :mod:`matching.distance_transform` exploits.
"""

from __future__ import annotations

import numpy as np


def data_costs(suit_pos: np.ndarray, kimono_pos: np.ndarray, suit_time: np.ndarray, frames: np.ndarray,
               suit_speed: np.ndarray, kimono_speed: np.ndarray, suit_chi: np.ndarray, kimono_chi: np.ndarray, *,
               w_d: float, w_f: float, w_v: float, w_chi: float, missing_candidate: float = 0.0) -> np.ndarray:
    """Eq. 10 for one joint: ``(Nm, K)`` cost of suit node ``n_m`` taking kimono frame ``frames[n_m, i]``.

    ``frames`` are kimono indices (``-1`` = no candidate, cost ``inf``); ``suit_time`` is the time
    coordinate of eq. 1 (``n_m`` or ``τ(n_m)``). Rows whose suit sample is missing cost 0.
    """
    if frames.shape[0] > 2048:  # bound the (rows, K, 5) temporaries
        return np.concatenate([
            data_costs(suit_pos[i:i + 2048], kimono_pos, suit_time[i:i + 2048], frames[i:i + 2048],
                       suit_speed[i:i + 2048], kimono_speed, suit_chi[i:i + 2048], kimono_chi,
                       w_d=w_d, w_f=w_f, w_v=w_v, w_chi=w_chi, missing_candidate=missing_candidate)
            for i in range(0, frames.shape[0], 2048)])
    ok = frames >= 0
    f = np.where(ok, frames, 0)
    # one gather of (x, y, z, speed, χ) and one weighted L1 sum; an unknown feature (NaN on either
    # side) contributes 0, a missing kimono sample is handled below
    kf = np.column_stack([kimono_pos, kimono_speed, kimono_chi])
    sf = np.column_stack([suit_pos, suit_speed, suit_chi])
    d = kf[f]
    np.subtract(sf[:, None, :], d, out=d)
    np.abs(d, out=d)
    np.copyto(d, 0.0, where=np.isnan(d))
    cost = d @ np.array([w_d, w_d, w_d, w_v, w_chi])
    cost += w_f * np.abs(suit_time[:, None] - f)
    missing = np.isnan(suit_pos[:, 0])
    cost[missing] = 0.0
    cost[~ok] = np.inf
    gone = ok & np.isnan(kimono_pos[:, 0])[f] & ~missing[:, None]
    cost[gone] = missing_candidate
    return cost


def pair_terms(delta: np.ndarray, a1: np.ndarray | float, a2: np.ndarray | float,
               sigma: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """The two parts of :func:`pair_cost`: ``a1 |Δ - σ|`` (eq. 11, or eq. 13 with ``σ = 0``) and
    ``a2 max(0, -Δ)`` (eq. 12), elementwise with numpy broadcasting."""
    delta = np.asarray(delta, dtype=float)
    return a1 * np.abs(delta - sigma), a2 * np.maximum(0.0, -delta)


def pair_cost(delta: np.ndarray, a1: np.ndarray | float, a2: np.ndarray | float, sigma: np.ndarray | float) -> np.ndarray:
    """``f(Δ) = a1 |Δ - σ| + a2 max(0, -Δ)``: eq. 11 + 12 (time edges) or eq. 13 (``σ = a2 = 0``).

    The one definition of the pairwise term: the energy, the chain DP, the ICM/decode conditionals
    and TRW-S's decoding all call it (the distance transform uses its slopes, see
    :mod:`matching.distance_transform`)."""
    continuity, crossing = pair_terms(delta, a1, a2, sigma)
    return continuity + crossing


def energy_terms(graph: "MatchGraph", choice: np.ndarray) -> dict[str, float]:  # noqa: F821
    """Energy (eq. 19) of the labelling ``choice`` (``(N,)`` candidate index per node), by term.

    Returns ``data``, ``continuity`` (eq. 11), ``crossing`` (eq. 12), ``cross_joint`` (eq. 13)
    and ``total``.
    """
    n = np.arange(graph.n_nodes)
    lab = graph.labels[n, choice].astype(float)
    data = float(graph.unary[n, choice].sum())
    delta = lab[graph.ev] - lab[graph.eu]
    time = graph.kind == 0
    cont, cross = (float(t.sum()) for t in pair_terms(delta[time], graph.a1[time], graph.a2[time], graph.sigma[time]))
    other = float(pair_terms(delta[~time], graph.a1[~time], 0.0, 0.0)[0].sum())
    return {"data": data, "continuity": cont, "crossing": cross, "cross_joint": other,
            "total": data + cont + cross + other}
