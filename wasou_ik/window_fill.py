"""Gap fill from similar moments: the nearest motion windows of the other visible joints.

A wrist hidden for a second by a sleeve is not gone from the take: the head, the other wrist and
the ankles go on moving, and the same actor made the same movement elsewhere, in the suit take
and in the kimono take's own measured stretches (a walk, a dribble, a dance figure repeat). The
gap of joint ``j`` over rows ``a:b`` is filled by copying ``j``'s motion from the moments whose
other joints moved most like they do around and through the gap (exemplar / nearest-neighbour
regression on trajectory windows; like the low-rank fills of Gløersen & Federolf 2016 it fills
one marker from the others, but it keeps the actor's own non-linear coordination):

* **query**: the window ``w = [a − C, b + C)`` (``C`` = the spline's context) of every visible
  joint: the other joints through the whole window (their own gaps interpolated) and ``j`` on
  the measured part of it (the gap's edges);
* **library**: every window of the same length in the library takes (the suit take at the same
  rate, played at each of the ``TEMPI``: :meth:`MotionLibrary.of_take`) and in the take itself (not overlapping the query's window, ``j`` measured throughout);
  each is first brought onto the query by its best turn about the vertical and shift
  ``X ↦ R_z(θ) X + t`` (closed-form least squares over the points present in both, at least
  half of the query's: a moment is the same movement wherever the actor stands and faces), and
  its distance is the mean square residual ``d``; all windows at once, the sums by FFT
  cross-correlation in time;
* **donor**: ``j``'s trajectory in the ``WINDOW_NEIGHBOURS`` nearest windows (no two of one take
  closer than half a window), turned and shifted onto the query, averaged with inverse-distance
  weights ``1/d`` (an exact repeat is copied as it is), then blended to the gap's edges like the
  pattern fill (:func:`wasou_ik.gap_filling.pattern_fill`: the misfit at the edges carried
  across by the cubic spline).

It is one more candidate of the cross-validation that picks each gap's fill and σ
(:func:`wasou_ik.gap_filling.best_interpolant`): where it is not measurably better on artificial
gaps of the same length of the same joint, an interpolant fills the gap. Samples it cannot fill
(no window with enough points) take the cubic spline.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
from scipy.signal import fftconvolve

from .actor.euler import rot_z
from .errors import InputError

if TYPE_CHECKING:
    from .take import Take

#: Windows averaged into the donor.
WINDOW_NEIGHBOURS = 4

#: Tempi at which the suit take enters the library (1 = as recorded; 1.25 = played 25 % slower): the
#: same movement made a little faster or slower is still the same movement.
TEMPI = (0.8, 0.9, 1.0, 1.1, 1.25)


@dataclass(frozen=True)
class MotionLibrary:
    """Visible-joint trajectories of other takes to copy motion from (same joints, same rate).

    Attributes
    ----------
    joints:
        Joint names of the columns.
    takes:
        ``(T, len(joints), 3)`` positions in mm per take (NaN = missing), at the rate of the take
        being filled.
    """

    joints: tuple[str, ...]
    takes: tuple[np.ndarray, ...] = ()

    @classmethod
    def of_take(cls, take: "Take", joints: tuple[str, ...], fps: float,
                tempi: tuple[float, ...] = TEMPI) -> "MotionLibrary":
        """``take``'s ``joints`` at each tempo ``f`` of ``tempi``: resampled to ``f · fps`` and read
        at ``fps`` (``f > 1``: slower)."""
        return cls(tuple(joints), tuple(take.resample(f * fps).select(list(joints)).positions
                                        if abs(f * fps - take.fps) > 1e-9 else take.select(list(joints)).positions
                                        for f in tempi))

    def __post_init__(self) -> None:
        for t in self.takes:
            if np.ndim(t) != 3 or np.shape(t)[1:] != (len(self.joints), 3):
                raise InputError("gap filling", "library", f"take of shape {np.shape(t)}, expected (T, {len(self.joints)}, 3)")


#: Rate (frames per second) at which windows are compared (:func:`search_stride`).
SEARCH_FPS = 30.0


def search_stride(fps: float) -> int:
    """Frames between compared samples at ``fps``: ``round(fps / SEARCH_FPS)``, at least 1 (a
    movement of 0.1-1 s is told apart at 30 Hz; 120 Hz takes compare every 4th frame)."""
    return max(1, int(round(float(fps) / SEARCH_FPS)))


def _aligned_distances(lib: np.ndarray, lib_ok: np.ndarray, query: np.ndarray, query_ok: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every window of ``lib`` ``(T, P, 3)`` against ``query`` ``(W, P, 3)`` after its best turn about
    the vertical and shift (least squares over the points present in both, ``*_ok`` ``(·, P)``):
    the mean square residual ``(n,)`` (``inf`` where fewer than half of the query's points are
    present), the turn ``θ`` ``(n,)`` and the shift ``(n, 3)`` (``X ↦ R_z(θ) X + t``)."""
    n = len(lib) - len(query) + 1
    origin = query[query_ok].mean(axis=0) if query_ok.any() else np.zeros(3)
    lc = lib[lib_ok].mean(axis=0) if lib_ok.any() else np.zeros(3)  # both near 0: no round-off
    ml_, mq_ = lib_ok.astype(float), query_ok.astype(float)  # presence masks
    l0 = np.where(lib_ok[..., None], lib - lc, 0.0)
    q0 = np.where(query_ok[..., None], query - origin, 0.0)
    # every sum Σ_o Σ_p a(lib[s + o, p]) b(query[o, p]) is a cross-correlation in time (FFT)
    lib_terms = [ml_, *(l0[..., k] for k in range(3)), ml_, ml_, ml_, l0[..., 0], l0[..., 1], l0[..., 0], l0[..., 1],
                 l0[..., 2], np.sum(l0**2, axis=2), ml_]
    q_terms = [mq_, mq_, mq_, mq_, *(q0[..., k] for k in range(3)), q0[..., 0], q0[..., 1], q0[..., 1], q0[..., 0],
               q0[..., 2], mq_, np.sum(q0**2, axis=2)]
    big_l = np.concatenate(lib_terms, axis=1)
    big_q = np.concatenate(q_terms, axis=1)
    corr = fftconvolve(big_l, big_q[::-1], mode="valid", axes=0)  # (n, terms · P)
    t = corr.reshape(n, len(lib_terms), -1).sum(axis=2)
    cnt, sl, sq = t[:, 0], t[:, 1:4], t[:, 4:7]
    dot, crs, zz, ll, qq = t[:, 7] + t[:, 8], t[:, 9] - t[:, 10], t[:, 11], t[:, 12], t[:, 13]
    cnt = np.round(cnt)
    c = np.maximum(cnt, 1.0)
    ml, mq = sl / c[:, None], sq / c[:, None]
    a = dot - c * (ml[:, 0] * mq[:, 0] + ml[:, 1] * mq[:, 1])  # centred Σ l·q (horizontal)
    b = crs - c * (ml[:, 0] * mq[:, 1] - ml[:, 1] * mq[:, 0])  # centred Σ l × q (vertical component)
    z = zz - c * ml[:, 2] * mq[:, 2]
    res = (ll - c * np.sum(ml**2, axis=1)) + (qq - c * np.sum(mq**2, axis=1)) - 2.0 * (np.hypot(a, b) + z)
    theta = np.arctan2(b, a)
    co, si = np.cos(theta), np.sin(theta)
    ml = ml + lc
    shift = (mq + origin) - np.stack([co * ml[:, 0] - si * ml[:, 1], si * ml[:, 0] + co * ml[:, 1], ml[:, 2]], axis=1)
    dist = np.where((cnt >= 0.5 * query_ok.sum()) & (cnt > 0), np.maximum(res, 0.0) / c, np.inf)
    return dist, theta, shift


