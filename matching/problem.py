"""The data side of the matching problem: features, candidates and data costs of every joint.

:func:`node_costs` runs, per visible joint, the eq. 1 nearest-neighbour search
(:mod:`matching.candidates`) and the eq. 10 data cost (:mod:`matching.costs`), with the time
coordinate ``t(n_m)`` of eq. 1 given (``n_m`` or ``τ(n_m)``), and applies the anchors (a pinned
node has exactly one candidate). :func:`chain_problem` turns the same per-joint costs into the
shared-warp chain of :mod:`matching.dp`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .candidates import nearest_candidates
from .costs import data_costs
from .dp import chain_labels
from .graph import PAD_COST
from .features import joint_features


@dataclass(frozen=True)
class Features:
    """Speeds (eq. 5, mm/frame) and curvatures (eq. 8, 1/mm), ``(N, J)`` for each take."""

    suit_speed: np.ndarray
    suit_chi: np.ndarray
    kimono_speed: np.ndarray
    kimono_chi: np.ndarray

    @classmethod
    def of(cls, suit: np.ndarray, kimono: np.ndarray) -> "Features":
        """Features of both takes' visible-joint trajectories (see :func:`joint_features`)."""
        ss, sc = joint_features(suit)
        ks, kc = joint_features(kimono)
        return cls(ss, sc, ks, kc)


def node_costs(suit: np.ndarray, kimono: np.ndarray, feats: Features, suit_time: np.ndarray, *, w_d: float,
               w_f: float, w_v: float, w_chi: float, k: int, max_distance: float = np.inf,
               pins: dict[tuple[int, int], int] | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per joint ``(Nm, K)`` candidate kimono indices (``-1`` = none) and eq. 10 costs.

    ``pins`` maps ``(joint index, suit index)`` to the kimono index the node must take.
    """
    frames, costs = [], []
    pins = pins or {}
    for j in range(suit.shape[1]):
        f, _ = nearest_candidates(suit[:, j], kimono[:, j], suit_time, w_d=w_d, w_f=w_f, k=k, max_distance=max_distance)
        for (pj, pn), c in pins.items():
            if pj == j:
                f[pn] = -1
                f[pn, 0] = c
        D = data_costs(suit[:, j], kimono[:, j], suit_time, f, feats.suit_speed[:, j], feats.kimono_speed[:, j],
                       feats.suit_chi[:, j], feats.kimono_chi[:, j], w_d=w_d, w_f=w_f, w_v=w_v, w_chi=w_chi)
        frames.append(f)
        costs.append(D)
    return frames, costs


def _neighbour_frames(valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For every kimono index, the nearest measured index at or before / at or after it (-1 = none)."""
    n = valid.size
    idx = np.where(valid, np.arange(n), -1)
    prev = np.maximum.accumulate(idx)
    nxt = np.where(valid, np.arange(n), n)
    nxt = np.minimum.accumulate(nxt[::-1])[::-1]
    return prev, np.where(nxt >= n, -1, nxt)


def chain_problem(suit: np.ndarray, kimono: np.ndarray, feats: Features, suit_time: np.ndarray,
                  frames: list[np.ndarray], costs: list[np.ndarray], *, w_d: float, w_f: float, w_v: float,
                  w_chi: float, pins: dict[tuple[int, int], int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Labels ``(Nm, L)`` (union of the joints' candidates; a pinned frame keeps only its pin) and
    the shared unary ``U_n(y) = Σ_j D_j(n, y)`` of :mod:`matching.dp`.

    Where joint ``j``'s kimono sample at ``y`` is missing, ``D_j(n, y)`` is interpolated linearly
    (in frame distance) between ``D_j(n, y⁻)`` and ``D_j(n, y⁺)`` at the nearest measured kimono
    frames of that joint before and after ``y``. No sample is invented; only the cost of a label
    is estimated, without favouring or penalising frames where a marker dropped out.
    """
    labels, real = chain_labels(frames)
    for (j, n), c in (pins or {}).items():
        labels[n] = c
        real[n] = False
        real[n, 0] = True
    w = dict(w_d=w_d, w_f=w_f, w_v=w_v, w_chi=w_chi)
    U = np.zeros(labels.shape)
    for j in range(suit.shape[1]):
        args = (suit[:, j], kimono[:, j], suit_time)
        rest = (feats.suit_speed[:, j], feats.kimono_speed[:, j], feats.suit_chi[:, j], feats.kimono_chi[:, j])
        D = data_costs(*args, labels, *rest, missing_candidate=np.nan, **w)
        gone = np.isnan(D)
        if gone.any():
            prev, nxt = _neighbour_frames(~np.isnan(kimono[:, j, 0]))
            rows, cols = np.nonzero(gone)
            y = labels[rows, cols]
            lp, ln = prev[y], nxt[y]
            lp, ln = np.where(lp >= 0, lp, ln), np.where(ln >= 0, ln, lp)

            def at(frames: np.ndarray) -> np.ndarray:
                return data_costs(suit[rows, j], kimono[:, j], suit_time[rows], frames[:, None],
                                  feats.suit_speed[rows, j], feats.kimono_speed[:, j], feats.suit_chi[rows, j],
                                  feats.kimono_chi[:, j], **w)[:, 0]

            gp, gn = (y - lp).astype(float), (ln - y).astype(float)
            t = np.where(gp + gn > 0, gp / np.maximum(gp + gn, 1.0), 0.0)
            D[rows, cols] = at(lp) * (1 - t) + at(ln) * t
        U += D
    return labels, np.where(real, U, PAD_COST)
