"""The matching MRF as arrays: nodes, candidate labels, unary costs and pairwise edges.

Nodes are (visible joint j, suit frame n_m), numbered ``i = n_m * J + j`` (crop-relative
``n_m``), so that the node order is "suit frame, then joint". Each node has ``K`` candidate
labels (kimono frame indices, sorted ascending; a row with fewer real candidates is padded with
copies of its last frame at cost :data:`PAD_COST`, which no minimiser picks). Edges ``(u, v)``
with ``u < v`` carry ``f(x_v - x_u) = a1 |Δ - σ| + a2 max(0, -Δ)`` (:func:`matching.costs.pair_cost`):

* ``kind 0``, time edges ``(j, n) – (j, n+1)``: ``a1 = w_c1`` (eq. 11), ``a2 = w_c2`` (eq. 12),
  ``σ = 1`` or the first-pass slope ``τ(n+1) - τ(n)``;
* ``kind 1``, cross-joint edges ``(j, n) – (j', n)``, ``j < j'``: ``a1 = w_o``, ``a2 = σ = 0``
  (eq. 13).

Edges whose weights are all zero are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Unary cost of padding labels (far above any real cost; finite so message arithmetic stays finite).
PAD_COST = 1e12


@dataclass(frozen=True)
class MatchGraph:
    """Arrays of the MRF (see module docstring)."""

    n_joints: int
    n_suit: int
    labels: np.ndarray  # (N, K) int64 kimono indices
    unary: np.ndarray  # (N, K) float
    real: np.ndarray  # (N, K) bool, False for padding
    eu: np.ndarray  # (E,) int
    ev: np.ndarray  # (E,) int
    kind: np.ndarray  # (E,) int8
    a1: np.ndarray
    a2: np.ndarray
    sigma: np.ndarray

    @property
    def n_nodes(self) -> int:
        """Nodes of the MRF: one per (visible joint, suit frame)."""
        return self.n_joints * self.n_suit

    @property
    def n_labels(self) -> int:
        """Candidate labels (kimono frames) per node."""
        return int(self.labels.shape[1])

    def node(self, joint: int, frame: int) -> int:
        """Node number of (joint index, crop-relative suit frame)."""
        return frame * self.n_joints + joint


def build_graph(frames: list[np.ndarray], costs: list[np.ndarray], *, w_c1: float, w_c2: float, w_o: float,
                sigma: np.ndarray | None = None) -> MatchGraph:
    """Assemble the MRF from per-joint candidates.

    Parameters
    ----------
    frames, costs:
        Per joint ``(Nm, K_j)`` candidate kimono indices (``-1`` = none) and data costs (eq. 10).
    sigma:
        ``(Nm - 1,)`` expected label step of each time edge (``None``: 1, the paper).
    """
    J = len(frames)
    nm = frames[0].shape[0]
    K = max(f.shape[1] for f in frames)
    lab = np.full((nm, J, K), -1, dtype=np.int64)
    un = np.full((nm, J, K), np.inf)
    for j, (f, c) in enumerate(zip(frames, costs)):
        lab[:, j, :f.shape[1]] = f
        un[:, j, :f.shape[1]] = c
    lab = lab.reshape(nm * J, K)
    un = un.reshape(nm * J, K)
    real = (lab >= 0) & np.isfinite(un)
    fill = np.where(real, lab, -1).max(axis=1, keepdims=True)
    lab = np.where(real, lab, fill)
    un = np.where(real, un, PAD_COST)
    order = np.argsort(lab * 2 + (~real), axis=1, kind="stable")  # by frame, real before padding
    lab = np.take_along_axis(lab, order, axis=1)
    un = np.take_along_axis(un, order, axis=1)
    real = np.take_along_axis(real, order, axis=1)

    if sigma is None:
        sigma = np.ones(max(nm - 1, 0))
    eu, ev, kind, a1, a2, sg = [], [], [], [], [], []
    n = np.arange(nm)
    if nm > 1 and (w_c1 > 0 or w_c2 > 0):
        for j in range(J):
            eu.append(n[:-1] * J + j)
            ev.append(n[1:] * J + j)
            kind.append(np.zeros(nm - 1, np.int8))
            a1.append(np.full(nm - 1, float(w_c1)))
            a2.append(np.full(nm - 1, float(w_c2)))
            sg.append(np.asarray(sigma, dtype=float))
    if w_o > 0:
        for j in range(J):
            for jj in range(j + 1, J):
                eu.append(n * J + j)
                ev.append(n * J + jj)
                kind.append(np.ones(nm, np.int8))
                a1.append(np.full(nm, float(w_o)))
                a2.append(np.zeros(nm))
                sg.append(np.zeros(nm))

    def cat(parts: list[np.ndarray], dtype: type) -> np.ndarray:
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

    return MatchGraph(J, nm, lab, un, real, cat(eu, np.int64), cat(ev, np.int64), cat(kind, np.int8),
                      cat(a1, float), cat(a2, float), cat(sg, float))
