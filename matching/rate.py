"""The one resampling rule for trajectories with missing samples, and the matching rate.

Every change of frame rate in the project goes through :func:`resampling` (this module is
numpy only, so that :meth:`wasou_ik.take.Take.resample`, the pipeline's common rate, and
:func:`matching.match`, the matching rate, use the same rule without the matching importing
anything from ``wasou_ik``).

The matching rate: the paper tuned its weights at 59.94 fps (§8.2.1): ``w_f`` is per frame,
``w_v`` per mm/frame and ``w_c1``/``w_c2`` per frame of label step. Matching the same pair at
120 fps would double the nodes per second and halve every speed, so the same weights would weigh
different things. :func:`matching.match` therefore resamples both takes to
:attr:`MatchParams.rate` (default :data:`PAPER_RATE`) before anything else, matches there, and
maps the result back to each take's own frames; matching a pair given at 120 fps and the same
pair given at 60 fps gives the same map.

Time axis: frame ``n`` of a take at ``fps`` whose row 0 is file frame ``f0`` is at
``t = (f0 + row) / fps`` seconds. The new take holds the frames ``k`` of the new rate with
``k / rate`` inside the take's time span, ``ceil(f0 · rate/fps) <= k <= floor((f0 + N - 1) ·
rate/fps)`` (never extrapolated beyond it). Per joint, with new frame ``k`` at fractional source
row ``s = k · fps/rate - f0 = lo + f`` (``0 <= f < 1``; ``f`` below 1e-9 counts as 0):

* ``f = 0`` (the new frame lands on a sample): the sample is copied; a missing one stays missing
  (so 119.88 -> 59.94 copies every second frame, nothing is averaged);
* both neighbours ``lo`` and ``lo + 1`` present: linear interpolation
  ``x(s) = (1 - f) x_lo + f x_(lo+1)``;
* both missing: missing;
* exactly one neighbour missing (masked resampling): the straight line fitted by least squares to
  the present samples ``x_r`` with ``|r - s| <= W`` (:data:`WINDOW` = 1.5 source frames: the
  present neighbour, the sample on its far side, and the sample beyond the missing one),
  evaluated at ``s``: ``x(s) = x̄ + (s - r̄) Σ(r - r̄)(x_r - x̄) / Σ(r - r̄)²``, i.e. the weights
  ``w_r = 1/n + (s - r̄)(r - r̄) / Σ(r - r̄)²`` on the ``n`` present samples. It needs at least
  two present samples in the window; otherwise the new sample is missing.

Why the third case: interpolating from the two neighbours only makes a new frame missing when
either is, so a fraction ``p`` of isolated missing samples at 120 fps became about
``1 - (1 - p)²`` ≈ ``2p`` at 59.94 fps (every new frame falls between two inputs; 10 % -> 19 %),
and a frame whose kimono joints are missing costs the matching its data term there. The new
instant lies inside a sampling interval one end of which is measured, so a value there is an
interpolation of the measured neighbourhood, not an invention: the local line is exact on motion
linear in time, and elsewhere its error is the curvature term ``Σ w_r x''(ξ_r)(r - s)² / 2``:
with ``|x''| <= M`` (mm per source frame²) it is at most ``0.81 M`` over every configuration of the
window (45/56 M, the worst case; plain linear interpolation: ``M/8``), under 1 mm for a wrist at
10 m/s² sampled at 120 fps. It never reaches further than :data:`WINDOW`: inside a gap longer than
that the new frames stay missing, except those within one source frame of a measured sample. A new sample is *filled* (:meth:`Resampling.spread`) when any
sample it draws on is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The paper's rate (NTSC 59.94 fps), at which the default weights are defined.
PAPER_RATE = 60000 / 1001


#: Half-width (source frames) of the window whose present samples fit the local line where a
#: neighbour of the new frame is missing (see the module docstring).
WINDOW = 1.5


@dataclass(frozen=True)
class Resampling:
    """The rule of the module docstring for one presence pattern: which source samples each new
    sample draws on, with which weights. Apply it to positions (:meth:`apply`) and carry per-sample
    marks along (:meth:`spread`).

    Attributes
    ----------
    first_frame:
        Frame number (at the new rate) of row 0 of the result.
    lo, frac:
        ``(N',)`` source row below each new frame and the fraction ``f`` past it (0 = lands on it).
    hole_rows, hole_joints:
        ``(H,)`` the ``(new row, joint)`` cells with exactly one neighbour missing (the local line).
    hole_src, hole_weights:
        ``(H, S)`` the source rows of each cell's window and the line's weights on them (0 on rows
        outside the window or missing); all zero where the window holds fewer than two samples.
    hole_missing:
        ``(H,)`` True where the cell stays missing (fewer than two present samples).
    """

    first_frame: int
    lo: np.ndarray
    frac: np.ndarray
    hole_rows: np.ndarray
    hole_joints: np.ndarray
    hole_src: np.ndarray
    hole_weights: np.ndarray
    hole_missing: np.ndarray

    @property
    def n_frames(self) -> int:
        """Number of new frames ``N'`` (0 when the take is too short to hold one)."""
        return int(self.lo.shape[0])

    def apply(self, values: np.ndarray) -> np.ndarray:
        """``(N, J, C)`` source values (NaN = missing, as in the presence pattern) -> ``(N', J, C)``."""
        v = np.asarray(values, dtype=float)
        n = v.shape[0]
        hi = np.minimum(self.lo + 1, n - 1)
        w = self.frac[:, None, None]
        exact = self.frac == 0.0
        out = v[self.lo] * (1.0 - w) + v[hi] * w
        out[exact] = v[self.lo[exact]]
        if self.hole_rows.size:
            x = v[self.hole_src, self.hole_joints[:, None]]  # (H, S, C)
            use = self.hole_weights != 0.0
            val = (np.where(use[..., None], x, 0.0) * self.hole_weights[..., None]).sum(axis=1)
            val[self.hole_missing] = np.nan
            out[self.hole_rows, self.hole_joints] = val
        return out

    def spread(self, marks: np.ndarray) -> np.ndarray:
        """``(N, J)`` bool marks (e.g. filled samples) -> ``(N', J)``: a new sample is marked when a
        sample it draws on is (both neighbours, or every present sample of the local line's window)."""
        m = np.asarray(marks, dtype=bool)
        hi = np.minimum(self.lo + 1, m.shape[0] - 1)
        out = m[self.lo] | (m[hi] & (self.frac != 0.0)[:, None])
        if self.hole_rows.size:
            drawn = (self.hole_weights != 0.0) & m[self.hole_src, self.hole_joints[:, None]]
            out[self.hole_rows, self.hole_joints] = drawn.any(axis=1) & ~self.hole_missing
        return out


def resampling(present: np.ndarray, fps: float, first_frame: int, rate: float) -> Resampling:
    """The :class:`Resampling` from ``fps`` (row 0 = file frame ``first_frame``) to ``rate`` for the
    ``(N, J)`` presence pattern ``present`` (module docstring: time axis and rule)."""
    ok = np.asarray(present, dtype=bool)
    n = ok.shape[0]
    ratio = 1.0 if abs(fps - rate) <= 1e-9 * rate else fps / rate  # source rows per new frame
    k0 = math.ceil(first_frame / ratio - 1e-9)
    k1 = math.floor((first_frame + n - 1) / ratio + 1e-9)
    src = np.arange(k0, max(k1, k0 - 1) + 1) * ratio - first_frame  # fractional source row
    src = np.clip(src, 0.0, max(n - 1.0, 0.0))
    lo = np.floor(src + 1e-9).astype(np.int64).clip(0, max(n - 1, 0))
    frac = src - lo
    frac[np.abs(frac) < 1e-9] = 0.0
    hi = np.minimum(lo + 1, n - 1)
    hole = (frac != 0.0)[:, None] & (ok[lo] ^ ok[hi])  # (N', J): exactly one neighbour missing
    rows, joints = np.nonzero(hole)
    cols, weights, missing = _local_line(ok, src[rows], joints)
    return Resampling(int(k0), lo, frac, rows, joints, cols, weights, missing)


def resample(positions: np.ndarray, fps: float, first_frame: int, rate: float) -> tuple[np.ndarray, int]:
    """``(N, J, 3)`` at ``fps`` (row 0 = file frame ``first_frame``) -> ``(N', J, 3)`` at ``rate``.

    Missing samples are NaN (a joint is missing when any coordinate is). Returns the resampled
    positions and the frame number (at ``rate``) of their row 0; :func:`resampling` with the
    positions' presence pattern, applied to them.
    """
    pos = np.asarray(positions, dtype=float)
    plan = resampling(~np.isnan(pos).any(axis=2), fps, first_frame, rate)
    return plan.apply(pos), plan.first_frame


def _local_line(ok: np.ndarray, s: np.ndarray, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the cells at fractional source rows ``s`` (H,) of ``joints`` (H,): the window's source
    rows ``(H, S)`` (clipped into the take), the least-squares line's weights on them
    ``w_r = 1/n + (s - r̄)(r - r̄)/Σ(r - r̄)²`` over the present rows within :data:`WINDOW`
    (0 elsewhere), and ``(H,)`` True where fewer than two distinct present rows support a line."""
    n = ok.shape[0]
    base = np.ceil(s - WINDOW - 1e-9).astype(np.int64)  # first row of the window
    span = int(math.floor(2 * WINDOW)) + 2
    r = base[:, None] + np.arange(span)[None, :]  # (H, span) candidate rows
    use = (r >= 0) & (r < n) & (np.abs(r - s[:, None]) <= WINDOW + 1e-9)
    rc = r.clip(0, max(n - 1, 0))
    use &= ok[rc, joints[:, None]]
    m = use.astype(float)
    cnt = m.sum(axis=1)
    safe = np.maximum(cnt, 1.0)
    rbar = (m * r).sum(axis=1) / safe
    dr = (r - rbar[:, None]) * m
    sxx = (dr * dr).sum(axis=1)
    missing = (cnt < 2) | (sxx <= 0)
    w = m / safe[:, None] + (s - rbar)[:, None] * dr / np.where(sxx > 0, sxx, 1.0)[:, None]
    w[missing] = 0.0
    return rc, w, missing


def convert(frames: np.ndarray | float, from_fps: float, to_fps: float) -> np.ndarray:
    """Frame numbers (fractional allowed) at ``from_fps`` as frame numbers at ``to_fps`` (same instant)."""
    return np.asarray(frames, dtype=float) * (to_fps / from_fps)