def window_donor_fn(context_mm: np.ndarray, joints: tuple[str, ...], j: int, library: MotionLibrary,
                    context: int, neighbours: int = WINDOW_NEIGHBOURS,
                    stride: int = 1) -> Callable[[np.ndarray, int, int], np.ndarray]:
    """The donor ``D(x, start, stop) -> (F, 3)`` of joint ``joints[j]`` for the gap ``start:stop``
    (module docstring): ``j``'s motion in the nearest library windows turned and shifted onto the
    query window, NaN outside that window (or everywhere when no window has enough points). The
    gap's fill is :func:`wasou_ik.gap_filling.pattern_fill` with it.

    ``context_mm`` ``(F, V, 3)`` is the take's visible joints with the other joints' gaps
    interpolated (column ``j`` unread: ``x`` ``(F, 3)`` is ``j``'s trajectory with its gaps);
    ``context`` the measured frames on each side of the gap in the window; ``stride``: the
    windows are compared on every ``stride``-th frame and start on such frames only
    (:func:`search_stride`), the donor is copied at the full rate.
    """
    if tuple(joints) != tuple(library.joints):
        raise InputError("gap filling", "library", f"joints {list(library.joints)} != {list(joints)}")
    ctx = np.asarray(context_mm, float)
    libs = [np.asarray(t, float) for t in library.takes]
    lib_ok = [np.isfinite(t).all(axis=2) for t in libs]  # fixed: computed once, not per gap

    def donor(x: np.ndarray, start: int, stop: int) -> np.ndarray:
        x = np.asarray(x, float)
        f = len(x)
        w0, w1 = max(0, start - context), min(f, stop + context)
        width = w1 - w0
        own = ctx.copy()
        own[:, j] = x
        query = own[w0:w1]
        q_ok = np.isfinite(query).all(axis=2)
        found: list[tuple[float, np.ndarray]] = []
        for pos, ok, exclude in [(t, o, None) for t, o in zip(libs, lib_ok)] + [(own, np.isfinite(own).all(axis=2), (w0, w1))]:
            if len(pos) < width:
                continue
            d = np.full(len(pos) - width + 1, np.inf)
            theta, shift = np.zeros(len(d)), np.zeros((len(d), 3))
            coarse = pos[::stride]
            if len(coarse) >= len(query[::stride]):
                dc, tc, sc = _aligned_distances(coarse, ok[::stride], query[::stride], q_ok[::stride])
                starts = np.arange(len(dc)) * stride
                keep = starts < len(d)
                d[starts[keep]], theta[starts[keep]], shift[starts[keep]] = dc[keep], tc[keep], sc[keep]
            whole = np.convolve(ok[:, j].astype(np.int64), np.ones(width, np.int64), mode="valid") == width
            d[~whole] = np.inf
            if exclude is not None:
                s = np.arange(len(d))
                d[(s < exclude[1]) & (s + width > exclude[0])] = np.inf
            taken: list[int] = []
            for s0 in np.argsort(d, kind="stable"):
                if not np.isfinite(d[s0]) or len(taken) == neighbours:
                    break
                if all(abs(int(s0) - t) >= width // 2 for t in taken):
                    taken.append(int(s0))
                    found.append((float(d[s0]), pos[s0:s0 + width, j] @ rot_z(theta[s0]).T + shift[s0]))
        found.sort(key=lambda c: c[0])
        out = np.full((f, 3), np.nan)
        if found:  # inverse-distance weights: an exact repeat (distance 0) is copied as it is
            d = np.array([c[0] for c in found[:neighbours]])
            w = 1.0 / np.maximum(d, 1e-12 * max(float(d.max()), 1e-12))
            out[w0:w1] = np.einsum("k,kwc->wc", w / w.sum(), np.array([y for _, y in found[:neighbours]]))
        return out

    return donor
