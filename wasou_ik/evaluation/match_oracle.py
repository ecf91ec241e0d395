"""The matching oracle: a whole-body time map from the hidden truth, to judge the matching by.

In an evaluation the second take carries every joint, so the time map can be computed from the
whole body instead of the visible joints alone. For second-take frame ``k`` and suit frame ``n``
(both at the matching rate) the oracle

1. scores every pair by the **posture distance** on *all* joints of the rig, placed as the IK
   places the matched suit pose (paper §7.1, :mod:`wasou_ik.ik.reference`): turned by the
   matching's yaw and translated so that the reference joints (the head) coincide,
   ``C(k, n) = (1/J) Σ_j ‖(x_j(k) − x_ref(k)) − R_z(ψ)(s_j(n) − s_ref(n))‖`` (mm,
   :func:`matching.posture_map.posture_distance`);
2. runs the slope-constrained DTW :func:`matching.invariant.dtw_slope` through ``C`` (Itakura's
   local constraint: one suit frame per second-take frame, steps of 0, 1 or 2 suit frames, never
   two 0-steps in a row, so the map advances by between 1/2 and 2 suit frames per frame; free start
   and end in the suit; every second-take frame on the path):
   ``τ = argmin_τ Σ_k C(k, τ(k))`` over the maps that follow time at a pace in [1/2, 2];
3. smooths the path by the matching's 9-frame moving average and makes it non-decreasing:
   ``τ_oracle(k)``;
4. marks the second-take frames that have **no counterpart**: the oracle's own fit
   ``f(k) = C(k, τ_oracle(k))`` is an outlier of the pair, above ``median + 3 · 1.4826 · MAD`` of
   ``f`` over the take (the textbook outlier rule), and either worse than the second take's own
   change over 0.5 s (``f(k) > max(d(k, k − W), d(k, k + W))``, the same distance, ``W`` = 0.5 s: a
   match worse than being 0.5 s off would be), or where the path holds one suit moment (it
   advances by less than half a suit frame per frame, the plateau rule of
   :mod:`matching.diagnostics`) while the second take moves on. No tuned value: the 0.5 s and the
   1/2 are the issue's, the outlier rule the textbook one.

**Why a slope-constrained DTW** (Sakoe & Chiba 1978, Itakura 1975; the textbook remedy for
pathological warps). Until session 6 step 2 was a DTW with steps (1, 0), (0, 1), (1, 1) and no
step cost. On the shared walk, sword and dance pairs it held one suit moment on 89-99 % of the
frames (span of the suit take 14, 1.6 and 12 %) while the second take moved 4-8 mm per frame
relative to the head: one near-neutral suit pose fits a different-looking performance better on
average than following it does (the mean-pose effect), so that "oracle" was a best single prior
pose, not a time map, and "0.5 s off the oracle" measured agreement with that pose. A step cost
(1 or 4 times the median per-frame change) still parked; 16 times moved but fitted worse. The
local slope bound removes holding from the admissible maps instead of pricing it. The bounds
[1/2, 2] are Itakura's and not tuned on the pairs: the issue's generated pairs run at 0.8-1.2
(±20 % warps; a 120 fps take against a 60 fps one is resampled to the matching rate first, so
its pace is 1 too), the shared pairs' matched maps run at 0.8-1.0 over the take (dribble, slow walk)
and their two takes differ in length by at most a factor 1.45 (sword 749 / 516 frames). A hold
of the suit longer than two frames (one take standing still while the other moves) is then not
representable: the oracle crosses such a stretch at half pace.

**Which oracle** (``PLACEMENTS``; ``scripts/bench_matching.py --case pairs`` prints the evidence):
among maps that follow time (all candidates use the slope constraint, so none can win by parking
on a mean pose), the one whose placed suit poses fit the hidden joints best, judged by the **copy
error** (:func:`copy_error`: mean error on the hidden joints of the suit pose at the map's time,
placed as in step 1; the copy baseline of ``evaluate``). Of three whole-body costs

* ``"world"``, positions after the matching's one rigid fit (yaw and offset): the takes cover
  different ground, and it follows the place on the floor;
* ``"shape"``, :mod:`matching.shape_map` (a best turn and shift per frame pair, RMS): a turn per
  frame pair is not one the IK makes;
* ``"head"``, step 1;

``"head"`` has the lowest copy error on all five shared pairs (walk 130, sword 163, dance 211,
dribble 57, slow walk 39 mm; world 135/172/230/82/54, shape 135/185/239/59/39) and is the oracle.
Adding the head-relative joint velocities to ``C`` (``C + T · (1/J) Σ_j ‖v_j(k) − R v_j(n)‖``, ``T``
= 0.25 or 0.5 s) was measured and rejected: copy error 135/172/217/56/40 mm at 0.25 s, worse on
four of five pairs. Against the unconstrained DTW the constrained oracle fits the whole body
worse by construction (walk 141 vs 101 mm of posture distance): that is the price of following
time, and on the walk and the dance the matching's own map, which holds for long stretches, has a
lower copy error than any map that follows time (walk 104 vs 130, dance 214 vs 211; README).

**Where the oracle crawls.** A hold is not admissible, but the slowest pace is: where the
whole-body cost would rather park, the constrained map advances at exactly 1/2 suit frame per
frame. :func:`held_runs` (the plateau rule: less than half a frame per frame for more than 0.5 s)
counts such a crawl (its 9-frame average of 0/1 steps alternates 4/9, 5/9), and
:func:`slowest_pace` marks it directly: a 0.5 s window over which the map advances within one suit
frame of the slowest pace. ``OracleAgreement.oracle_held_fraction``, ``oracle_slowest_fraction``
and ``oracle_span_fraction`` report it beside every agreement figure.

It knows the truth, so it is evaluation code, never part of the method. Its figures
(:func:`oracle_agreement`) are ``|τ − τ_oracle|`` in frames at the matching rate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from matching.alignment import turn
from matching.diagnostics import flag_ranges, slow_frames
from matching.invariant import SLOPE_MIN, dtw_rows, dtw_slope
from matching.posture_map import mean_distance, posture_distance, relative
from matching.rate import PAPER_RATE
from matching.invariant import filled
from matching.shape_map import shape_distance, shape_pairs
from matching.timemap import smooth_monotone

#: Width of the oracle's moving average (the matching's ``smooth_frames``).
SMOOTH_FRAMES = 9
#: The time scale of "far" (s): the issue's 0.5 s.
FAR_S = 0.5
#: Outlier rule of step 4: median + OUTLIER_MADS · MAD_SIGMA · MAD.
OUTLIER_MADS = 3.0
MAD_SIGMA = 1.4826
#: The candidate oracles (module docstring); the first is the oracle.
PLACEMENTS = ("head", "world", "shape")
#: A map within this many frames of the oracle is right (the issue's hard-pair tolerance): the
#: copy error's spread over it is the noise of "as good as the oracle".
RIGHT_FRAMES = 2


@dataclass(frozen=True)
class Placement:
    """How a suit frame is put onto a second-take frame: ``yaw_deg`` about axis ``up``, then
    ``offset_mm`` (``"world"``) or the ``reference`` joints put together (``"head"``), or a best
    turn and shift per frame pair (``"shape"``)."""

    kind: str = "head"
    up: int = 2
    yaw_deg: float = 0.0
    offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    reference: int = 0

    def table(self, suit: np.ndarray, second: np.ndarray) -> np.ndarray:
        """``(K, N)`` distance (mm) of every second-take frame to every placed suit frame, all joints."""
        s, k = filled(suit), filled(second)
        if self.kind == "shape":
            return shape_distance(k, s, self.up)
        st = turn(s, self.yaw_deg, self.up)
        if self.kind == "world":
            return mean_distance(k, st + np.asarray(self.offset_mm, float))
        if self.kind == "head":
            return posture_distance(k, st, self.reference)
        raise ValueError(f"placement must be one of {PLACEMENTS}, got {self.kind!r}")

    def own_change(self, second: np.ndarray, w: int) -> np.ndarray:
        """``(K,)`` the second take's own change over ``w`` frames, ``max(d(k, k − w), d(k, k + w))``."""
        k = filled(second)
        n = np.arange(k.shape[0])
        fwd, back = k[np.minimum(n + w, n[-1])], k[np.maximum(n - w, 0)]
        if self.kind == "shape":
            return np.maximum(shape_pairs(k, fwd, self.up), shape_pairs(k, back, self.up))
        if self.kind == "world":
            d = lambda a, b: np.linalg.norm(a - b, axis=-1).mean(axis=-1)  # noqa: E731
        else:
            d = lambda a, b: np.linalg.norm(relative(a, self.reference) - relative(b, self.reference),  # noqa: E731
                                            axis=-1).mean(axis=-1)
        return np.maximum(d(k, fwd), d(k, back))


