"""The matching rate: the one rate at which the weights of eq. 1-14 mean what they say.

The paper tuned its weights at 59.94 fps (§8.2.1): ``w_f`` is per frame, ``w_v`` per mm/frame and
``w_c1``/``w_c2`` per frame of label step. Matching the same pair at 120 fps would double the
nodes per second and halve every speed, so the same weights would weigh different things.
:func:`matching.match` therefore resamples both takes to :attr:`MatchParams.rate` (default
59.94 fps) before anything else, matches there, and maps the result back to each take's own
frames; matching a pair given at 120 fps and the same pair given at 60 fps gives the same map.

Time axis: frame ``n`` of a take at ``fps`` whose row 0 is file frame ``f0`` is at
``t = (f0 + row) / fps`` seconds. :func:`resample` returns the frames ``k`` of the new rate with
``k / rate`` inside the take's time span, by linear interpolation between the two neighbouring
samples (missing when either is missing; never extrapolated; copied when a new frame lands on a
sample).
"""

from __future__ import annotations

import math

import numpy as np

#: The paper's rate (NTSC 59.94 fps), at which the default weights are defined.
PAPER_RATE = 60000 / 1001


def resample(positions: np.ndarray, fps: float, first_frame: int, rate: float) -> tuple[np.ndarray, int]:
    """``(N, J, 3)`` at ``fps`` (row 0 = file frame ``first_frame``) -> ``(N', J, 3)`` at ``rate``.

    Returns the resampled positions and the frame number (at ``rate``) of their row 0.
    """
    pos = np.asarray(positions, dtype=float)
    if abs(fps - rate) <= 1e-9 * rate:
        return pos, int(first_frame)
    n = pos.shape[0]
    k0 = math.ceil(first_frame * rate / fps - 1e-9)
    k1 = math.floor((first_frame + n - 1) * rate / fps + 1e-9)
    src = np.arange(k0, k1 + 1) * (fps / rate) - first_frame  # fractional source row
    src = np.clip(src, 0.0, n - 1.0)
    lo = np.floor(src + 1e-9).astype(np.int64).clip(0, n - 1)
    frac = src - lo
    frac[np.abs(frac) < 1e-9] = 0.0
    hi = np.minimum(lo + 1, n - 1)
    w = frac[:, None, None]
    out = pos[lo] * (1.0 - w) + pos[hi] * w
    exact = frac == 0.0
    out[exact] = pos[lo[exact]]
    return out, int(k0)


def convert(frames: np.ndarray | float, from_fps: float, to_fps: float) -> np.ndarray:
    """Frame numbers (fractional allowed) at ``from_fps`` as frame numbers at ``to_fps`` (same instant)."""
    return np.asarray(frames, dtype=float) * (to_fps / from_fps)
