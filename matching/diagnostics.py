"""Time-map diagnostics: a confidence for every kimono frame and flags where the map is doubtful.

All on the matching rate's frames, after the rigid alignment, with the pose distance
``d(a, b) = mean_j ‖a_j - b_j‖`` (mm, over the visible joints; missing samples interpolated in
time for this purpose). ``s(c)`` is the dense map's suit time of kimono frame ``c``;
``W = 0.5 s`` at the matching rate (the issue's time scale, the only constant here).

* **confidence**: ``1 - d(c, s(c)) / d_else(c)``, where ``d_else(c) = min_{|n - s(c)| > W}
  d(kimono c, suit n)`` is the best fit of the kimono frame to any suit moment more than
  0.5 s away. 1: the matched moment fits and nothing far away does; 0 or below: some other
  moment fits as well or better.
* the **residual scale** ``ρ = median_c d(c, s(c))``: how well the two performances agree where
  the map holds. Movements smaller than ``ρ`` are ones the map could not follow anyway.
* **drift** over a window of ``W`` frames from ``c``: ``Δk(c) = d(k̄₁, k̄₂)`` with ``k̄₁``, ``k̄₂`` the
  mean kimono poses of its first and second half (the averages keep noise out), and ``Δs(c)``
  the same for the matched suit poses ``suit(s(c)) … suit(s(c + W))``.
* **plateau** (:data:`PLATEAU`): ``Δk - ρ > 2 Δs``: over 0.5 s the kimono's visible joints move,
  beyond the residual scale, more than twice as far as the matched suit moments do: the suit
  time is (nearly) frozen while the kimono moves. The factor 2 is the jump's speed ratio below
  (0.5 s skipped in 0.5 s). The frames of such a window where the map itself advances at less
  than half the kimono's pace (``s(c) - s(c - 1) < 1/2`` or ``s(c + 1) - s(c) < 1/2``) are
  flagged: the stall, not the 0.5 s of walking before it that the window also spans.
* **jump** (:data:`JUMP`): over a window of ``W`` kimono frames the suit time advances by more
  than ``2W`` (more than 0.5 s of suit time skipped) and the skipped suit moments move, beyond
  ``ρ``, more than twice as far as the kimono does (``Δs - ρ > 2 Δk``; skipping a longer pause
  of the suit is right, not a jump). Every frame of such a window is flagged.
* **low confidence** (:data:`LOW_CONFIDENCE`): the matched moment fits no better than a typical
  one, ``d(c, s(c)) ≥ median_n d(kimono c, suit n)``: the takes do not show the same thing there
  (two different acts, or an alignment that failed). A negative confidence alone is not flagged:
  in a walk the same step half a cycle or a cycle away fits about as well (on the shared
  ``006_02 → 006_03`` pair it fired on the first 40 frames, where the map is within 0.5 s of the
  whole-body oracle); a better moment elsewhere is what the next flag tests, with the whole
  visible body instead of one frame's distance.
* **disagree** (:data:`DISAGREE`): a second estimate of the map, the posture map of
  :mod:`matching.posture_map` (slope-constrained DTW, pace 1/2 to 2 suit frames per kimono frame,
  over the visible joints seen from the reference joint, in the aligned heading: the placement the
  IK gives the matched suit pose), places the kimono frame
  more than ``W`` (0.5 s) away from ``s(c)``. The MRF compares positions after one rigid alignment
  of the whole take (it follows the place on the floor where the takes cover different ground),
  the posture map compares the reference pose as the IK will use it; where they disagree by more
  than the flags' time scale, the MRF's suit pose is not the best posture the suit take offers,
  and the map is doubtful as an IK prior. The estimate follows time by construction (a DTW with
  no slope bound held one suit moment for the whole dance take, so the flag compared the MRF's
  map with one pose); where one take stands still while the other moves, it crosses the stretch
  at half pace and the flag may fire there. Figures against the whole-body oracle (slope-
  constrained too): ``scripts/bench_matching.py --case pairs`` and the README.

Measured in session 8 and not adopted (five shared pairs, walk / sword / dance / dribble; the slow
walk has no far frame; "far" = more than 0.5 s off the whole-body oracle, % of far frames flagged /
% of the other frames flagged, the plateau, jump and low-confidence flags as shipped, unmatched
frames counted among the others): shipped 91.7 / 0.6, 100 / 8.9, 99.0 / 37.2, 15.8 / 0.9 %.

* the posture map on every frame instead of every :data:`~matching.invariant.STEP`-th: 94.6 / 1.6,
  100 / 5.4, 99.5 / 36.4, 21.1 / 0.9;
* disagree only where the MRF's posture distance also exceeds the posture map's by more than half
  its median ``ρ``: far flagged 17 / 38 / 3 / 13 %; that margin alone: 17 / 38 / 3 / 61 %, others
  0 / 0 / 25 / 0.4 %;
* half the time scale (0.25 s) for the disagreement: far flagged 97 / 100 / 100 / 100 %, others
  22.5 / 33.9 / 65.4 / 4.0 %.

On the dance the MRF's map has the lowest mean posture distance of the visible joints of the three
maps (354 mm, the posture map 369, the oracle 378): the visible joints cannot tell which of them the
hidden joints follow there, so no rule on them separates its far frames from the others. On the
dribble the far frames (kimono frames 22-58 at 59.94 fps) are where the MRF runs ahead to where the
suit actor stood: after the one rigid fit the two takes start about 900 mm apart for every suit frame
(they cover different ground), and the position term pulls the map towards the suit moments nearer
the kimono's place; the reconstruction's error there is the take's average (21-23 mm), so the
map's error costs the IK little.

Measured in session 9 (same pairs and definitions; not adopted):

* **The dribble's start is not visible.** The first pass (:mod:`matching.timemap`) already runs
  ahead there (kimono frame 30 at suit 117, the oracle at 78), with ``w_d`` at 0.3 or 0.1 the far
  share stays at 12.2 / 11.8 % (walk 44.8 / 90.4 mm), and the posture map, which ignores the place
  on the floor, agrees with the MRF within 0.5 s on those frames. Both visible estimates pick the
  same moments, so no rule on the visible joints can flag them.
* **Plateau and jump without the residual scale.** On the sword the map holds suit frame 44 for
  kimono frames 0-75, skips 400 suit frames (6.7 s) in 10 and holds the suit's last frame from
  kimono frame 215 to the end; neither rule fires, since ``ρ`` = 289 mm there (the takes do not
  repeat one choreography) exceeds every 0.5 s drift (median ``Δk`` 102 mm). The disagree flag
  covers all three. Dropping ``ρ`` from the plateau rule (or replacing it by the 5th, 10th or 25th
  percentile of ``Δk``) flags 72.5 % of the sword, 48-61 % of the dance and 11-13 % of the walk as
  plateaus, among them 98 / 58 % of the sword's and the dance's frames near the oracle (the oracle
  crawls there too). Judging a jump by the suit's own motion over the skipped frames (the sum of
  its 0.5 s drifts) instead of the two ends' difference flags the sword's skip (22.7 % of its
  frames) but also 9.6 % of the walk's frames near the oracle (its map skips 130 suit frames at
  kimono frame 85 and creeps at a fifth of the pace for 7.5 s, the map the IK does best with).
  Either would move the "others flagged" share past 5 % on a pair where it holds today.
* **No map is the lever.** With the time map replaced, frame by frame, by the suit moment whose
  placed pose fits the *hidden* joints best (the copy table's minimum, median-filtered over 9
  frames, an oracle no method can have), default ``evaluate`` gives 39.98 / 36.48 / 79.21 / 19.95
  / 11.77 mm (walk / sword / dance / dribble / slow walk; the MRF's map 42.34 / 37.84 / 68.57 /
  20.52 / 13.01): the hidden joints' remaining error is not in the matching.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from .invariant import filled
from .posture_map import posture_map_noted

PLATEAU = 1
JUMP = 2
LOW_CONFIDENCE = 4
DISAGREE = 8
FLAG_NAMES = {PLATEAU: "plateau", JUMP: "jump", LOW_CONFIDENCE: "low_confidence", DISAGREE: "disagree"}
#: Suit frames per row of the confidence's table (:func:`_else_distance`).
SUIT_STEP = 4
#: The time scale of the flags (s): a stall or skip shorter than this is not flagged.
WINDOW_S = 0.5


@dataclass(frozen=True)
class Diagnostics:
    """Per kimono frame (matching rate): ``confidence``, ``flags`` (bit set) and the scale ``rho_mm``;
    ``notes``: one line per way the diagnostics themselves are weaker than usual (e.g. the
    posture map's unconstrained fallback, :func:`matching.posture_map.posture_map_noted`)."""

    confidence: np.ndarray
    flags: np.ndarray
    rho_mm: float
    notes: tuple[str, ...] = ()


def flag_ranges(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` index ranges of the runs of ``True`` in ``mask``."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(d[::2], d[1::2])]


def _at(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``x`` ``(N, J, 3)`` linearly interpolated at fractional rows ``t`` (clamped)."""
    t = np.clip(np.asarray(t, float), 0, x.shape[0] - 1)
    lo = np.floor(t).astype(np.int64).clip(0, x.shape[0] - 1)
    hi = np.minimum(lo + 1, x.shape[0] - 1)
    f = (t - lo)[..., None, None]
    return x[lo] * (1 - f) + x[hi] * f


def pose_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``d(a, b) = mean_j ‖a_j - b_j‖`` over the last two axes (``(..., J, 3)``)."""
    return np.linalg.norm(a - b, axis=-1).mean(axis=-1)


def _drift(x: np.ndarray, W: int) -> np.ndarray:
    """How far the pose moves over the window ``i … i + W``: ``d(mean of the first half, mean of the second half)``.

    Averaging each half keeps measurement noise out (a still pose drifts by about noise/√(W/2)).
    """
    n = x.shape[0]
    h = max(1, W // 2)
    cs = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
    i = np.arange(n)
    m = np.minimum(i + h, n)
    e = np.minimum(i + 2 * h, n)
    first = (cs[m] - cs[i]) / np.maximum(m - i, 1)[:, None, None]
    second = np.where((e > m)[:, None, None], (cs[e] - cs[m]) / np.maximum(e - m, 1)[:, None, None], first)
    return pose_distance(first, second)


def _else_distance(suit: np.ndarray, kim: np.ndarray, s: np.ndarray, W: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``d_else(c)``, its suit row (suit rows within ``W`` of ``s(c)`` excluded) and ``median_n d(c, n)``.

    Both run over every :data:`SUIT_STEP`-th suit frame (15 fps at 59.94 fps): the table is
    ``Nc × Nm`` and the dearest part of the diagnostics on long takes (10,000 frames: 10⁸ pairs),
    and a quarter of it places the best moment elsewhere to within 2 frames, far inside ``W``.
    """
    rows = np.arange(0, suit.shape[0], SUIT_STEP)
    sub = suit[rows]
    nm, J = sub.shape[0], sub.shape[1]
    best = np.full(kim.shape[0], np.inf)
    arg = np.zeros(kim.shape[0], np.int64)
    typical = np.zeros(kim.shape[0])
    chunk = max(1, 4_000_000 // max(nm, 1))
    for a in range(0, kim.shape[0], chunk):
        b = min(a + chunk, kim.shape[0])
        d = np.zeros((b - a, nm))
        for j in range(J):
            d += cdist(kim[a:b, j], sub[:, j])
        d /= J
        typical[a:b] = np.median(d, axis=1)
        d[np.abs(rows[None, :] - s[a:b, None]) <= W] = np.inf
        i = d.argmin(axis=1)
        arg[a:b] = rows[i]
        best[a:b] = d[np.arange(b - a), i]
    return best, arg, typical


def slow_frames(tau: np.ndarray) -> np.ndarray:
    """``(N,)`` bool: frames where the map ``τ`` (suit frames per kimono frame) advances by less than half
    a suit frame, ``τ(k) − τ(k − 1) < 1/2`` or ``τ(k + 1) − τ(k) < 1/2``: the suit time stands
    (nearly) still there. The plateau flag keeps only these frames of a plateau window; the
    evaluation's oracle uses the same rule for its own holds."""
    t = np.asarray(tau, float)
    slow = np.zeros(t.shape, bool)
    if t.size > 1:
        step = np.diff(t)
        slow[1:] |= step < 0.5
        slow[:-1] |= step < 0.5
    return slow


def diagnose(suit: np.ndarray, kimono_aligned: np.ndarray, kimono_to_suit: np.ndarray, rate: float,
             up: int = 2, reference: int | None = None) -> Diagnostics:
    """Confidence and flags of the dense map ``kimono_to_suit`` (crop rows at ``rate``; see the module);
    ``reference`` is the column of the reference joint (the head; ``None``: the joints' mean)."""
    suit = filled(suit)
    kim = filled(kimono_aligned)
    s = np.asarray(kimono_to_suit, float)
    nc = kim.shape[0]
    W = max(1, int(round(WINDOW_S * rate)))
    matched = _at(suit, s)
    d_map = pose_distance(kim, matched)
    rho = float(np.median(d_map))
    d_else, _, typical = _else_distance(suit, kim, s, W)
    with np.errstate(divide="ignore", invalid="ignore"):
        conf = np.where(np.isfinite(d_else), 1.0 - d_map / np.maximum(d_else, 1e-9), 1.0)
    flags = np.zeros(nc, np.uint8)

    dk = _drift(kim, W)
    ds = _drift(matched, W)  # the matched suit moments s(c) ... s(c + W), sampled at the kimono frames
    last = np.minimum(np.arange(nc) + W, nc - 1)
    advance = s[last] - s
    plateau = dk - rho > 2 * ds
    jump = (advance > 2 * W) & (ds - rho > 2 * dk)
    slow = slow_frames(s)
    for mask, bit, keep in ((plateau, PLATEAU, slow), (jump, JUMP, np.ones(nc, bool))):
        hit = np.zeros(nc, bool)
        for c in np.flatnonzero(mask):
            hit[c:last[c] + 1] = True
        flags[hit & keep] |= bit
    flags[d_map >= typical] |= LOW_CONFIDENCE
    pm, note = posture_map_noted(kim, suit, reference)
    flags[np.abs(pm - s) > W] |= DISAGREE
    return Diagnostics(conf, flags, rho, (note,) if note else ())
