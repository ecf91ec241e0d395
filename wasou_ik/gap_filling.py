"""Gap filling of the kimono take's visible joints (before the IK).

Sleeves and props hide the wrist markers for a while; a visible joint then has *gaps*: runs of
missing samples. A gap is filled in one of two ways, chosen by its length ``L`` (frames at the
take's rate) against the limits of :class:`GapLimits`:

* **spline** (``L ≤ spline_max_frames``, interior gaps only): an interpolant ``S`` through the
  ``SPLINE_CONTEXT`` nearest measured samples on each side, ``x(k) = S(k)`` for the missing
  frames ``k``: the one of :data:`INTERPOLANTS` (not-a-knot cubic spline, Akima, monotone PCHIP
  cubic, straight line) with the smallest cross-validated error on gaps of this length of this
  joint in this take (:func:`best_interpolant`, the same cross-validation as the σ below). Two
  fills that copy motion compete with them: given a library (the suit take), the **window
  fill** of :mod:`wasou_ik.window_fill` (the joint's motion in the moments whose other visible
  joints moved most alike, in the suit take and the take itself), and once the matching is
  known the pattern fill below (a fast limb's one-second gap may be better followed by copied
  motion than by any interpolant).
* **pattern** (``spline_max_frames < L ≤ pattern_max_frames``, or a gap at either end of the
  take): the suit's motion of the same joint over the matched suit times (the correspondence
  ``s(k)``), carried by the kimono's reference joint where it is measured,

  .. math::

      P_j(k) = X^c_{re}(k) + T(X^m_j(s(k))) − T(X^m_{re}(s(k)))

  with ``T`` the matching's rigid map of the suit onto the kimono space (turn about the vertical
  and offset: the limb vectors turn with it); else, and for the reference joint itself,
  ``P_j(k) = T(X^m_j(s(k)))``, blended to the gap's edges: the misfit
  ``r(k) = X^c_j(k) − P_j(k)``, measured around the gap, is carried across it by the cubic spline,

  .. math::

      x(k) = P_j(k) + S_r(k),

  so the fill meets the measurement at both edges (position and trend) and follows the suit's
  motion in between; an edge gap takes the misfit of its one edge. Where ``s(k)`` jumps (the
  matching's ``jump`` flag, more than 0.5 s of suit time skipped) ``P_j`` is discontinuous, and
  the pattern's σ, cross-validated on other stretches, would not know it: a gap touching such
  a frame is not offered the pattern (``donor_breaks`` of :func:`fill_gaps`).

Longer gaps, and samples whose donor is missing, stay missing (and the IK solves those frames
without the joint, flagged ``partial``). Nothing is filled silently: the filled samples are
marked in :attr:`wasou_ik.take.Take.filled`, counted per method in :class:`GapFill`, and the
IK reports them (status ``filled``).

**A filled sample is not a measurement: its uncertainty.** Every filled sample gets a σ (mm),
cross-validated on the same take (:func:`fill_sigma_mm`): for a gap of length ``L`` of joint
``j`` filled by method ``M``, up to ``CV_PLACEMENTS`` artificial gaps of the same length are cut
into the joint's *measured* stretches of the take (evenly spread over every possible place,
each with the fill's full context of measured samples on both sides; where the real gap has
another gap or the take's start or end within its fill's reach, the same samples are hidden
around each artificial gap, :func:`gap_surround`, :func:`gap_reach`),
filled by ``M`` exactly as the real gap was, and compared with the samples they hid:

.. math::

    σ_{j,L}(k) = \\sqrt{\\tfrac12 \\left(\\overline{e^2}(k) + \\overline{e^2}(L − 1 − k)\\right)},
    \\qquad k = 0 … L − 1,

the root-mean-square 3-D error at position ``k`` of the gap (made symmetric: both edges are
alike), which grows from the edges to the middle and with ``L``. The method with the smallest
mean ``σ²`` fills the gap, or the **blend** of it with another candidate where that is better
(:func:`best_fill`): every candidate is cross-validated on the same artificial gaps, with
residuals ``r_{m,p}(k) = F_m(k) − x(k)`` on placement ``p``, and the blend
``w F_a + (1 − w) F_b`` of the best ``a`` with each other ``b`` has the weight

.. math::

    w = \\operatorname{clip}_{[0, 1]}\\left(−\\frac{\\sum_p ⟨r_{b,p}, d_p⟩}{\\sum_p ‖d_p‖^2}\\right),
    \\qquad d_p = r_{a,p} − r_{b,p}

(least squares over the placements, :func:`loo_blend`); its σ is that of the residuals
``r_{b,p} + w_{−p} d_p`` with ``w_{−p}`` fitted without placement ``p`` (leave one out, so the
blend's σ is no more optimistic than a single fill's), and the blend replaces the single fill
only when its mean ``σ²`` is smaller. Two fills whose errors are not alike (an interpolant that
cuts the corner of a swing, a copied motion a little out of phase) partly cancel: on uniform
circular motion two copies ``δ`` ahead and behind blend at ``w = ½`` to ``sin(θ/2)`` of either
one's error (``θ = 2πδ/T``). The weight is only trusted where the two fills of the real gap
can both be as good as the cross-validation says: their RMS disagreement over the gap at most
``σ̄_a + σ̄_b`` (each one's RMS σ alone; Minkowski's inequality). Beyond it, one of them is off in
a way the cross-validation never saw (a copied motion across an unflagged break of the time
map: a sword wrist gap blended 0.4 from such a pattern, 1.28 m from the spline, was 430 mm off),
and the gap takes ``F_a`` alone with its own σ (:meth:`FillChoice.trusts`). The
blend is recorded on the gap (:attr:`Gap.blend`). The same inequality checks every fill against
the best cross-validated candidate that takes no part in it (:meth:`FillChoice.runner_up`): with
``D`` their RMS distance over the real gap and ``e_c`` the check's largest RMS error over its
artificial gaps, the fill is at least ``D − e_c`` off if the check is no worse here than there;
where that exceeds the fill's RMS σ, its σ is scaled up to it (:func:`doubted_sigma`; the
factor is :attr:`Gap.doubt`, the count ``doubted_gaps`` in :meth:`GapFill.summary`): a matched
suit motion copied from a stretch the time map got wrong (the dribble's 22-frame ankle gap at
frames 12-34 of seed 4 of ``bench_gaps``: 158 mm RMS off with σ 34 mm, where the cubic spline is
about 9 mm off; σ 85 mm with the check) is then held as loosely as the disagreement says. A
doubted fill also meets a **third opinion**, the best cross-validated fill of a third family
(interpolants, window fill, pattern: each sees different data): where the third and the check
can both be as good as their σ (``D_{ct} ≤ σ̄_c + σ̄_t``) and the fill and the third cannot
(``D_{ft} > σ̄_f + σ̄_t``), the fill is the odd one out, and the check fills the gap alone with
its own σ (:func:`outvoted`, :func:`checked_fill`; :attr:`Gap.outvoted`, ``outvoted_gaps``): that
dribble ankle gap is then filled by the cubic spline, 9 mm off (the window fill, 0.8 mm from the
spline, agreed). Nothing is tuned: the only numbers are the count of placements and
the fewest accepted (``CV_MIN_PLACEMENTS``; with fewer, the samples stay filled but their σ is
NaN and the IK gives them no weight). The IK treats a filled
sample as a soft target with this σ (:mod:`wasou_ik.ik.problem`), not as a measurement, and the
pose model is conditioned on it as a noisy input with this σ (:mod:`wasou_ik.ik.prior_term`).

**Measured in session 9** (``bench_gaps``, rise of the occluded MPJPE in %, seeds 0-4). Where the
dribble's rise is, each joint's dropped truth put back as a measurement (the pose model
conditioned again), on main bf1e31e (18.9 / 4.3 / 5.8 / 28.9 / 17.9): all of them 0.7 / 1.7 /
−0.4 / 1.2 / 2.0; the head alone 7.4 / 3.5 / 1.3 / 18.2 / 16.3; the right wrist alone 17.2 / 4.5 /
6.3 / 28.3 / 16.1. The dribbling wrist's 36-53-frame gaps (108-242 mm off at σ 85-198) are held
about as loosely as a missing wrist already (their σ > 80 mm set to 10⁴ mm: 18.3 / 5.6 / 6.6 /
27.2 / 17.9; those samples dropped: 23.2 / 4.2 / 11.3 / 43.0 / 20.0); what costs is the head, and
several long fills at once: head and right wrist together 3.0 on seed 4 (12.2 and 11.8 alone:
their gaps overlap at frames 45-79), head and left ankle 7.0 on seed 3. The slow walk on main
b9f1e6a (seeds 1 / 2 / 4: 11.1 / 17.3 / 14.5) is its head: the true head 0.9 / 5.1 / 5.9, given to
the pose model only 1.3 / 5.1 / 5.9, to the IK only 3.1 / 7.9 / 9.0 (its fills 20-35 mm off at σ
22-33, honest). Tried and not landed (on b9f1e6a with the third opinion; medians over the five
seeds): the re-orientation of :mod:`wasou_ik.ik.orientation` fed the filled limbs as missing
(every one, σ > 40, σ > 80 mm): dribble 12.9 → 13.8 / 13.5 / 13.0; the filled head held more
loosely by the IK alone (σ × 2 / 4 / 1000, the pose model's conditioning unchanged): slow walk
11.1 → 10.9 / 11.4 / 11.3, dribble 12.9 → 12.7 / 12.5 / 12.5, every filled joint × 2: 11.5 /
12.8; the head filled again after the matching with one more candidate, the matched suit motion
carried by the centroid of the other visible joints: the head gaps' RMS error on the slow walk
21 / 35 / 25 / 17, 11 / 20 → 47 / 28 / 25 / 11, 13 / 25 mm, on the dribble within 4 mm.

**Measured in session 11** (on 0c2db73, whose ``bench_gaps`` medians over seeds 0-4 are dribble
+12.9 % (worst seed +30.7), slow walk +11.1 % (+17.3)). Tried and not landed: a fourth family, the
*cross-joint* (conditional) fill, one more cross-validated candidate of :func:`best_fill` (blend,
doubt and third opinion unchanged): the joint predicted at each frame from the other visible
joints at the same frame, ``P_j(k) = c(k) + W u(k)`` (``c`` the others' centroid, ``u`` their
offsets from it), ``W`` by least squares on the take's own frames where the joint and the others
are present, the misfit carried across the gap by the cubic spline as in :func:`pattern_fill`.
(a) ``W`` restricted to the maps that commute with turns about the vertical (one complex weight
per other joint on the horizontal offsets, a real one on the heights, plus a height offset: no
heading needed): the full take's head fitted in-sample to 63 mm RMS on the dribble (53 of it
faster than 1 s), 43 on the slow walk; (b) ``W`` general in the take's frame plus a constant: 26 /
19 mm in-sample, 14 / 12 with the others' velocities. On the head's real gaps it is often nearer
than the chosen fill (dribble seed 0 frames 18-68: (b) 37 mm against 50, seed 3 13-66: 41 against
59) but as often farther (seed 2 63-112: 48 against 27), and its cross-validated σ on the head's
41-53-frame gaps is 53-75 mm ((a) 68-81) against Akima's 30-44, so it is rarely chosen or
blended. ``bench_gaps`` medians (worst seed), the others as the window fill sees them (their own
gaps interpolated, or filled by the first call): (a) dribble 12.9 → 13.0 (30.7 → 30.7), slow walk
11.1 → 10.8 (17.3 → 16.2); (a) fitted on the frames where the others are measured only: 13.5
(30.7), 10.7 (17.5); (b) 13.0 (32.7), 11.1 (17.3); with velocities the CV σ is 61-90 mm on those
gaps (not run). Only the others measured throughout the gap, a fixed subset per gap, cannot be
cross-validated: with 20 % of every joint missing, 0-16 of the 32 placements have that subset
measured (usually fewer than :data:`CV_MIN_PLACEMENTS` for a long gap), and a candidate that
falls back to the spline where the subset is missing is cross-validated as the spline. A wider
interpolant context (the gap's length, or half of it, instead of :data:`SPLINE_CONTEXT`) moves the
head's σ and fills by < 0.1 mm (Akima is local; the not-a-knot spline's far knots decay). The code
is on branch ``gaps11-cross-exp`` (behind environment switches, not for landing). Landed: the
cross-validation sees the take's start or end where the real gap does (:func:`gap_reach`, the
``reach`` of :func:`cv_residuals`): the dribble's right-ankle gap at frames 249-263 of seed 3
(eight measured samples before it, one after) had a σ of 15 mm cross-validated with eight on
each side and was 82 mm off (cubic); seen as it is, 0.81 Akima + 0.19 cubic, 35 mm off at σ 25
(the seed's z 2.74 → 1.53). ``bench_gaps`` per seed, only these moved: dribble 3 +30.7 → +29.3 %,
sword 1 +7.6 → +7.7, sword 4 +6.2 → +6.0, slow walk 0 +9.4 → +9.6, 3 +1.7 → +1.5, 4 +14.5 → +14.4;
medians unchanged (walk +2.3, sword +3.9, dance +7.9, dribble +12.9, slow walk +11.1), mean rise
over the 25 runs 8.89 → 8.83 %. Also measured on the head's gaps and not landed (dribble and slow
walk, seeds 0-4): the matched suit head in the take's space (the matching's rigid map, blended to
the edges as :func:`pattern_fill`, cross-validated) has a σ of 37-58 mm on the ≥ 40-frame gaps
against Akima's 30-44 (slow walk seed 0: 39 against 40) and is up to 234 mm off (dribble seed 3,
frames 13-66); the convex blend of all five single fills (four interpolants and the window fill)
with weights fitted on the artificial gaps (leave-one-out σ, as :func:`loo_blend` for two) is
within −0.8 / +0.4 mm of the chosen fill's σ on all eleven ≥ 15-frame head gaps, its real errors
no better (dribble seed 2, frames 63-112: 41 mm against 27).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Callable

import numpy as np
from scipy.interpolate import Akima1DInterpolator, CubicSpline, PchipInterpolator

from .errors import InputError
from .take import Take

if TYPE_CHECKING:
    from .window_fill import MotionLibrary

#: Measured samples used on each side of a gap by the spline.
SPLINE_CONTEXT = 8

SPLINE, PATTERN, WINDOW = "spline", "pattern", "window"

#: Artificial gaps per (joint, gap length, method) in the cross-validation of a fill's σ.
CV_PLACEMENTS = 32

#: Fewest artificial gaps accepted for a σ (fewer: σ = NaN, the IK gives the samples no weight).
CV_MIN_PLACEMENTS = 6


@dataclass(frozen=True)
class GapLimits:
    """Which gaps are filled, and how (lengths in frames at the kimono take's rate).

    Attributes
    ----------
    spline_max_frames:
        Interior gaps up to this length are filled by a cubic spline; 0 = never.
    pattern_max_frames:
        Longer gaps (and gaps at the take's ends) up to this length are filled from the matched
        suit motion; 0 = never. Gaps longer than both limits stay missing.
    """

    spline_max_frames: int = 10
    pattern_max_frames: int = 240

    def __post_init__(self) -> None:
        for name in ("spline_max_frames", "pattern_max_frames"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                raise InputError("gaps", name, f"must be a whole number of frames >= 0, got {v!r}")


@dataclass(frozen=True)
class Gap:
    """One run of missing samples of one joint: rows ``start <= row < stop`` of the take."""

    joint: str
    start: int
    stop: int
    method: str  # "spline", "pattern", "window" or "" (left missing)
    filled: int  # samples filled (a pattern fill skips frames whose donor is missing)
    interpolant: str = ""  # the spline's interpolant (INTERPOLANTS), chosen by cross-validation
    blend: str = ""  # a blend of two fills (FillChoice.label, e.g. "0.62 akima + 0.38 window"); method = the first
    doubt: float = 1.0  # factor on the cross-validated σ where the fill disagrees with the runner-up (doubted_sigma)
    outvoted: str = ""  # the best fill (FillChoice.label) that the runner-up and a third opinion outvoted (outvoted)

    @property
    def length(self) -> int:
        """Frames in the gap."""
        return self.stop - self.start


@dataclass(frozen=True)
class GapFill:
    """The take with its gaps filled, and what was done.

    Attributes
    ----------
    take:
        The filled take (its :attr:`~wasou_ik.take.Take.filled` marks every filled sample).
    gaps:
        Every gap found in the joints that were filled, in joint then frame order.
    limits:
        The limits used.
    sigma_mm:
        ``(F, J)`` (the take's joints) cross-validated σ of every filled sample (module
        docstring), NaN elsewhere; ``None`` when nothing was filled.
    """

    take: Take
    gaps: tuple[Gap, ...]
    limits: GapLimits
    sigma_mm: np.ndarray | None = None

    def sigma_of(self, joints: tuple[str, ...] | list[str]) -> np.ndarray | None:
        """``(F, len(joints))`` :attr:`sigma_mm` of some joints (``None`` when nothing was filled)."""
        if self.sigma_mm is None:
            return None
        return self.sigma_mm[:, [self.take.index(j) for j in joints]]

    def count(self, method: str) -> int:
        """Samples filled by ``method`` (``"spline"``, ``"pattern"`` or ``"window"``); ``""`` = samples left missing."""
        if method:
            return sum(g.filled for g in self.gaps if g.method == method)
        return sum(g.length - g.filled for g in self.gaps)

    def then(self, later: "GapFill") -> "GapFill":
        """This fill followed by ``later`` (run on this one's take, or on it with some joints'
        fills undone and done again): every gap of ``later``, and the gaps this one filled in the
        joints ``later`` has no gap in; ``later``'s take and limits; each joint's σ from the fill
        that made its samples."""
        redone = {g.joint for g in later.gaps}
        sigma = merge_sigma(self.sigma_mm, later.sigma_mm)
        if sigma is not None and self.sigma_mm is not None:
            for j in redone:
                c = later.take.index(j)
                sigma[:, c] = np.nan if later.sigma_mm is None else later.sigma_mm[:, c]
        return GapFill(take=later.take, gaps=tuple(g for g in self.gaps if g.joint not in redone)
                       + later.gaps, limits=later.limits, sigma_mm=sigma)

    def summary(self) -> dict[str, int]:
        """Counts for a run summary: gaps, filled samples per method, samples left missing."""
        return {"gaps": len(self.gaps), "spline_samples": self.count(SPLINE), "pattern_samples": self.count(PATTERN),
                "window_samples": self.count(WINDOW), "missing_samples": self.count(""),
                "doubted_gaps": sum(1 for g in self.gaps if g.doubt > 1.0),
                "outvoted_gaps": sum(1 for g in self.gaps if g.outvoted),
                "longest_unfilled_gap": max((g.length for g in self.gaps if g.filled < g.length), default=0)}


def merge_sigma(a: np.ndarray | None, b: np.ndarray | None) -> np.ndarray | None:
    """σ of two fills of the same take, ``b`` where it has one."""
    if a is None or b is None:
        return a if b is None else b
    return np.where(np.isfinite(b), b, a)


def find_gaps(valid: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` rows of every run of ``False`` in the 1-D bool ``valid``."""
    v = np.asarray(valid, dtype=bool)
    edges = np.diff(np.concatenate([[1], v.astype(np.int8), [1]]))
    starts = np.flatnonzero(edges == -1)
    stops = np.flatnonzero(edges == 1)
    return [(int(a), int(b)) for a, b in zip(starts, stops)]


def _context_rows(ok: np.ndarray, start: int, stop: int, context: int) -> tuple[np.ndarray, np.ndarray]:
    before = np.flatnonzero(ok[:start])[-context:]
    after = stop + np.flatnonzero(ok[stop:])[:context]
    if len(before) == 0 or len(after) == 0:
        raise ValueError("a spline fill needs measured samples on both sides of the gap")
    return before, after


def _linear(x: np.ndarray, before: np.ndarray, after: np.ndarray, start: int, stop: int) -> np.ndarray:
    t = (np.arange(start, stop) - before[-1]) / (after[0] - before[-1])
    return x[before[-1]] * (1.0 - t[:, None]) + x[after[0]] * t[:, None]


def _interpolant_fill(kind: str) -> Callable[..., np.ndarray]:
    def fill(x: np.ndarray, start: int, stop: int, context: int = SPLINE_CONTEXT) -> np.ndarray:
        ok = np.isfinite(x).all(axis=1)
        before, after = _context_rows(ok, start, stop, context)
        rows = np.concatenate([before, after])
        if kind == "linear" or len(rows) < 4:  # too few points for a cubic: linear between the edges
            return _linear(x, before, after, start, stop)
        cls = {"cubic": CubicSpline, "akima": Akima1DInterpolator, "pchip": PchipInterpolator}[kind]
        return cls(rows.astype(float), x[rows], axis=0)(np.arange(start, stop, dtype=float))

    fill.__name__ = f"{kind}_fill"
    fill.__doc__ = f"``(stop − start, 3)``: the {kind} interpolant through the ``context`` nearest measured " \
                   "samples on each side of the interior gap ``start:stop`` of the ``(F, 3)`` trajectory ``x``."
    return fill


#: The interpolants a spline-filled gap chooses from, by cross-validation (module docstring): the
#: not-a-knot cubic spline, Akima's and the monotone (PCHIP) cubic, and the straight line.
INTERPOLANTS: dict[str, Callable[..., np.ndarray]] = {k: _interpolant_fill(k) for k in ("cubic", "akima", "pchip",
                                                                                         "linear")}

#: The cubic spline (not-a-knot) fill; ``spline_fill(x, start, stop, context)``.
spline_fill = INTERPOLANTS["cubic"]


def pattern_fill(x: np.ndarray, donor: np.ndarray, start: int, stop: int, context: int = SPLINE_CONTEXT) -> np.ndarray:
    """``(stop − start, 3)``: ``donor`` over the gap plus its misfit ``x − donor`` carried across
    the gap by :func:`spline_fill` (module docstring); at an edge gap the misfit at the one edge.
    NaN where the donor is missing. ``x`` and ``donor`` are ``(F, 3)``."""
    r = x - donor
    ok = np.isfinite(r).all(axis=1)
    has_before, has_after = ok[:start].any(), ok[stop:].any()
    if has_before and has_after:
        corr = spline_fill(r, start, stop, context)
    elif has_before or has_after:
        edge = np.flatnonzero(ok[:start])[-1] if has_before else stop + np.flatnonzero(ok[stop:])[0]
        corr = np.broadcast_to(r[edge], (stop - start, 3))
    else:
        return np.full((stop - start, 3), np.nan)
    return donor[start:stop] + corr


def matched_suit_donor(suit: Take, suit_time: np.ndarray, joints: tuple[str, ...], reference: str,
                       kimono_reference_mm: np.ndarray,
                       to_kimono: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """``(K, len(joints), 3)``: the pattern ``P_j(k)`` of the module docstring for every kimono frame.

    ``suit_time`` is the fractional suit frame (the suit's numbering) of each of the ``K`` kimono
    frames; ``kimono_reference_mm`` ``(K, 3)`` the kimono's reference joint (NaN where missing);
    ``to_kimono`` maps suit positions ``(..., 3)`` into the kimono's space (the correspondence's
    rigid map; ``None`` = identity). The suit is interpolated linearly between its frames; NaN
    outside it or next to a missing suit sample.
    """
    s = np.asarray(suit_time, dtype=float) - suit.first_frame
    inside = (s >= 0) & (s <= suit.n_frames - 1)
    sc = np.clip(s, 0, max(suit.n_frames - 1, 0))
    lo = np.floor(sc).astype(np.int64)
    hi = np.minimum(lo + 1, suit.n_frames - 1)
    w = (sc - lo)[:, None, None]
    cols = [suit.index(j) for j in joints] + [suit.index(reference)]
    pos = suit.positions[:, cols]
    at = pos[lo] * (1.0 - w) + pos[hi] * w
    at[~inside] = np.nan
    if to_kimono is not None:  # into the kimono's space first: the rigid map turns the limb vectors too
        at = np.asarray(to_kimono(at), dtype=float).reshape(at.shape)
    mapped = at[:, :-1]
    ref_k = np.asarray(kimono_reference_mm, dtype=float)
    carried = ref_k[:, None, :] + (mapped - at[:, -1:, :])
    use_ref = np.isfinite(carried).all(axis=2)
    use_ref[:, [k for k, j in enumerate(joints) if j == reference]] = False
    return np.where(use_ref[..., None], carried, mapped)


FillFn = Callable[[np.ndarray, int, int], np.ndarray]


def fill_sigma_mm(x: np.ndarray, measured: np.ndarray, length: int, fill: FillFn,
                  placements: int = CV_PLACEMENTS, min_placements: int = CV_MIN_PLACEMENTS,
                  context: int = SPLINE_CONTEXT, edge: str = "",
                  surround: tuple[tuple[bool, ...], tuple[bool, ...]] = ((), ()),
                  reach: tuple[int | None, int | None] = (None, None)) -> np.ndarray:
    """``(length,)`` cross-validated σ (mm) of ``fill`` on a gap of ``length`` frames (module docstring):
    :func:`cv_sigma` of :func:`cv_residuals` (same arguments)."""
    res, symmetric = cv_residuals(x, measured, length, fill, placements, min_placements, context, edge, surround,
                                  reach)
    return cv_sigma(res, symmetric, min_placements, length)


def cv_sigma(residuals: np.ndarray, symmetric: bool = True, min_placements: int = CV_MIN_PLACEMENTS,
             length: int | None = None) -> np.ndarray:
    """``(L,)`` σ of the module docstring from the ``(P, L, 3)`` residuals of :func:`cv_residuals`:
    the RMS 3-D error at each position ``k`` over the placements whose fill is finite throughout,
    made symmetric (``symmetric``); NaN when fewer than ``min_placements`` are."""
    r = np.asarray(residuals, float)
    n = r.shape[1] if r.ndim == 3 else int(length or 0)
    if r.ndim != 3:
        return np.full(n, np.nan)
    e2 = np.sum(r**2, axis=2)
    e2 = e2[np.isfinite(e2).all(axis=1)]
    if len(e2) < min_placements:
        return np.full(n, np.nan)
    ms = np.mean(e2, axis=0)
    return np.sqrt(0.5 * (ms + ms[::-1]) if symmetric else ms)


def cv_residuals(x: np.ndarray, measured: np.ndarray, length: int, fill: FillFn,
                 placements: int = CV_PLACEMENTS, min_placements: int = CV_MIN_PLACEMENTS,
                 context: int = SPLINE_CONTEXT, edge: str = "",
                 surround: tuple[tuple[bool, ...], tuple[bool, ...]] = ((), ()),
                 reach: tuple[int | None, int | None] = (None, None)) -> tuple[np.ndarray, bool]:
    """``(P, length, 3)`` residuals ``fill − truth`` (mm) of ``fill`` on the ``P`` artificial gaps of
    ``length`` frames of the cross-validation (module docstring; a row of NaN where the fill
    failed or left samples missing); ``(0, length, 3)`` when fewer than ``min_placements`` places fit.
    The places depend on ``measured``, ``length``, ``context``, ``edge`` and ``surround`` only, so
    every fill of one gap is cross-validated on the same artificial gaps (:func:`best_fill`).
    Also returns whether σ is to be made symmetric (not at an edge, no neighbouring gap seen).

    ``x`` ``(F, 3)`` is the joint's trajectory as the real fill saw it (NaN = missing), ``measured``
    ``(F,)`` its measured samples (present and not filled); ``fill(x, start, stop)`` fills rows
    ``start:stop`` of a copy of ``x`` (:func:`spline_fill`, a bound :func:`pattern_fill`). The
    artificial gaps lie in measured samples with ``context`` measured samples on each side (the
    fill's own context; where fewer than ``min_placements`` such places exist, any with a measured
    sample before and after); no rows when fewer than ``min_placements`` fit. ``edge``
    (``"start"`` / ``"end"``) cross-validates a gap at that end of the take: the fill of each
    artificial gap sees nothing before it (after it), as the real one, and σ is not made
    symmetric (it grows away from the one edge). ``surround``: which samples are missing in the
    real gap's reach before it (last = the row just before the gap) and after it (first = the
    row just after), when another gap lies within its fill's context (:func:`gap_surround`):
    the artificial gaps are placed where that whole reach is measured and the same samples are
    hidden around each, so that its fill sees what the real one saw (σ then not symmetric).
    ``reach``: how many rows the real gap has before it (after it) up to the farthest measured
    one, where the take's start (end) leaves it fewer than ``context`` measured samples on that
    side (:func:`gap_reach`; ``None`` = a full context): every row farther than that from the
    artificial gap is hidden too, so that its fill sees the take end where the real one does
    (an interpolant through eight samples before a gap and one after it is not the one through
    eight and eight; σ then not symmetric). ``edge`` is the case of no row at all.
    """
    miss_b, miss_a = (np.asarray(v, bool) for v in surround)
    x = np.asarray(x, float)
    m = np.asarray(measured, bool)
    n, out = len(m), np.zeros((0, max(length, 0), 3))
    if length < 1 or n < length + 2:
        return out, not edge
    def places(margin: int) -> np.ndarray:
        """Starts of windows of ``length`` measured samples with ``margin`` measured ones on each side."""
        w = length + 2 * margin
        if w > n:
            return np.zeros(0, np.int64)
        run = np.convolve(m.astype(np.int64), np.ones(w, np.int64), mode="valid")
        return np.flatnonzero(run == w) + margin

    starts = np.zeros(0, np.int64)
    if miss_b.any() or miss_a.any():  # the real gap's whole reach measured, then its pattern of missing samples hidden
        lo, hi = len(miss_b), len(miss_a)
        w = length + lo + hi
        if w <= n:
            run = np.convolve(m.astype(np.int64), np.ones(w, np.int64), mode="valid")
            starts = np.flatnonzero(run == w) + lo
    else:
        lo = hi = 0
    if len(starts) < min_placements:
        miss_b, miss_a = np.zeros(0, bool), np.zeros(0, bool)
        starts = places(context)  # the artificial gap with a full context, like a real gap among measured samples
    if len(starts) < min_placements:  # a take with little measured track: any measured sample either side
        starts = places(0)
        before = np.cumsum(m)
        starts = starts[(starts > 0) & (starts + length < n)]
        starts = starts[(before[starts - 1] > 0) & (before[-1] - before[starts + length - 1] > 0)]
    cut_b, cut_a = reach
    symmetric = not (edge or miss_b.any() or miss_a.any() or cut_b is not None or cut_a is not None)
    if len(starts) < min_placements:
        return out, symmetric
    pick = starts[np.unique(np.linspace(0, len(starts) - 1, min(placements, len(starts))).round().astype(int))]
    res = np.full((len(pick), length, 3), np.nan)
    for i, s0 in enumerate(pick):
        xx = np.array(x)
        xx[s0:s0 + length] = np.nan
        if edge == "start":
            xx[:s0] = np.nan
        elif edge == "end":
            xx[s0 + length:] = np.nan
        if miss_b.any() or miss_a.any():
            xx[s0 - lo + np.flatnonzero(miss_b)] = np.nan
            xx[s0 + length + np.flatnonzero(miss_a)] = np.nan
        if cut_b is not None:
            xx[:max(0, s0 - cut_b)] = np.nan
        if cut_a is not None:
            xx[s0 + length + cut_a:] = np.nan
        try:
            got = fill(xx, int(s0), int(s0) + length)
        except ValueError:
            continue
        r = np.asarray(got, float) - x[s0:s0 + length]
        if np.isfinite(r).all():
            res[i] = r
    return res, symmetric


def gap_surround(ok: np.ndarray, start: int, stop: int,
                 context: int = SPLINE_CONTEXT) -> tuple[tuple[bool, ...], tuple[bool, ...]]:
    """Which rows are missing (not ``ok``) in the reach of the fill of the interior gap
    ``start:stop`` (from the farthest of its ``context`` nearest measured rows before it to the
    farthest after it), before and after the gap; ``((), ())`` when none is (the usual case)."""
    before, after = _context_rows(ok, start, stop, context)
    b = tuple(bool(v) for v in ~ok[before[0]:start])
    a = tuple(bool(v) for v in ~ok[stop:after[-1] + 1])
    return ((), ()) if not (any(b) or any(a)) else (b, a)


def gap_reach(ok: np.ndarray, start: int, stop: int,
              context: int = SPLINE_CONTEXT) -> tuple[int | None, int | None]:
    """The rows the fill of the interior gap ``start:stop`` can see before it and after it, up to
    the farthest measured one, on a side where the take's start (end) leaves fewer than
    ``context`` measured rows; ``None`` on a side with a full context (the usual case). The
    ``reach`` of :func:`cv_residuals`."""
    before, after = _context_rows(ok, start, stop, context)
    return (start - int(before[0]) if len(before) < context else None,
            int(after[-1]) + 1 - stop if len(after) < context else None)


def _pattern(donor: np.ndarray) -> FillFn:
    return lambda xx, a, b: pattern_fill(xx, donor, a, b)


def _window(donor_of: Callable[[np.ndarray, int, int], np.ndarray]) -> FillFn:
    """The window fill: :func:`pattern_fill` with the gap's own donor (:mod:`wasou_ik.window_fill`),
    the cubic spline on the samples it leaves NaN (left NaN at an edge gap: no spline there)."""
    def fill(xx: np.ndarray, a: int, b: int) -> np.ndarray:
        out = pattern_fill(xx, donor_of(xx, a, b), a, b)
        bad = ~np.isfinite(out).all(axis=1)
        if bad.any():
            try:
                out[bad] = spline_fill(xx, a, b)[bad]
            except ValueError:  # an edge gap
                pass
        return out

    return fill


@dataclass(frozen=True)
class FillChoice:
    """The fill a gap gets (:func:`best_fill`): ``kind`` (one of :data:`INTERPOLANTS`, ``"pattern"``,
    ``"window"``; ``""`` = none), its σ ``(L,)``, and, for a blend of two fills, the second one
    ``other`` and the weight ``weight`` of ``kind`` (``x = w F_kind + (1 − w) F_other``; ``weight``
    = 1 for a single fill)."""

    kind: str
    sigma: np.ndarray
    other: str = ""
    weight: float = 1.0
    single_sigma: np.ndarray | None = None  # σ of ``kind`` alone (a blend's fallback, :meth:`trusts`)
    max_disagreement: float = float("inf")  # (σ̄_kind + σ̄_other)², mm² (σ̄ = RMS of each one's σ alone)
    ranked: tuple[tuple[str, float, float], ...] = ()  # every single fill cross-validated: (kind, σ̄, e_max), best first
    singles: tuple[tuple[str, np.ndarray], ...] = ()  # every single fill's σ (L,), in the order of ``ranked``

    def sigma_of(self, kind: str) -> np.ndarray | None:
        """The cross-validated σ ``(L,)`` of the single fill ``kind`` (``None`` if it was not cross-validated)."""
        return next((s for k, s in self.singles if k == kind), None)

    def families(self) -> set[str]:
        """The :func:`family` of each fill this one is made of."""
        return {family(k) for k in (self.kind, self.other) if k}

    def third_opinion(self, check: str) -> tuple[str, float, float]:
        """``(kind, σ̄, e_max)`` of the best cross-validated single fill of a :func:`family` that is
        neither this fill's nor ``check``'s (``("", nan, nan)`` when there is none): the tie-break of
        :func:`outvoted`."""
        taken = self.families() | {family(check)}
        return next((c for c in self.ranked if family(c[0]) not in taken), ("", float("nan"), float("nan")))

    def runner_up(self) -> tuple[str, float]:
        """``(kind, e_max)`` of the best cross-validated single fill that takes no part in this one
        (``e_max``: its largest RMS error over the artificial gaps; ``("", nan)`` when there is
        none): the independent check of :func:`doubted_sigma`."""
        used = {self.kind, self.other}
        return next(((k, e) for k, _, e in self.ranked if k not in used), ("", float("nan")))

    def trusts(self, fill_a: np.ndarray, fill_b: np.ndarray) -> bool:
        """Whether the blend holds on a real gap whose two fills are ``fill_a`` (``kind``) and
        ``fill_b`` (``other``) ``(L, 3)``: their RMS disagreement over the gap is at most
        ``σ̄_a + σ̄_b``, the sum of the two fills' RMS cross-validated σ (up to round-off). By the
        triangle inequality ``‖F_a − F_b‖ ≤ ‖F_a − x‖ + ‖F_b − x‖`` (and Minkowski's for the RMS),
        a larger disagreement means that at least one of the two is off beyond what the
        cross-validation says of it (e.g. a copied motion across a break of the time map): the
        fitted weight no longer applies, and the gap takes ``kind`` alone."""
        dist = rms_distance_mm(fill_a, fill_b)
        return bool(np.isfinite(dist)) and dist**2 <= self.max_disagreement * (1 + 1e-9)

    @property
    def label(self) -> str:
        """``kind``, or ``"0.62 akima + 0.38 window"`` for a blend."""
        return self.kind if not self.other else f"{self.weight:.2f} {self.kind} + {1 - self.weight:.2f} {self.other}"


def family(kind: str) -> str:
    """The family of a fill: ``"interpolant"`` for every one of :data:`INTERPOLANTS` (they see the
    same edge samples and fail alike), else the fill's own kind (``"pattern"``, ``"window"``)."""
    return "interpolant" if kind in INTERPOLANTS else kind


def rms_distance_mm(a: np.ndarray, b: np.ndarray) -> float:
    """RMS 3-D distance between two fills ``(L, 3)`` of one gap over the rows where both are finite
    (NaN when there is none)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    ok = np.isfinite(d).all(axis=1)
    return float(np.sqrt(np.mean(np.sum(d[ok] ** 2, axis=1)))) if ok.any() else float("nan")


def outvoted(fill: np.ndarray, sigma: np.ndarray, check: np.ndarray, check_sigma: np.ndarray,
             third: np.ndarray, third_sigma: np.ndarray) -> bool:
    """Whether a doubted fill (:func:`doubted_sigma`: ``fill`` and its ``check`` disagree beyond
    what the cross-validation allows, so one of the two is off beyond its σ) is the one that is off,
    by a third opinion: ``third``, the best cross-validated fill of a family (:func:`family`) that
    is neither the fill's nor the check's.

    Two fills ``a``, ``b`` of a gap can both be as good as their cross-validated σ says only if
    their RMS distance over the gap is at most ``σ̄_a + σ̄_b`` (Minkowski; σ̄ = the RMS of each one's
    σ; the test of :meth:`FillChoice.trusts`). The fill is outvoted when the third is compatible
    with the check and not with the fill,

    .. math::

        D_{ct} ≤ σ̄_c + σ̄_t \\qquad\\text{and}\\qquad D_{ft} > σ̄_f + σ̄_t,

    so that of the three pairwise tests the only one that passes is the check's with the third:
    either the fill is off beyond its σ, or both others are (the check and the third, of different
    families, see different data: the interpolants the gap's edges, the window fill the other
    joints' motion, the pattern the matched time map). The fill the cross-validation did not see
    fail is then the odd one out (a matched suit motion copied from a stretch the time map got
    wrong: the dribble's right-ankle gap at frames 12-34 of seed 4 of ``bench_gaps``, 162 mm from
    both the cubic spline and the window fill, which are 0.8 mm apart; 158 mm off, the spline 9).
    ``False`` where the check or the third leaves a sample of the gap missing or a σ is undefined."""
    c, t = np.asarray(check, float), np.asarray(third, float)
    if not (np.isfinite(c).all() and np.isfinite(t).all()):
        return False
    s_f, s_c, s_t = (float(np.sqrt(np.mean(np.asarray(v, float) ** 2))) for v in (sigma, check_sigma, third_sigma))
    if not (np.isfinite(s_f) and np.isfinite(s_c) and np.isfinite(s_t)):
        return False
    d_ft, d_ct = rms_distance_mm(fill, t), rms_distance_mm(c, t)
    return bool(d_ft > (s_f + s_t) * (1 + 1e-9) and d_ct <= (s_c + s_t) * (1 + 1e-9))


def worst_error(residuals: np.ndarray) -> float:
    """The largest RMS 3-D error over the artificial gaps (rows of :func:`cv_residuals`' ``(P, L, 3)``
    residuals where the fill is finite throughout); NaN when there is none."""
    r = np.asarray(residuals, float)
    if r.ndim != 3 or not len(r):
        return float("nan")
    e = np.sqrt(np.mean(np.sum(r**2, axis=2), axis=1))
    e = e[np.isfinite(e)]
    return float(e.max()) if len(e) else float("nan")


def doubted_sigma(fill: np.ndarray, check: np.ndarray, sigma: np.ndarray,
                  check_worst_mm: float) -> tuple[np.ndarray, float]:
    """The σ ``(L,)`` of a gap's ``fill`` ``(L, 3)`` given an independent fill ``check`` of the same
    gap (the best other cross-validated candidate; ``e_c`` its largest RMS error over the
    artificial gaps, :func:`worst_error`), and the factor applied.

    With ``D`` the RMS distance between the two over the gap and ``σ̄`` the RMS of ``sigma``,
    Minkowski's inequality gives ``RMS‖F − x‖ ≥ D − RMS‖F_c − x‖``: if the check is no worse on this
    gap than on the worst of its artificial gaps, the fill is at least ``D − e_c`` off. (Not its
    RMS σ̄_c: one gap's error exceeds the RMS over many about as often as not, and an exact fill
    would then be doubted for its check's ordinary bad luck.) Where that bound exceeds ``σ̄`` the
    cross-validation did not see what happens in this gap (a copied motion from a stretch the
    time map got wrong, an interpolant across a turn), and σ is scaled by ``(D − e_c) / σ̄`` to
    that bound (its shape along the gap kept; a σ of 0 becomes the bound throughout), so the IK
    and the pose model hold the fill as loosely as the disagreement says. Unchanged (factor 1)
    when the two agree within ``σ̄ + e_c``, or where either is undefined."""
    dist = rms_distance_mm(fill, check)
    sg = np.asarray(sigma, float)
    if not np.isfinite(dist) or not np.isfinite(sg).all() or not np.isfinite(check_worst_mm):
        return sg, 1.0
    bound = dist - float(check_worst_mm)
    s_bar = float(np.sqrt(np.mean(sg**2)))
    if bound <= s_bar:
        return sg, 1.0
    if s_bar <= 0:
        return np.full(sg.shape, bound), float("inf")
    return sg * (bound / s_bar), bound / s_bar


@dataclass(frozen=True)
class CheckedFill:
    """A gap's fill after the checks of :func:`checked_fill`: the fill that stands (``choice``, its
    values ``(L, 3)`` and σ ``(L,)``), the factor :func:`doubted_sigma` put on that σ, and the label
    of the fill it replaced where that one was :func:`outvoted` (``""`` otherwise)."""

    choice: "FillChoice"
    values: np.ndarray
    sigma: np.ndarray
    doubt: float = 1.0
    outvoted: str = ""


def checked_fill(choice: "FillChoice", values: np.ndarray, sigma: np.ndarray,
                 fill_of: Callable[[str], np.ndarray]) -> CheckedFill:
    """The checks of a gap's fill ``values`` ``(L, 3)`` (σ ``(L,)``, from ``choice``) against the other
    cross-validated fills of the same gap (``fill_of(kind)``: that single fill of the real gap).

    1. The runner-up ``c`` (:meth:`FillChoice.runner_up`) checks it: where the two disagree beyond
       what the cross-validation allows, σ is raised to the Minkowski bound (:func:`doubted_sigma`).
    2. A doubted fill meets a third opinion ``t`` (:meth:`FillChoice.third_opinion`, another
       family): where ``t`` sides with ``c`` (:func:`outvoted`), ``c`` fills the gap alone with its
       own cross-validated σ, checked in turn against ``t`` by :func:`doubted_sigma` (which leaves
       it as it is, since ``D_{ct} ≤ σ̄_c + σ̄_t ≤ σ̄_c + e_t``); otherwise the doubted fill stays.
    """
    check, check_worst = choice.runner_up()
    if not check:
        return CheckedFill(choice, values, sigma)
    check_values = fill_of(check)
    sig, doubt = doubted_sigma(values, check_values, sigma, check_worst)
    if doubt <= 1.0:
        return CheckedFill(choice, values, sig, doubt)
    third, _, third_worst = choice.third_opinion(check)
    s_c, s_t = choice.sigma_of(check), choice.sigma_of(third) if third else None
    if not third or s_c is None or s_t is None:
        return CheckedFill(choice, values, sig, doubt)
    third_values = fill_of(third)
    if not outvoted(values, sigma, check_values, s_c, third_values, s_t):
        return CheckedFill(choice, values, sig, doubt)
    sig_c, doubt_c = doubted_sigma(check_values, third_values, s_c, third_worst)
    return CheckedFill(FillChoice(check, s_c, ranked=choice.ranked, singles=choice.singles), check_values, sig_c,
                       doubt_c, outvoted=choice.label)


def loo_blend(r_a: np.ndarray, r_b: np.ndarray) -> tuple[float, np.ndarray]:
    """The weight ``w`` of the blend ``w F_a + (1 − w) F_b`` of two fills with the smallest square
    error on the artificial gaps whose residuals are ``r_a``, ``r_b`` ``(P, L, 3)`` (rows where
    both are finite), and the blend's residuals on each artificial gap with the weight fitted on
    the *other* ones (leave one placement out, so that the blend's σ is as honest as a single
    fill's: a fitted weight is not tried on the gap it was fitted to).

    With ``d_p = r_{a,p} − r_{b,p}`` the blend's residual is ``r_{b,p} + w d_p``, least squares over
    the placements ``w = −Σ_p ⟨r_{b,p}, d_p⟩ / Σ_p ‖d_p‖²``, without ``p``
    ``w_{−p} = −(A − a_p)/(B − b_p)`` (``a_p = ⟨r_{b,p}, d_p⟩``, ``b_p = ‖d_p‖²``, ``A``, ``B`` their
    sums), all clipped to ``[0, 1]`` (a convex blend: never beyond either fill). ``(nan, (0, L, 3))``
    when fewer than two placements have both."""
    both = np.isfinite(r_a).all(axis=(1, 2)) & np.isfinite(r_b).all(axis=(1, 2))
    ra, rb = r_a[both], r_b[both]
    if len(ra) < 2:
        return float("nan"), np.zeros((0,) + r_a.shape[1:])
    d = ra - rb
    ap = np.einsum("plc,plc->p", rb, d)
    bp = np.einsum("plc,plc->p", d, d)
    big_a, big_b = float(ap.sum()), float(bp.sum())
    w = float(np.clip(-big_a / big_b, 0.0, 1.0)) if big_b > 0 else 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        w_loo = np.where(big_b - bp > 0, -(big_a - ap) / (big_b - bp), 1.0)
    w_loo = np.clip(w_loo, 0.0, 1.0)
    return w, rb + w_loo[:, None, None] * d


def best_fill(x: np.ndarray, measured: np.ndarray, length: int, donor: np.ndarray | None = None,
              others: dict[str, FillFn] | None = None, edge: str = "",
              surround: tuple[tuple[bool, ...], tuple[bool, ...]] = ((), ()),
              blend: bool = True, reach: tuple[int | None, int | None] = (None, None)) -> FillChoice:
    """The fill of a gap of ``length`` frames with the smallest cross-validated mean square error
    (module docstring): each of :data:`INTERPOLANTS` (interior gaps), the pattern fill given the
    joint's ``donor`` ``(F, 3)`` (``"pattern"``), and ``others`` (e.g. the window fill of
    :mod:`wasou_ik.window_fill`, ``"window"``), all on the same artificial gaps
    (:func:`cv_residuals`); and (``blend``) the convex blend of the best one with each other
    candidate, its weight fitted on the artificial gaps and its error measured leaving each one
    out (:func:`loo_blend`): two fills whose errors are not alike (an interpolant that cuts the
    corner of a swing, a copied motion a little out of phase) partly cancel. A blend replaces
    the best single fill only when its leave-one-out mean square error is smaller. ``edge``
    (``"start"`` / ``"end"``): a gap at that end of the take, which only the fills that copy
    motion can fill, cross-validated as such; ``surround``: the real gap's neighbouring missing
    samples (:func:`fill_sigma_mm`); ``reach``: the rows it sees up to a near end of the take
    (:func:`gap_reach`). With no candidate cross-validated: the cubic spline (interior)
    or nothing (``""``, at an edge), σ = NaN."""
    cands: dict[str, FillFn] = {} if edge else dict(INTERPOLANTS)
    if donor is not None:
        cands[PATTERN] = _pattern(donor)
    cands.update(others or {})
    res: dict[str, np.ndarray] = {}
    sigs: dict[str, np.ndarray] = {}
    symmetric = True
    best: tuple[float, str, np.ndarray] | None = None
    for kind, fn in cands.items():
        r, symmetric = cv_residuals(x, measured, length, fn, edge=edge, surround=surround, reach=reach)
        sig = cv_sigma(r, symmetric, length=length)
        res[kind], sigs[kind] = r, sig
        if np.isfinite(sig).all() and (best is None or float(np.mean(sig**2)) < best[0]):
            best = (float(np.mean(sig**2)), kind, sig)
    if best is None:
        return FillChoice("" if edge else "cubic", np.full(length, np.nan))
    ranked = tuple(sorted(((k, float(np.sqrt(np.mean(v**2))), worst_error(res[k])) for k, v in sigs.items()
                           if np.isfinite(v).all()), key=lambda c: c[1]))
    singles = tuple((k, sigs[k]) for k, _, _ in ranked)
    choice = FillChoice(best[1], best[2], ranked=ranked, singles=singles)
    if blend:
        top = best[0]
        for kind in cands:
            if kind == choice.kind:
                continue
            w, r = loo_blend(res[best[1]], res[kind])
            sig = cv_sigma(r, symmetric, length=length)
            if np.isfinite(sig).all() and 0.0 < w < 1.0 and float(np.mean(sig**2)) < top:
                top = float(np.mean(sig**2))
                s_b = sigs[kind]  # the other fill alone
                bound = float(np.sqrt(np.mean(best[2] ** 2)) + np.sqrt(np.mean(s_b**2))) ** 2
                choice = FillChoice(best[1], sig, other=kind, weight=w, single_sigma=best[2],
                                    max_disagreement=bound if np.isfinite(bound) else 0.0, ranked=ranked,
                                    singles=singles)
    return choice


def best_interpolant(x: np.ndarray, measured: np.ndarray, length: int,
                     donor: np.ndarray | None = None,
                     others: dict[str, FillFn] | None = None, edge: str = "",
                     surround: tuple[tuple[bool, ...], tuple[bool, ...]] = ((), ())) -> tuple[str, np.ndarray]:
    """``(kind, σ)`` of the best single fill of :func:`best_fill` (no blend)."""
    c = best_fill(x, measured, length, donor, others, edge, surround, blend=False)
    return c.kind, c.sigma


def interpolated(x: np.ndarray, max_frames: int) -> np.ndarray:
    """``(F, 3)`` ``x`` with its interior gaps of up to ``max_frames`` frames filled by the cubic spline."""
    out = np.array(x, float)
    ok = np.isfinite(out).all(axis=1)
    for start, stop in find_gaps(ok):
        if 0 < start and stop < len(out) and stop - start <= max_frames:
            out[start:stop] = spline_fill(out, start, stop)
    return out


def fill_gaps(take: Take, joints: tuple[str, ...], limits: GapLimits, donor: np.ndarray | None = None,
              library: "MotionLibrary | None" = None, donor_breaks: np.ndarray | None = None) -> GapFill:
    """Fill the gaps of ``joints`` in ``take`` (module docstring); ``donor`` ``(F, len(joints), 3)``
    is the pattern for every frame (:func:`matched_suit_donor`), ``None`` = spline only;
    ``donor_breaks`` ``(F,)`` marks the frames where the donor is not one continuous motion (the
    matching's time map jumps there): a gap that touches one is not offered the pattern (its
    cross-validation elsewhere would not see the break, and its σ would be a guess);
    ``library`` (:class:`wasou_ik.window_fill.MotionLibrary`, its joints a superset of ``joints``,
    every one in ``take``) adds the window fill of :mod:`wasou_ik.window_fill` to the candidates
    of the short gaps.

    A joint that is missing in every frame has no gap to fill (nothing to blend to) and is left
    as it is.
    """
    if donor is not None and np.shape(donor) != (take.n_frames, len(joints), 3):
        raise InputError("gap filling", "donor", f"shape {np.shape(donor)} != {(take.n_frames, len(joints), 3)}")
    pos = np.array(take.positions)
    filled = np.array(take.filled_mask)
    sigma = np.full(take.positions.shape[:2], np.nan)
    gaps: list[Gap] = []
    context = None
    if library is not None:
        from .window_fill import search_stride, window_donor_fn

        if any(j not in library.joints for j in joints):
            raise InputError("gap filling", "library", f"joints {list(library.joints)} do not cover {list(joints)}")
        context = np.stack([interpolated(take.joint(j), limits.spline_max_frames) for j in library.joints], axis=1)
    for v, joint in enumerate(joints):
        c = take.index(joint)
        x = take.positions[:, c]
        ok = np.isfinite(x).all(axis=1)
        if not ok.any():
            continue
        measured = take.measured[:, c]
        others: dict[str, FillFn] = {}
        if context is not None and limits.spline_max_frames > 0:
            others[WINDOW] = _window(window_donor_fn(context, library.joints, library.joints.index(joint), library,
                                                     SPLINE_CONTEXT, stride=search_stride(take.fps)))
        cv: dict[tuple, FillChoice] = {}
        for start, stop in find_gaps(ok):
            n = stop - start
            interior = start > 0 and stop < take.n_frames
            choice = FillChoice("", np.full(n, np.nan))
            broken = donor_breaks is not None and bool(np.any(donor_breaks[start:stop]))
            d_v = None if donor is None or broken else donor[:, v]
            if interior and n <= limits.spline_max_frames:  # the best of the interpolants (and the pattern)
                around = gap_surround(ok, start, stop)  # another gap within reach: the CV sees it too
                near = gap_reach(ok, start, stop)  # the take's end within reach: the CV sees it too
                if (SPLINE, n, around, near, d_v is None) not in cv:
                    cv[SPLINE, n, around, near, d_v is None] = best_fill(x, measured, n, d_v, others, surround=around,
                                                                          reach=near)
                choice = cv[SPLINE, n, around, near, d_v is None]
            elif not interior and n <= limits.spline_max_frames and (others or d_v is not None):
                side = "start" if start == 0 else "end"  # the copied-motion fills, cross-validated at this end
                if (side, n, d_v is None) not in cv:
                    cv[side, n, d_v is None] = best_fill(x, measured, n, d_v, others, edge=side)
                choice = cv[side, n, d_v is None]
            if not choice.kind and n <= limits.pattern_max_frames and d_v is not None:
                if (PATTERN, n) not in cv:
                    cv[PATTERN, n] = FillChoice(PATTERN, fill_sigma_mm(x, measured, n, _pattern(donor[:, v])))
                choice = cv[PATTERN, n]
            kind, sig = choice.kind, choice.sigma
            fns: dict[str, FillFn] = {**INTERPOLANTS, **others}
            if donor is not None:
                fns[PATTERN] = _pattern(donor[:, v])
            values = None
            if kind:
                values = np.asarray(fns[kind](x, start, stop), float)
                second = np.asarray(fns[choice.other](x, start, stop), float) if choice.other else None
                if second is not None and not choice.trusts(values, second):  # beyond what the CV saw
                    choice = FillChoice(choice.kind, choice.single_sigma, ranked=choice.ranked, singles=choice.singles)
                    sig = choice.sigma
                elif second is not None:  # the blend; where one of the two left a sample missing, the other
                    mix = choice.weight * values + (1.0 - choice.weight) * second
                    values = np.where(np.isfinite(mix), mix, np.where(np.isfinite(values), values, second))
            doubt, beaten = 1.0, ""
            if values is not None:
                checked = checked_fill(choice, values, sig, lambda k: np.asarray(fns[k](x, start, stop), float))
                choice, values, sig, doubt, beaten = (checked.choice, checked.values, checked.sigma, checked.doubt,
                                                      checked.outvoted)
                kind = choice.kind
            got = 0
            if values is not None:
                good = np.isfinite(values).all(axis=1)
                pos[start:stop, c][good] = values[good]
                filled[start:stop, c] |= good
                sigma[start:stop, c][good] = sig[good]
                got = int(good.sum())
            method = "" if not got else kind if kind in (PATTERN, WINDOW) else SPLINE
            gaps.append(Gap(joint=joint, start=start, stop=stop, method=method, filled=got,
                            interpolant=kind if method == SPLINE else "",
                            blend=choice.label if got and choice.other else "",
                            doubt=doubt if got else 1.0, outvoted=beaten if got else ""))
    any_filled = bool(np.isfinite(sigma).any() or any(g.filled for g in gaps))
    return GapFill(take=replace(take, positions=pos, filled=filled), gaps=tuple(gaps), limits=limits,
                   sigma_mm=sigma if any_filled else None)
