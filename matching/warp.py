"""Known time warps for testing and benchmarking: a kimono take made from a suit take (and
:func:`hard_pair`: turned, shifted, with a standing prefix, at another rate).

:func:`smooth_warp` gives a monotone map ``w(c)`` from kimono frame ``c`` to suit time whose
speed ``w'(c) = r (1 + a sin(2π c / T + φ))`` varies by ``± a`` around the mean ratio ``r``;
:func:`warp_take` resamples the suit trajectories at ``w(c)`` (linear interpolation between suit
frames; a sample next to a missing suit sample is missing), adds Gaussian noise of ``noise_mm``
per coordinate and drops a fraction of the samples (NaN). The true kimono -> suit map is ``w``.
"""

from __future__ import annotations

import numpy as np

from .alignment import turn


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


def hard_pair(suit: np.ndarray, suit_fps: float, kimono_fps: float, *, yaw_deg: float = 0.0,
              shift_mm: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0), prefix_s: float = 0.0,
              amplitude: float = 0.2, period_s: float = 2.5, noise_mm: float = 2.0, drop: float = 0.1,
              rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """A second take made from ``suit`` with a known time map: the hard cases of issue 11.

    The kimono take runs at ``kimono_fps``; its kimono frame ``c`` after the prefix shows suit
    time ``w(c)`` (:func:`smooth_warp` with speed ``±amplitude`` around the rate ratio and a period
    of ``period_s`` seconds), in suit frames at ``suit_fps``. It starts with ``prefix_s`` seconds of
    the actor standing in the pose of suit frame 0 (true suit time 0 there), is turned by
    ``yaw_deg`` about the vertical (z) axis, then moved by ``shift_mm``:
    ``kimono = R_z(yaw) suit + shift``, with ``noise_mm`` Gaussian noise per coordinate and a
    fraction ``drop`` of the samples missing (:func:`warp_take`).

    Returns
    -------
    kimono, truth, prefix:
        ``(Nc, J, 3)`` mm, ``(Nc,)`` the true suit frame (at ``suit_fps``) of every kimono frame,
        and the number of prefix frames.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    ratio = suit_fps / kimono_fps
    w = smooth_warp(suit.shape[0], amplitude=amplitude, period=period_s * kimono_fps, ratio=ratio, phase=0.5)
    n_pre = int(round(prefix_s * kimono_fps))
    truth = np.concatenate([np.zeros(n_pre), w])
    kim = warp_take(suit, truth, noise_mm=noise_mm, drop=drop, rng=rng)
    kim = turn(kim, yaw_deg) + np.asarray(shift_mm, dtype=float)
    return kim, truth, n_pre
