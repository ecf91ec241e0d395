"""The matching rate: the one rate at which the weights of eq. 1-14 mean what they say.

The paper tuned its weights at 59.94 fps (§8.2.1): ``w_f`` is per frame, ``w_v`` per mm/frame and
``w_c1``/``w_c2`` per frame of label step. Matching the same pair at 120 fps would double the
nodes per second and halve every speed, so the same weights would weigh different things.
:func:`matching.match` therefore resamples both takes to :attr:`MatchParams.rate` (default
59.94 fps) before anything else, matches there, and maps the result back to each take's own
frames; matching a pair given at 120 fps and the same pair given at 60 fps gives the same map.

Time axis: frame ``n`` of a take at ``fps`` whose row 0 is file frame ``f0`` is at
``t = (f0 + row) / fps`` seconds. :func:`resample` returns the frames ``k`` of the new rate with
``k / rate`` inside the take's time span (never extrapolated beyond it). Per joint, with the new
frame at fractional source row ``s = lo + f`` (``0 <= f < 1``):

* ``f = 0`` (the new frame lands on a sample): the sample is copied; a missing one stays missing;
* both neighbours ``lo`` and ``lo + 1`` present: linear interpolation
  ``x(s) = (1 - f) x_lo + f x_(lo+1)``;
* one neighbour missing (masked resampling): the straight line fitted by least squares to the
  present samples ``x_r`` with ``|r - s| <= W`` (:data:`WINDOW` = 1.5 source frames, i.e. the
  present neighbour and the next sample on the far side of it, or the sample beyond the missing
  one), evaluated at ``s``: ``x(s) = x̄ + (s - r̄) Σ(r - r̄)(x_r - x̄) / Σ(r - r̄)²``. It needs at
  least two present samples in the window; otherwise the new sample is missing.

Why: a new frame between two samples needs both when interpolated from its neighbours only, so a
fraction ``p`` of missing samples at 120 fps became about ``2p`` at 59.94 fps (every output frame
falls between two inputs), and a frame whose kimono joints are missing costs the matching its data
term there. The local line keeps the output exact on linear motion and within the curvature term
``x''·(s - r)(s - r')/2`` (at most a few mm at 120 fps) elsewhere, and never reaches further than
the window.
"""

from __future__ import annotations

import math

import numpy as np

#: The paper's rate (NTSC 59.94 fps), at which the default weights are defined.
PAPER_RATE = 60000 / 1001


#: Half-width (source frames) of the window whose present samples fit the local line where a
#: neighbour of the new frame is missing (see the module docstring).
WINDOW = 1.5


def resample(positions: np.ndarray, fps: float, first_frame: int, rate: float) -> tuple[np.ndarray, int]:
    """``(N, J, 3)`` at ``fps`` (row 0 = file frame ``first_frame``) -> ``(N', J, 3)`` at ``rate``.

    Missing samples are NaN (a joint is missing when any coordinate is). Returns the resampled
    positions and the frame number (at ``rate``) of their row 0. The rule where a neighbour is
    missing is the masked local line of the module docstring.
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
    ok = ~np.isnan(pos).any(axis=2)  # (N, J)
    hole = ~exact[:, None] & (ok[lo] ^ ok[hi])  # (N', J): exactly one neighbour missing
    if hole.any():
        out[hole] = _local_line(pos, ok, src, hole)
    return out, int(k0)


def _local_line(pos: np.ndarray, ok: np.ndarray, src: np.ndarray, hole: np.ndarray) -> np.ndarray:
    """Values ``(H, 3)`` at the ``(row, joint)`` cells of ``hole``: the least-squares line through the
    present samples within :data:`WINDOW` of ``src[row]``, NaN with fewer than two of them."""
    rows, joints = np.nonzero(hole)
    s = src[rows]
    n = pos.shape[0]
    base = np.ceil(s - WINDOW - 1e-9).astype(np.int64)  # first row of the window
    span = int(math.floor(2 * WINDOW)) + 2
    r = base[:, None] + np.arange(span)[None, :]  # (H, span) candidate rows
    use = (r >= 0) & (r < n) & (np.abs(r - s[:, None]) <= WINDOW + 1e-9)
    rc = r.clip(0, n - 1)
    use &= ok[rc, joints[:, None]]
    x = pos[rc, joints[:, None]]  # (H, span, 3)
    m = use.astype(float)
    cnt = m.sum(axis=1)
    safe = np.maximum(cnt, 1.0)
    rbar = (m * r).sum(axis=1) / safe
    xbar = np.where(use[..., None], x, 0.0).sum(axis=1) / safe[:, None]
    dr = (r - rbar[:, None]) * m
    sxx = (dr * dr).sum(axis=1)
    sxy = (dr[..., None] * np.where(use[..., None], x - xbar[:, None, :], 0.0)).sum(axis=1)
    slope = sxy / np.where(sxx > 0, sxx, 1.0)[:, None]
    val = xbar + (s - rbar)[:, None] * slope
    val[(cnt < 2) | (sxx <= 0)] = np.nan
    return val


def convert(frames: np.ndarray | float, from_fps: float, to_fps: float) -> np.ndarray:
    """Frame numbers (fractional allowed) at ``from_fps`` as frame numbers at ``to_fps`` (same instant)."""
    return np.asarray(frames, dtype=float) * (to_fps / from_fps)
