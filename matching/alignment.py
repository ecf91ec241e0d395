"""Rigid alignment of the takes in the floor plane (beyond the paper): ``kimono ≈ R_z(ψ) suit + t``.

Real repeated takes start at different places on the floor (``cmu_131`` 01 and 02 start 0.76 m
apart) and the actor need not face the same way in both (a walk done there and back), which
breaks eq. 1's position distance. The model is a turn ``ψ`` about the vertical axis and a
translation ``t`` (3-D: the floor may differ in height too), estimated over the visible joints:

* the pairs come from a time map ``τ`` (suit frame ``n`` <-> kimono frame ``round τ(n)``), first
  from the heading-invariant pass (:mod:`matching.invariant`), then from the first-pass map
  (:mod:`matching.timemap`);
* :func:`rigid_fit` is the weighted Kabsch/Procrustes solution in the plane, with the turn taken
  from the body's shape and not from its path on the floor: with horizontal points ``p_i``
  (suit) and ``q_i`` (kimono) each centred on the mean of the visible joints of *its own frame*,
  ``ψ = atan2(Σ w_i (p_i × q_i), Σ w_i (p_i · q_i))``; then ``t = median_i (q_i - R p_i)`` per
  coordinate over the pairs kept (``w_i > 0``). Two walks of different length (``131_01`` walks
  2.7 m, ``131_02`` 1.7 m) have no rigid fit of their paths: the turn is taken from the body's
  shape, and the translation as the median displacement, not a least-squares compromise of the
  paths (which put ``131_02`` 340 mm elsewhere and cost 6 mm of occluded error after the IK). It is made robust by iteratively reweighted
  least squares with Tukey's biweight on the 3-D residuals, ``w = (1 - (r / c)²)²`` for
  ``r < c``, ``c = 4.685 · 1.4826 · median(r)`` (the textbook constant for 95 % efficiency
  under Gaussian noise; no tuned value), so badly matched frames do not pull the fit.

:func:`to_suit` maps kimono points into the suit's frame, ``R^T (x - t)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .body_frame import horizontal_axes

#: Tukey biweight tuning constant (95 % asymptotic efficiency) and the MAD-to-sigma factor.
TUKEY_C = 4.685
MAD_SIGMA = 1.4826


@dataclass(frozen=True)
class Rigid:
    """``x_kimono ≈ R_up(yaw_deg) x_suit + offset_mm`` (rotation about the vertical axis ``up``)."""

    yaw_deg: float
    offset_mm: np.ndarray
    up: int = 2

    @classmethod
    def identity(cls, up: int = 2) -> "Rigid":
        """No turn, no shift."""
        return cls(0.0, np.zeros(3), up)

    def turn(self, x: np.ndarray, sign: float = 1.0) -> np.ndarray:
        """``R(sign · yaw) x`` on the last axis of ``x``."""
        return turn(x, sign * self.yaw_deg, self.up)

    def to_kimono(self, suit_points: np.ndarray) -> np.ndarray:
        """Suit-frame points in the kimono's frame: ``R x + t``."""
        return self.turn(suit_points) + self.offset_mm

    def to_suit(self, kimono_points: np.ndarray) -> np.ndarray:
        """Kimono-frame points in the suit's frame: ``R^T (x - t)``."""
        return self.turn(np.asarray(kimono_points, float) - self.offset_mm, -1.0)

    def then(self, other: "Rigid") -> "Rigid":
        """The composition "first ``self``, then ``other``" (``other.to_kimono(self.to_kimono(x))``)."""
        return Rigid(self.yaw_deg + other.yaw_deg, other.turn(self.offset_mm) + other.offset_mm, self.up)

    def moved_mm(self, other: "Rigid", points: np.ndarray) -> float:
        """Median distance by which ``points`` (suit frame, ``(..., 3)``) land differently under the two."""
        p = np.asarray(points, float).reshape(-1, 3)
        p = p[~np.isnan(p).any(axis=1)]
        if p.size == 0:
            return 0.0
        return float(np.median(np.linalg.norm(self.to_kimono(p) - other.to_kimono(p), axis=1)))


def turn(x: np.ndarray, yaw_deg: float, up: int = 2) -> np.ndarray:
    """``x`` ``(..., 3)`` turned by ``yaw_deg`` about axis ``up`` through the origin (counter-clockwise seen from above)."""
    a, b = horizontal_axes(up)
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    x = np.asarray(x, dtype=float)
    out = np.array(x)
    out[..., a] = c * x[..., a] - s * x[..., b]
    out[..., b] = s * x[..., a] + c * x[..., b]
    return out


def pairs(suit: np.ndarray, kimono: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(P, 3)`` suit points, their kimono partners ``kimono[round τ(n)]`` over all joints (both
    measured), and the suit frame ``n`` of each pair."""
    idx = np.clip(np.rint(tau).astype(np.int64), 0, kimono.shape[0] - 1)
    p = suit.reshape(-1, 3)
    q = kimono[idx].reshape(-1, 3)
    frame = np.repeat(np.arange(suit.shape[0]), suit.shape[1])
    ok = ~(np.isnan(p).any(axis=1) | np.isnan(q).any(axis=1))
    return p[ok], q[ok], frame[ok]


def _centred(x: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """``x`` minus the mean of the points of the same frame (the body's shape, without its place)."""
    n = np.bincount(frame)
    mean = np.stack([np.bincount(frame, weights=x[:, d]) for d in range(3)], axis=1) / np.maximum(n, 1)[:, None]
    return x - mean[frame]


def _weighted_fit(p: np.ndarray, q: np.ndarray, w: np.ndarray, up: int, frame: np.ndarray) -> Rigid:
    a, b = horizontal_axes(up)
    pc, qc = _centred(p, frame), _centred(q, frame)
    cross = float((w * (pc[:, a] * qc[:, b] - pc[:, b] * qc[:, a])).sum())
    dot = float((w * (pc[:, a] * qc[:, a] + pc[:, b] * qc[:, b])).sum())
    yaw = float(np.degrees(np.arctan2(cross, dot)))
    keep = w > 0
    t = np.median(q[keep] - turn(p[keep], yaw, up), axis=0)
    return Rigid(yaw, t, up)


def rigid_fit(suit: np.ndarray, kimono: np.ndarray, tau: np.ndarray, up: int = 2, iterations: int = 10) -> Rigid:
    """Robust floor-plane fit ``kimono ≈ R suit + t`` over the pairs of the time map ``τ`` (see module)."""
    p, q, frame = pairs(suit, kimono, tau)
    if p.shape[0] < 2:
        return Rigid.identity(up)
    w = np.ones(p.shape[0])
    fit = _weighted_fit(p, q, w, up, frame)
    for _ in range(iterations):
        r = np.linalg.norm(q - fit.to_kimono(p), axis=1)
        c = TUKEY_C * MAD_SIGMA * float(np.median(r))
        if not c > 0:
            break
        w = np.where(r < c, (1.0 - (r / c) ** 2) ** 2, 0.0)
        if w.sum() <= 0:
            break
        new = _weighted_fit(p, q, w, up, frame)
        done = abs(new.yaw_deg - fit.yaw_deg) < 1e-6 and np.allclose(new.offset_mm, fit.offset_mm, atol=1e-6)
        fit = new
        if done:
            break
    return fit