@dataclass(frozen=True)
class OracleMap:
    """``tau`` ``(K,)`` fractional suit row of every second-take row; ``fit_mm`` ``(K,)`` the whole-body shape
    distance there; ``unmatched`` ``(K,)`` bool, frames without a counterpart; ``cost`` the ``(K, N)`` table;
    ``held`` ``(K,)`` bool, frames where the oracle holds one suit moment for more than 0.5 s (:func:`held_runs`);
    ``note`` why the oracle is weaker than the module says (``""``: it is not): no map at a pace in
    [1/2, 2] exists, and the unconstrained DTW stands in."""

    tau: np.ndarray
    fit_mm: np.ndarray
    unmatched: np.ndarray
    cost: np.ndarray
    held: np.ndarray | None = None
    note: str = ""

    def fit_at(self, tau: np.ndarray) -> np.ndarray:
        """Whole-body shape distance of every second-take frame to the suit frame nearest ``tau`` (rows)."""
        i = np.clip(np.rint(np.asarray(tau, float)).astype(np.int64), 0, self.cost.shape[1] - 1)
        return self.cost[np.arange(self.cost.shape[0]), i]


def oracle(suit: np.ndarray, second: np.ndarray, up: int = 2, rate: float = PAPER_RATE,
           placement: Placement | None = None) -> OracleMap:
    """The whole-body oracle (see the module) of ``second`` ``(K, J, 3)`` against ``suit`` ``(N, J, 3)``, mm, one rate;
    ``placement`` default: ``"head"`` with joint 0 as the reference, no turn, about ``up``."""
    pl = Placement(up=up) if placement is None else placement
    cost = pl.table(suit, second)
    note = ""
    try:
        path = dtw_slope(cost)
    except ValueError as exc:  # the second take is more than twice as long as the suit take
        note = (f"{exc}; no map at a pace in [1/2, 2] exists, the oracle is the unconstrained DTW (it may hold "
                "one suit moment, so its far figures say less)")
        path = dtw_rows(cost)
    tau = smooth_monotone(path, SMOOTH_FRAMES)
    i = np.clip(np.rint(tau).astype(np.int64), 0, cost.shape[1] - 1)
    fit = cost[np.arange(cost.shape[0]), i]
    med = float(np.median(fit))
    mad = float(np.median(np.abs(fit - med)))
    change = pl.own_change(second, max(1, int(round(FAR_S * rate))))
    held = slow_frames(tau)  # the path holds a suit moment: less than half a frame per frame
    unmatched = (fit > med + OUTLIER_MADS * MAD_SIGMA * mad) & ((fit > change) | held)
    return OracleMap(tau, fit, unmatched, cost, held_runs(tau, rate), note)


