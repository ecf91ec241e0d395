"""Known time warps for testing and benchmarking: a kimono take made from a suit take.

:func:`smooth_warp` gives a monotone map ``w(c)`` from kimono frame ``c`` to suit time whose
speed ``w'(c) = r (1 + a sin(2π c / T + φ))`` varies by ``± a`` around the mean ratio ``r``;
:func:`warp_take` resamples the suit trajectories at ``w(c)`` (linear interpolation between suit
frames; a sample next to a missing suit sample is missing), adds Gaussian noise of ``noise_mm``
per coordinate and drops a fraction of the samples (NaN). The true kimono -> suit map is ``w``.
"""

from __future__ import annotations

import numpy as np


def smooth_warp(n_suit: int, amplitude: float = 0.2, period: float = 240.0, ratio: float = 1.0,
                phase: float = 0.0) -> np.ndarray:
    """``w(c)`` for ``c = 0, 1, ...`` while ``w(c) <= n_suit - 1`` (suit frame indices)."""
    c = np.arange(int(np.ceil((n_suit - 1) / (ratio * (1 - amplitude)))) + 2, dtype=float)
    om = 2 * np.pi / period
    w = ratio * (c + amplitude / om * (np.sin(om * c + phase) - np.sin(phase)))
    return w[w <= n_suit - 1]


def warp_take(suit: np.ndarray, w: np.ndarray, noise_mm: float = 2.0, drop: float = 0.1,
              rng: np.random.Generator | None = None) -> np.ndarray:
    """``(len(w), J, 3)`` kimono positions: suit resampled at ``w``, noisy, with dropped samples."""
    rng = np.random.default_rng(0) if rng is None else rng
    lo = np.clip(np.floor(w).astype(np.int64), 0, suit.shape[0] - 1)
    hi = np.minimum(lo + 1, suit.shape[0] - 1)
    f = (w - lo)[:, None, None]
    out = suit[lo] * (1 - f) + suit[hi] * f
    out = out + rng.normal(0.0, noise_mm, out.shape)
    gone = rng.random(out.shape[:2]) < drop
    out[gone] = np.nan
    return out
