"""Dense, monotone, fractional correspondence from the MRF labels (beyond the paper, §9).

The paper's labels map every suit frame of every joint to a kimono frame, leaving kimono frames
unassigned or doubled. From the labels ``ℓ_j(n_m)``:

1. the shared label of suit frame ``n_m`` is the median over joints, ``ℓ(n_m)`` (frames where no
   joint has a label are interpolated);
2. isotonic regression (pool-adjacent-violators, least squares) makes ``ℓ`` non-decreasing;
3. optionally a centred moving average (``smooth_frames``) removes the integer rounding;
4. each distinct value ``c`` of the result is a knot ``(c, mean of the suit frames mapped to c)``;
   the kimono -> suit map is linear interpolation between knots (clamped at the ends), so every
   kimono frame gets a fractional suit time, and the suit -> kimono map interpolates the same knots
   the other way round.
"""

from __future__ import annotations

import numpy as np


def isotonic(y: np.ndarray) -> np.ndarray:
    """Least-squares non-decreasing fit of ``y`` (pool adjacent violators)."""
    vals: list[float] = []
    wts: list[int] = []
    for v in np.asarray(y, dtype=float):
        vals.append(v)
        wts.append(1)
        while len(vals) > 1 and vals[-2] > vals[-1]:
            w = wts[-2] + wts[-1]
            vals[-2] = (vals[-2] * wts[-2] + vals[-1] * wts[-1]) / w
            wts[-2] = w
            vals.pop()
            wts.pop()
    return np.repeat(vals, wts)


def shared_labels(labels: np.ndarray) -> np.ndarray:
    """Median over joints of ``(J, Nm)`` labels (``-1`` = none), interpolated where none."""
    lab = np.where(labels >= 0, labels, np.nan).astype(float)
    ok = ~np.isnan(lab).all(axis=0)
    med = np.full(lab.shape[1], np.nan)
    med[ok] = np.nanmedian(lab[:, ok], axis=0)
    n = np.arange(lab.shape[1])
    return np.interp(n, n[ok], med[ok])


def dense_maps(labels: np.ndarray, n_kimono: int, smooth_frames: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``(kimono_to_suit (Nc,), suit_to_kimono (Nm,))`` in crop-relative frame indices.

    ``smooth_frames > 1`` applies the centred moving average of
    :func:`matching.timemap.smooth_monotone` to the isotonic labels before the knots are taken
    (integer labels carry up to ±0.5 frame of rounding; the average removes most of it).
    """
    from .timemap import smooth_monotone

    ell = isotonic(shared_labels(labels))
    if smooth_frames > 1:
        ell = smooth_monotone(ell, smooth_frames)
    n = np.arange(ell.size, dtype=float)
    knots, inv = np.unique(ell, return_inverse=True)
    suit_at = np.bincount(inv, weights=n) / np.bincount(inv)
    c = np.arange(n_kimono, dtype=float)
    if knots.size == 1:
        return np.full(n_kimono, suit_at[0]), np.full(ell.size, knots[0])
    k2s = np.interp(c, knots, suit_at)
    s2k = np.interp(n, suit_at, knots)
    return k2s, s2k