def held_runs(tau: np.ndarray, rate: float, far_s: float = FAR_S) -> np.ndarray:
    """``(K,)`` bool: frames in a run of more than ``far_s · rate`` frames over which the map ``tau``
    (suit rows per second-take row) advances by less than half a suit frame per frame.

    A frame ``k`` is slow when ``τ(k) − τ(k − 1) < 1/2`` or ``τ(k + 1) − τ(k) < 1/2`` (the oracle's
    and the plateau flag's rule); a run of slow frames longer than ``W = far_s · rate`` is a hold:
    the suit time stands still for more than 0.5 s."""
    t = np.asarray(tau, float)
    slow = slow_frames(t)
    W = max(1, int(round(far_s * rate)))
    out = np.zeros(t.shape, bool)
    for a, b in flag_ranges(slow):
        if b - a > W:
            out[a:b] = True
    return out


def slowest_pace(tau: np.ndarray, rate: float, far_s: float = FAR_S) -> np.ndarray:
    """``(K,)`` bool: frames in a window of ``W = far_s · rate`` frames over which ``tau`` advances by at
    most ``W · SLOPE_MIN + 1`` suit frames: within one frame of the slowest pace :func:`dtw_slope`
    admits (1/2 frame per frame), or slower (a held map is marked too)."""
    t = np.asarray(tau, float)
    W = max(1, int(round(far_s * rate)))
    out = np.zeros(t.shape, bool)
    if t.size <= W:
        return out
    slow = (t[W:] - t[:-W]) <= W * SLOPE_MIN + 1.0
    for a in np.flatnonzero(slow):
        out[a:a + W + 1] = True
    return out


