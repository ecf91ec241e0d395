"""The matching oracle: a whole-body time map from the hidden truth, to judge the matching by.

In an evaluation the second take carries every joint, so the time map can be computed from the
whole body instead of the visible joints alone. The oracle, for second-take frame ``k`` and
suit frame ``n`` (both at the matching rate):

1. aligns the takes rigidly in the floor plane: it starts from the matching's alignment (or, with
   none given, from the heading-invariant DTW of :mod:`matching.invariant` on all joints) and
   refits it on *all* joints (robust Kabsch, :mod:`matching.alignment`), ``suit ≈ R second + t``;
   the whole body pins the alignment down far better than five joints, but a pair whose takes
   cover different ground (one walk longer than the other) has no exact rigid fit, so the
   matching's estimate is the safer start;
2. runs a DTW over ``c(k, n) = Σ_{j ∈ J} ‖R X²_j(k) + t − X^s_j(n)‖`` (every joint of the rig;
   monotone, steps (1,1), (1,0), (0,1), the non-diagonal ones costing ``|J| · first_pass_w_c1``
   so that no single pose holds the path; every second-take frame on the path, free start and
   end in the suit);
3. refits the alignment on the DTW's pairs and runs the DTW again;
4. turns the path into ``τ_oracle(k)``: the mean suit frame paired with ``k``, smoothed by the
   matching's 9-frame moving average and made non-decreasing.

It knows the truth, so it is evaluation code, never part of the method. Its figures
(:func:`oracle_agreement`) are ``|τ(k) − τ_oracle(k)|`` in frames at the matching rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from matching.alignment import Rigid, rigid_fit
from matching.features import joint_features
from matching.invariant import dtw_rows, invariant_map
from matching.params import MatchParams
from matching.timemap import smooth_monotone

#: DTW rounds after the first alignment (each refits the alignment on the previous map).
ROUNDS = 2


def _dtw(a: np.ndarray, suit: np.ndarray, lam: float, width: int) -> np.ndarray:
    cost = np.zeros((a.shape[0], suit.shape[0]))
    for j in range(suit.shape[1]):
        d = cdist(np.nan_to_num(a[:, j], nan=0.0), np.nan_to_num(suit[:, j], nan=0.0))
        miss = np.isnan(a[:, j, 0])[:, None] | np.isnan(suit[:, j, 0])[None, :]
        cost += np.where(miss, 0.0, d)
    return smooth_monotone(dtw_rows(cost, step_cost=lam), width)


def oracle_map(suit: np.ndarray, second: np.ndarray, up: int = 2, start: Rigid | None = None,
               params: MatchParams | None = None) -> np.ndarray:
    """``τ_oracle``: ``(K,)`` fractional suit row of every second-take row (both ``(N, J, 3)`` mm at one rate).

    ``start`` is the matching's alignment, ``second ≈ R suit + t`` (a :class:`~matching.alignment.Rigid`).
    """
    P = MatchParams.default() if params is None else params
    J = suit.shape[1]
    lam = J * P.first_pass_w_c1
    width = int(P.smooth_frames)
    if start is None:
        ss, _ = joint_features(suit)
        ks, _ = joint_features(second)
        tau = invariant_map(second, suit, ks, ss, up=up, w_d=P.w_d, w_v=P.w_v, step_cost=lam)
    else:
        tau = _dtw(start.to_suit(second), suit, lam, width)
    for _ in range(ROUNDS):
        fit = rigid_fit(second, suit, tau, up)  # suit ≈ R second + t
        tau = _dtw(fit.to_kimono(second), suit, lam, width)
    return tau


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
        Fraction of the other frames that the matching flagged.
    """

    median_frames: float
    p95_frames: float
    far_fraction: float
    far_flagged: float
    near_flagged: float

    def as_dict(self) -> dict[str, float]:
        """Plain numbers for JSON."""
        return {"median_frames": self.median_frames, "p95_frames": self.p95_frames,
                "far_fraction": self.far_fraction, "far_flagged": self.far_flagged,
                "near_flagged": self.near_flagged}


def oracle_agreement(tau: np.ndarray, tau_oracle: np.ndarray, flagged: np.ndarray, rate: float,
                     far_s: float = 0.5) -> OracleAgreement:
    """Compare a time map with the oracle's (both suit frames at the matching rate ``rate``, per second-take frame)."""
    d = np.abs(np.asarray(tau, float) - np.asarray(tau_oracle, float))
    far = d > far_s * rate
    fl = np.asarray(flagged, bool)
    return OracleAgreement(float(np.median(d)), float(np.percentile(d, 95)), float(far.mean()),
                           float(fl[far].mean()) if far.any() else float("nan"),
                           float(fl[~far].mean()) if (~far).any() else float("nan"))


def correspondence_agreement(corr: "Correspondence", suit: "Take", second: "Take") -> OracleAgreement:  # noqa: F821
    """``match_oracle`` of ``evaluate``: the correspondence of ``suit`` and ``second`` (every joint; the
    kimono take is ``second`` with its hidden joints removed) against the whole-body oracle, both
    at the matching rate ``corr.match_fps``; the oracle starts from the correspondence's alignment."""
    rate = float(corr.match_fps)
    s_m = suit if abs(suit.fps - rate) < 1e-9 else suit.resample(rate)
    k_m = second if abs(second.fps - rate) < 1e-9 else second.resample(rate)
    k_own = k_m.frames * (second.fps / rate)  # the second take's frame numbers of the matching-rate frames
    tau = corr.suit_time(k_own) * (rate / corr.fps)
    start = Rigid(float(corr.yaw_deg), np.asarray(corr.offset_mm, float), "xyz".index(corr.up_axis))
    tau_oracle = oracle_map(s_m.positions, k_m.positions, up=start.up, start=start) + s_m.first_frame
    return oracle_agreement(tau, tau_oracle, corr.flagged(k_own), rate)
