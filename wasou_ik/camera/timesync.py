"""Mocap frame ↔ video frame, exactly (paper §8.4: mocap 119.88 fps, cameras 59.94 fps).

Both rates are exact fractions (:func:`wasou_ik.take.exact_rate`: 119.88 = 120000/1001,
59.94 = 60000/1001). With ``offset`` = the video frame number at which mocap frame 0 is
shown (a clap or a sync pulse seen in both; may be negative), mocap frame ``m`` falls on
the video time axis at

    v(m) = m · r_v / r_m + offset = m · p / q + offset,     p / q = r_v / r_m  (reduced),

and video frame ``v`` shows mocap time ``m(v) = (v − offset) · q / p``. All of this is integer
arithmetic on ``p`` and ``q`` (for the studio case ``p / q = 1 / 2`` exactly), so there is no
floating-point drift however long the take: mocap frame 199 998 is video frame 99 999 + offset,
not 99 998.9999.

A mocap frame *has* a video frame when ``m · p`` is divisible by ``q`` (every second mocap frame at
2:1). For rates that are not in an integer ratio, :meth:`TimeSync.pairs` with ``nearest=True``
gives each video frame the mocap frame closest in time, if one lies within half a mocap frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InputError
from ..take import exact_rate


@dataclass(frozen=True)
class TimeSync:
    """Exact mapping between mocap frames and video frames.

    Attributes
    ----------
    mocap_rate, video_rate:
        Exact rates (frames per second) as fractions.
    offset:
        Video frame number at which mocap frame 0 is shown (integer, may be negative).
    """

    mocap_rate: Fraction
    video_rate: Fraction
    offset: int = 0

    @classmethod
    def from_fps(cls, mocap_fps: float, video_fps: float, offset: int = 0) -> "TimeSync":
        """Rates as printed by studio software (119.88, 59.94) made exact with :func:`exact_rate`."""
        if int(offset) != offset:
            raise InputError("video sync", "offset", f"must be a whole number of video frames, got {offset!r}")
        return cls(exact_rate(mocap_fps), exact_rate(video_fps), int(offset))

    @property
    def ratio(self) -> Fraction:
        """``p / q = r_v / r_m``: video frames per mocap frame (1/2 in the studio)."""
        return self.video_rate / self.mocap_rate

    def video_time(self, mocap_frame: int) -> Fraction:
        """``v(m)``: exact (possibly fractional) video frame position of mocap frame ``m``."""
        return int(mocap_frame) * self.ratio + self.offset

    def mocap_time(self, video_frame: int) -> Fraction:
        """``m(v)``: exact (possibly fractional) mocap frame position of video frame ``v``."""
        return (int(video_frame) - self.offset) / self.ratio

    def video_frames(self, mocap_frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For int mocap frames: ``(video_frame, exact)``; ``video_frame`` is the nearest one
        (ties up), ``exact`` True where the mocap frame falls exactly on it. Integer arithmetic."""
        m = np.asarray(mocap_frames, dtype=np.int64)
        p, q = self.ratio.numerator, self.ratio.denominator
        num = m * p
        exact = (num % q) == 0
        nearest = (2 * num + q) // (2 * q) + self.offset
        return nearest, exact

    def mocap_frames(self, video_frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For int video frames: ``(mocap_frame, exact)``, nearest mocap frame (ties up)."""
        v = np.asarray(video_frames, dtype=np.int64) - self.offset
        p, q = self.ratio.numerator, self.ratio.denominator
        num = v * q
        exact = (num % p) == 0
        nearest = (2 * num + p) // (2 * p)
        return nearest, exact

    def pairs(self, mocap_frames: np.ndarray, nearest: bool = False) -> list[tuple[int, int]]:
        """``(mocap_frame, video_frame)`` for the given mocap frames that have a video frame.

        Exact mode keeps the mocap frames that fall exactly on a video frame. ``nearest`` gives
        every video frame spanned by the frames the mocap frame closest in time, when it is among
        ``mocap_frames`` and within half a mocap frame (always true for consecutive frames).
        Video frames before 0 are dropped.
        """
        m = np.unique(np.asarray(mocap_frames, dtype=np.int64))
        if m.size == 0:
            return []
        if not nearest:
            v, ok = self.video_frames(m)
            return [(int(a), int(b)) for a, b, k in zip(m, v, ok) if k and b >= 0]
        p, q = self.ratio.numerator, self.ratio.denominator
        # video frames whose time lies within [m_min - 1/2, m_max + 1/2] mocap frames
        v_lo = -((-(2 * int(m[0]) - 1) * p) // (2 * q)) + self.offset
        v_hi = ((2 * int(m[-1]) + 1) * p) // (2 * q) + self.offset
        vs = np.arange(max(v_lo, 0), v_hi + 1, dtype=np.int64)
        mm, _ = self.mocap_frames(vs)
        have = np.isin(mm, m)
        return [(int(a), int(b)) for a, b, k in zip(mm, vs, have) if k]