def oracle_map(suit: np.ndarray, second: np.ndarray, up: int = 2, placement: Placement | None = None) -> np.ndarray:
    """``τ_oracle``: ``(K,)`` fractional suit row of every second-take row (both ``(N, J, 3)`` mm at one rate)."""
    return oracle(suit, second, up, placement=placement).tau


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
        than the oracle's (the oracle's distance, mm): about 0 when the two maps are equally good.
    copy_mm, oracle_copy_mm:
        Mean copy error (:func:`copy_error`, hidden joints, mm) of the map and of the oracle's map
        (``nan`` when not measured): an oracle worth the name has the smaller one.
    worse_fraction:
        Fraction of frames that are far *and* whose copy error exceeds the oracle's by more than
        the oracle's own spread within ±2 frames (a map within 2 frames is right, so a pose that
        fits the hidden joints as well is as good as the oracle's: a step a gait cycle away in a
        walk). ``nan`` when not measured.
    worse_flagged, not_worse_flagged:
        Share of those frames flagged, and of the others (neither far-and-worse nor unmatched).
    oracle_held_fraction:
        Share of the second take's frames on which the oracle itself holds one suit moment for more
        than 0.5 s (:func:`held_runs`; ``nan`` when not measured). Near 1 the oracle is a single
        prior pose, not a time map, and the far figures above say little about the matching.
    oracle_span_fraction:
        ``(max τ_oracle − min τ_oracle) / (N − 1)``: the share of the suit take the oracle's map spans.
    oracle_slowest_fraction:
        Share of the frames on which the oracle runs at its slowest admissible pace for 0.5 s
        (:func:`slowest_pace`): where the whole-body fit would rather hold one suit moment.
    note:
        :attr:`OracleMap.note` of the oracle these figures compare with (``""``: none).
    """

    median_frames: float
    p95_frames: float
    far_fraction: float
    far_flagged: float
    near_flagged: float
    unmatched_fraction: float = 0.0
    unmatched_flagged: float = float("nan")
    excess_mm: float = 0.0
    copy_mm: float = float("nan")
    oracle_copy_mm: float = float("nan")
    worse_fraction: float = float("nan")
    worse_flagged: float = float("nan")
    not_worse_flagged: float = float("nan")
    oracle_held_fraction: float = float("nan")
    oracle_span_fraction: float = float("nan")
    oracle_slowest_fraction: float = float("nan")
    note: str = ""

    def as_dict(self) -> dict[str, float | str]:
        """Plain numbers for JSON (and the note, ``""`` when there is none)."""
        return {"median_frames": self.median_frames, "p95_frames": self.p95_frames,
                "far_fraction": self.far_fraction, "far_flagged": self.far_flagged,
                "near_flagged": self.near_flagged, "unmatched_fraction": self.unmatched_fraction,
                "unmatched_flagged": self.unmatched_flagged, "excess_mm": self.excess_mm,
                "copy_mm": self.copy_mm, "oracle_copy_mm": self.oracle_copy_mm,
                "worse_fraction": self.worse_fraction, "worse_flagged": self.worse_flagged,
                "not_worse_flagged": self.not_worse_flagged, "oracle_held_fraction": self.oracle_held_fraction,
                "oracle_span_fraction": self.oracle_span_fraction,
                "oracle_slowest_fraction": self.oracle_slowest_fraction, "note": self.note}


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


def _at(table: np.ndarray, tau: np.ndarray) -> np.ndarray:
    i = np.clip(np.rint(np.asarray(tau, float)).astype(np.int64), 0, table.shape[1] - 1)
    return table[np.arange(table.shape[0]), i]


def copy_table(suit: np.ndarray, second: np.ndarray, hidden: np.ndarray, placement: Placement) -> np.ndarray:
    """``(K, N)`` mean error (mm) on the ``hidden`` joints (indices) of every suit frame placed on every
    second-take frame as the IK places its reference pose: turned by ``placement.yaw_deg``, the
    reference joints put together (the copy baseline of ``evaluate``)."""
    st = turn(filled(suit), placement.yaw_deg, placement.up)
    hid = np.asarray(hidden, np.int64)
    return mean_distance(relative(filled(second), placement.reference)[:, hid], relative(st, placement.reference)[:, hid])


def copy_error(suit: np.ndarray, second: np.ndarray, tau: np.ndarray, hidden: np.ndarray,
               placement: Placement) -> np.ndarray:
    """``(K,)`` copy error (mm) of the map ``tau`` (suit rows, nearest frame): :func:`copy_table` along it."""
    return _at(copy_table(suit, second, hidden, placement), tau)


def agreement(tau: np.ndarray, orc: OracleMap, flagged: np.ndarray, rate: float,
              copy: np.ndarray | None = None) -> OracleAgreement:
    """:func:`oracle_agreement` of the map ``tau`` (suit rows of the oracle's table) against ``orc``; with
    ``copy`` (:func:`copy_table`) also the copy errors and the far-and-worse share."""
    excess = float(np.median(orc.fit_at(tau) - orc.fit_mm))
    a = oracle_agreement(tau, orc.tau, flagged, rate, unmatched=orc.unmatched, excess_mm=excess)
    held = held_runs(orc.tau, rate) if orc.held is None else orc.held
    n = orc.cost.shape[1]
    a = replace(a, note=orc.note, oracle_held_fraction=float(held.mean()) if held.size else float("nan"),
                oracle_slowest_fraction=float(slowest_pace(orc.tau, rate).mean()) if orc.tau.size else float("nan"),
                oracle_span_fraction=float((orc.tau.max() - orc.tau.min()) / (n - 1)) if n > 1 and orc.tau.size else float("nan"))
    if copy is None:
        return a
    e_map, e_orc = _at(copy, tau), _at(copy, orc.tau)
    spread = np.max([_at(copy, orc.tau + d) for d in range(-RIGHT_FRAMES, RIGHT_FRAMES + 1)], axis=0) - e_orc
    far = np.abs(np.asarray(tau, float) - orc.tau) > FAR_S * rate
    worse = far & (e_map - e_orc > spread)
    fl = np.asarray(flagged, bool)
    return replace(a, copy_mm=float(e_map.mean()), oracle_copy_mm=float(e_orc.mean()),
                   worse_fraction=float(worse.mean()), worse_flagged=_share(fl, worse),
                   not_worse_flagged=_share(fl, ~worse & ~orc.unmatched))


def correspondence_agreement(corr: "Correspondence", suit: "Take", second: "Take") -> OracleAgreement:  # noqa: F821
    """``match_oracle`` of ``evaluate``: the correspondence of ``suit`` and ``second`` (every joint; the
    kimono take is ``second`` with its hidden joints removed) against the whole-body oracle, both
    at the matching rate ``corr.match_fps``."""
    rate = float(corr.match_fps)
    s_m = suit if abs(suit.fps - rate) < 1e-9 else suit.resample(rate)
    k_m = second if abs(second.fps - rate) < 1e-9 else second.resample(rate)
    k_own = k_m.frames * (second.fps / rate)  # the second take's frame numbers of the matching-rate frames
    tau = corr.suit_time(k_own) * (rate / corr.fps) - s_m.first_frame
    pl = placement_of(corr, tuple(suit.joints))
    orc = oracle(s_m.positions, k_m.positions, rate=rate, placement=pl)
    hidden = np.array([i for i, j in enumerate(suit.joints) if j not in corr.joints])
    copy = copy_table(s_m.positions, k_m.positions, hidden, pl) if hidden.size else None
    return agreement(tau, orc, corr.flagged(k_own), rate, copy)


def placement_of(corr: "Correspondence", joints: tuple[str, ...], kind: str = "head") -> Placement:  # noqa: F821
    """The IK's placement of the matched suit pose for ``corr`` on takes with ``joints``: its yaw and
    offset, and its reference joint (the matching's ``reference``; else its first joint)."""
    ref = corr.params.reference or corr.joints[0]
    return Placement(kind, "xyz".index(corr.up_axis), float(corr.yaw_deg),
                     tuple(float(v) for v in np.asarray(corr.offset_mm, float)), joints.index(ref))
