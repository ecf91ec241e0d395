"""The matching oracle: a whole-body time map from the hidden truth, to judge the matching by.

In an evaluation the second take carries every joint, so the time map can be computed from the
whole body instead of the visible joints alone. For second-take frame ``k`` and suit frame ``n``
(both at the matching rate) the oracle

1. scores every pair by the **shape distance** of :mod:`matching.shape_map` on *all* joints of
   the rig: the RMS joint distance after the best turn about the vertical axis and the best shift
   for that pair of frames, ``C(k, n)`` (mm);
2. runs a DTW through ``C`` with no step cost (monotone; every second-take frame on the path; free
   start and end in the suit): the monotone map that makes the whole body fit best;
3. smooths the path by the matching's 9-frame moving average and makes it non-decreasing:
   ``τ_oracle(k)``;
4. marks the second-take frames that have **no counterpart**: the oracle's own fit
   ``f(k) = C(k, τ_oracle(k))`` is an outlier of the pair, above ``median + 3 · 1.4826 · MAD`` of
   ``f`` over the take (the textbook outlier rule), and either worse than the second take's own
   change over 0.5 s (``f(k) > max(d(k, k − W), d(k, k + W))``, shape distances, ``W`` = 0.5 s: a
   match worse than being 0.5 s off would be), or where the path holds one suit moment (it
   advances by less than half a suit frame per frame, the plateau rule of
   :mod:`matching.diagnostics`) while the second take moves on: e.g. the last 0.5 s of
   ``007_05``, which walks on after ``007_04`` ends, or a second of another act before the take
   (``tests/test_matching_shape_oracle.py``). No tuned value: the 0.5 s and the 1/2 are the
   issue's, the outlier rule the textbook one. The honest answer there is a flag, not a suit time.

Why not world positions after one rigid alignment (the oracle before session 3): the two takes of a
pair cover different ground (``131_02`` walks 1.7 m at a quarter of ``131_01``'s speed,
``006_03`` 0.9 m less than ``006_02``, ``007_05`` 0.6 m more than ``007_04``), so no rigid
alignment makes the same moments coincide, and that DTW followed the place on the floor instead of
the pose. Judged by the hidden joints (the error of the suit pose at the map's time, turned and
shifted onto the kimono's visible joints; ``scripts/bench_matching.py --case pairs`` prints it),
its map was worse than the matching's own on four of the five shared pairs (mean mm, old oracle /
matching / this oracle: walk 140 / 118 / 106, dance 245 / 233 / 195, dribble 89 / 76 / 70, slow walk
64 / 54 / 39; sword 117 / 149 / 117). A truth that fits the hidden joints worse than the method it
judges is no truth; this one fits them best on all five.

It knows the truth, so it is evaluation code, never part of the method. Its figures
(:func:`oracle_agreement`) are ``|τ − τ_oracle|`` in frames at the matching rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from matching.invariant import dtw_rows
from matching.shape_map import filled, shape_distance, shape_pairs
from matching.timemap import smooth_monotone

#: Width of the oracle's moving average (the matching's ``smooth_frames``).
SMOOTH_FRAMES = 9
#: The time scale of "far" (s): the issue's 0.5 s.
FAR_S = 0.5
#: Outlier rule of step 4: median + OUTLIER_MADS · MAD_SIGMA · MAD.
OUTLIER_MADS = 3.0
MAD_SIGMA = 1.4826


@dataclass(frozen=True)
class OracleMap:
    """``tau`` ``(K,)`` fractional suit row of every second-take row; ``fit_mm`` ``(K,)`` the whole-body shape
    distance there; ``unmatched`` ``(K,)`` bool, frames without a counterpart; ``cost`` the ``(K, N)`` table."""

    tau: np.ndarray
    fit_mm: np.ndarray
    unmatched: np.ndarray
    cost: np.ndarray

    def fit_at(self, tau: np.ndarray) -> np.ndarray:
        """Whole-body shape distance of every second-take frame to the suit frame nearest ``tau`` (rows)."""
        i = np.clip(np.rint(np.asarray(tau, float)).astype(np.int64), 0, self.cost.shape[1] - 1)
        return self.cost[np.arange(self.cost.shape[0]), i]


def oracle(suit: np.ndarray, second: np.ndarray, up: int = 2, rate: float = 60000 / 1001) -> OracleMap:
    """The whole-body oracle (see the module) of ``second`` ``(K, J, 3)`` against ``suit`` ``(N, J, 3)``, mm, one rate."""
    cost = shape_distance(filled(second), filled(suit), up)
    tau = smooth_monotone(dtw_rows(cost), SMOOTH_FRAMES)
    i = np.clip(np.rint(tau).astype(np.int64), 0, cost.shape[1] - 1)
    fit = cost[np.arange(cost.shape[0]), i]
    med = float(np.median(fit))
    mad = float(np.median(np.abs(fit - med)))
    k = filled(second)
    n = np.arange(k.shape[0])
    w = max(1, int(round(FAR_S * rate)))
    change = np.maximum(shape_pairs(k, k[np.minimum(n + w, n[-1])], up), shape_pairs(k, k[np.maximum(n - w, 0)], up))
    step = np.diff(tau)
    held = np.zeros(tau.shape, bool)  # the path holds a suit moment: less than half a frame per frame
    held[1:] |= step < 0.5
    held[:-1] |= step < 0.5
    unmatched = (fit > med + OUTLIER_MADS * MAD_SIGMA * mad) & ((fit > change) | held)
    return OracleMap(tau, fit, unmatched, cost)


def oracle_map(suit: np.ndarray, second: np.ndarray, up: int = 2) -> np.ndarray:
    """``τ_oracle``: ``(K,)`` fractional suit row of every second-take row (both ``(N, J, 3)`` mm at one rate)."""
    return oracle(suit, second, up).tau


@dataclass(frozen=True)
class OracleAgreement:
    """``|τ − τ_oracle|`` in frames at the matching rate, and how the flags cover the frames far off.

    Attributes
    ----------
    median_frames, p95_frames:
        Median and 95th percentile over the second take's frames.
    far_fraction:
        Fraction of frames more than 0.5 s off the oracle.
    far_flagged:
        Fraction of those far frames that the matching flagged (``nan`` when none is far).
    near_flagged:
        Fraction of the other frames (not far, not unmatched) that the matching flagged.
    unmatched_fraction, unmatched_flagged:
        Fraction of frames without a counterpart (step 4 of the module), and the share of those
        flagged (``nan`` when there is none).
    excess_mm:
        Median over the frames of how much worse the matching's suit moment fits the whole body
        than the oracle's (shape distance, mm): about 0 when the two maps are equally good.
    """

    median_frames: float
    p95_frames: float
    far_fraction: float
    far_flagged: float
    near_flagged: float
    unmatched_fraction: float = 0.0
    unmatched_flagged: float = float("nan")
    excess_mm: float = 0.0

    def as_dict(self) -> dict[str, float]:
        """Plain numbers for JSON."""
        return {"median_frames": self.median_frames, "p95_frames": self.p95_frames,
                "far_fraction": self.far_fraction, "far_flagged": self.far_flagged,
                "near_flagged": self.near_flagged, "unmatched_fraction": self.unmatched_fraction,
                "unmatched_flagged": self.unmatched_flagged, "excess_mm": self.excess_mm}


def _share(mask: np.ndarray, of: np.ndarray) -> float:
    return float(mask[of].mean()) if of.any() else float("nan")


def oracle_agreement(tau: np.ndarray, tau_oracle: np.ndarray, flagged: np.ndarray, rate: float,
                     far_s: float = FAR_S, unmatched: np.ndarray | None = None,
                     excess_mm: float = 0.0) -> OracleAgreement:
    """Compare a time map with the oracle's (both suit frames at the matching rate ``rate``, per second-take frame)."""
    d = np.abs(np.asarray(tau, float) - np.asarray(tau_oracle, float))
    far = d > far_s * rate
    fl = np.asarray(flagged, bool)
    um = np.zeros(d.shape, bool) if unmatched is None else np.asarray(unmatched, bool)
    near = ~far & ~um
    return OracleAgreement(float(np.median(d)), float(np.percentile(d, 95)), float(far.mean()), _share(fl, far),
                           _share(fl, near), float(um.mean()), _share(fl, um), float(excess_mm))


def agreement(tau: np.ndarray, orc: OracleMap, flagged: np.ndarray, rate: float) -> OracleAgreement:
    """:func:`oracle_agreement` of the map ``tau`` (suit rows of the oracle's table) against ``orc``."""
    excess = float(np.median(orc.fit_at(tau) - orc.fit_mm))
    return oracle_agreement(tau, orc.tau, flagged, rate, unmatched=orc.unmatched, excess_mm=excess)


def hidden_error(suit: np.ndarray, second: np.ndarray, tau: np.ndarray, visible: np.ndarray, up: int = 2) -> np.ndarray:
    """``(K,)`` mean error (mm) on the hidden joints of the suit pose at the map's time, placed on the kimono.

    The suit frame nearest ``tau(k)`` is turned about the vertical and shifted so that its ``visible``
    joints (indices) fit frame ``k``'s visible joints best (least squares; the copy baseline's
    placement in spirit); the error is the mean distance of the other joints to the truth. This
    judges a map by what the IK takes from it, the matched suit pose of the hidden joints.
    """
    a, b = [(1, 2), (2, 0), (0, 1)][up]
    s_all = filled(suit)
    k_all = filled(second)
    i = np.clip(np.rint(np.asarray(tau, float)).astype(np.int64), 0, s_all.shape[0] - 1)
    P, Q = s_all[i], k_all
    vis = np.asarray(visible, np.int64)
    pm, qm = P[:, vis].mean(axis=1, keepdims=True), Q[:, vis].mean(axis=1, keepdims=True)
    pc, qc = P[:, vis] - pm, Q[:, vis] - qm
    ang = np.arctan2((pc[..., a] * qc[..., b] - pc[..., b] * qc[..., a]).sum(axis=1),
                     (pc[..., a] * qc[..., a] + pc[..., b] * qc[..., b]).sum(axis=1))[:, None]
    X = P - pm
    out = np.array(X)
    out[..., a] = np.cos(ang) * X[..., a] - np.sin(ang) * X[..., b]
    out[..., b] = np.sin(ang) * X[..., a] + np.cos(ang) * X[..., b]
    out += qm
    hid = np.setdiff1d(np.arange(P.shape[1]), vis)
    return np.linalg.norm(out[:, hid] - Q[:, hid], axis=-1).mean(axis=1)


def correspondence_agreement(corr: "Correspondence", suit: "Take", second: "Take") -> OracleAgreement:  # noqa: F821
    """``match_oracle`` of ``evaluate``: the correspondence of ``suit`` and ``second`` (every joint; the
    kimono take is ``second`` with its hidden joints removed) against the whole-body oracle, both
    at the matching rate ``corr.match_fps``."""
    rate = float(corr.match_fps)
    s_m = suit if abs(suit.fps - rate) < 1e-9 else suit.resample(rate)
    k_m = second if abs(second.fps - rate) < 1e-9 else second.resample(rate)
    k_own = k_m.frames * (second.fps / rate)  # the second take's frame numbers of the matching-rate frames
    tau = corr.suit_time(k_own) * (rate / corr.fps) - s_m.first_frame
    orc = oracle(s_m.positions, k_m.positions, up="xyz".index(corr.up_axis), rate=rate)
    return agreement(tau, orc, corr.flagged(k_own), rate)
