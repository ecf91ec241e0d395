"""A pose model of the actor, learned on the suit take: visible joints → hidden joints, with σ.

The suit take is a full-body recording of the same actor doing the same act, so it shows how this
actor's hidden joints sit given where the head, wrists and ankles are. Everything happens in the
head-relative, heading-normalised body frame of :mod:`matching.body_frame` (``x = Rᵀ (X − X_h)``).

**Features** ``φ(n)`` (visible joints only; nothing reads a hidden joint): the body-frame
coordinates of every visible joint but the head, the head height ``X_h,z``, and, for each lag
``L`` in ``lags_s`` (seconds), the body-frame velocity of every visible joint,
``Rᵀ (X(t + L) − X(t − L)) / 2L`` (mm/s; one-sided at the ends of the take).

**Model**: two ridge regressions on standardised inputs ``z = (φ − m) / s``, each
``\\hat y = \\bar y + W^T z`` with ``W = (Z^T Z + λ N I)^{-1} Z^T (Y − \\bar y)``:

1. *heading* (when ``heading_joints`` names a hidden left/right pair, e.g. the pelvis): the
   visible joints' heading swings with the gait (feet and hands move fore and aft), the pelvis's
   does not. The first stage learns, from ``φ_0`` (the features in the visible-joint frame
   ``R_0``), the yaw ``δ`` between the two: targets ``(cos δ, sin δ)``, ``δ̂ = atan2`` of the
   prediction, and the body frame becomes ``R = R_0 R_z(δ̂)``;
2. *hidden joints*: their body-frame offsets ``y = Rᵀ (X_h − X_o)`` from an origin joint ``o``
   (the head, or the visible joint the hidden one hangs from, below) from the features in the
   corrected frame ``R`` together with ``φ_0``; the world prediction is ``μ_h = X_o + R \\hat y_h``.

**Origins.** A hidden joint below a visible joint in the rig's tree (paper25: each toe below its
ankle; :func:`visible_ancestors`) hangs from a measured point: the IK puts that joint on its target
within ``d``, so what the prior must say is where the hidden joint sits *from there*, and the
head-relative coordinates carry the whole leg's stride besides. For such a joint the blocked
cross-validation scores both origins, ``X_head`` and ``X_a``, at every setting and keeps the
better (its σ is then the error of the offset from the ankle). On the five shared pairs it picks
the ankle for all four toes; pose model alone 53.0 / 41.4 / 103.3 / 27.1 / 18.5 →
51.0 / 40.1 / 94.9 / 24.8 / 14.6 mm (walk / sword / dance / dribble / slow walk), fused IK
42.34 / 37.84 / 68.57 / 20.52 / 13.01 → 42.34 / 37.55 / 66.80 / 20.14 / 11.76 (mean ratio to copy
0.3024 → 0.2936). The walk's right toes gain (toe_base / toe_end 47.3 / 81.8 → 43.1 / 75.5 mm)
what its left toes lose (58.9 / 95.1 → 63.1 / 100.8): the kimono take turns that foot in by ~30°
against the suit take's (a style the suit never shows; toe_base yaw in the body frame, median,
suit −89°, kimono −119°, predicted −84°), and the narrower ankle-relative σ pulls it harder to the
suit's style. Held back in session 8 for three reasons, settled in session 9: the walk's held-out
2σ coverage (82.5 %; the matched pose's σ now has the take's median misfit in quadrature,
:func:`.prior_term.matched_sigma_mm`: 91.1 %), the slow walk read without its T-pose crop (the
suit's T-pose frame moved the cross-validation; the pose model now learns the frames the reader's
T-pose rule keeps, :func:`wasou_ik.steps.prepare_ik`: 13.13 → 12.83 mm, the bare rig 13.37), and
the dance's IK speed (fused over matched 1.24 in session 8 on a loaded machine; 1.01-1.06 in
session 9 against main's 1.00-1.02 in the same session, bench_accuracy 1.04: the per-frame median
is unchanged; the mean IPOPT iterations 2.13 → 2.87 come from a few frames, dance 304 and sword
210, that reach IPOPT's 300 iterations before the retry from the reference). Not adopted with
it: the predicted toes put on the sphere of their bone length about the measured ankle (and the
toe end at its bone length from there), 42.43 / 37.54 / 66.74 / 20.13 / 11.77 mm and the dance's
IK 1.07 × the matched IK (the shrunk offsets are not what costs the iterations).

Measured (pose model alone, occluded MPJPE / copy baseline, five shared pairs): 0.373 without the
heading stage, 0.356 with it; adding velocity features to the heading stage did not help (0.358 to
0.377), nor did quadratic features in the second stage (0.54) or smoothing the heading over 0.5 to
2 s (0.375 to 0.42); the blocked cross-validation picks velocities only on the slow walk.

Measured in session 5 and not adopted (walk / sword / dance / dribble / slow walk, occluded MPJPE
in mm; pose model alone 53.0 / 41.4 / 103.3 / 27.1 / 18.5, fused IK 43.04 / 39.39 / 71.07 / 21.59 /
13.20 at one τ 3):

* *Control variate at the matched frame*, ``ĥ = h_suit(τ) + f(v) − f(v_suit(τ))``, i.e. ``f(v)``
  plus the suit's own residual at the matched time: alone 59.9 / 41.4 / 108.1 / 27.5 / 19.3 (half
  the residual 54.2 / 41.1 / 104.4 / 26.5 / 18.6; held-out residuals 80.1 / 58.7 / 144.1 / 43.1 /
  25.9), fused with half 44.23 / 39.31 / 71.53 / 21.56 / 13.31. The matched frame's residual hardly
  predicts the kimono frame's (least-squares shrinkage, from the truth, 0.19 / 0.56 / 0.12 / 0.40 /
  0.13), and the suit take's own check (each frame against the residuals of its nearest
  visible-feature neighbours more than 0.5 s away) gives a shrinkage of 0.00-0.09 on every pair.
* *Residual of the k nearest suit frames* in the standardised inputs added to ``f(v)``: fused, k 20,
  42.20 / 39.64 / 74.09 / 21.92 / 13.08; k 5 at half weight 41.93 / 39.47 / 72.20 / 21.73 / 13.22
  (the walk's gain is the dance's loss; the suit check as above again gives shrinkage ≈ 0).
* *Motion matching*: the mean hidden joints of the k nearest suit moments in visible-feature
  windows (±0 / 0.2 / 0.5 s, k 5 / 30) alone: 70-94 / 91-110 / 137-165 / 40-50 / 21-24 mm, far
  behind the ridge on every pair.
* *Per-take bias from the IK*: the take's mean body-frame difference between the fused IK's hidden
  joints and ``f(v)`` added to ``f(v)`` (a transductive intercept; it points along the true bias,
  cosine 0.45-0.82): 41.84 / 41.47 / 72.53 / 21.39 / 13.26 (half: 42.34 / 40.26 / 71.66 / 21.46 /
  13.22); the sword always loses. For scale: removing the true constant bias (an oracle) gives the
  walk 36.5 fused, and the truth in place of ``f(v)`` 29.2 / 22.7 / 56.7 / 9.7 / 3.2.
* *Weights per joint* in the fusion (:mod:`.prior_term`): each leg joint weighted by its ankle's
  misfit and each arm joint by its wrist's, 43.28 / 38.96 / 71.66 / 21.13 / 13.13 (walk σ coverage
  82.4 %); a matched-pose σ per joint from the take's own disagreement,
  ``\\sqrt{mean‖μ_h − X^{ref}_h‖^2 − mean σ_h^2}``, 45.50 / 39.02 / 73.50 / 22.90 / 14.91 (adopted
  instead: one such ratio per take, :func:`.prior_term.prior_disagreement`).

Measured in session 8 and not adopted (fused IK, ``evaluate``, occluded MPJPE in mm, walk / sword /
dance / dribble / slow walk; main 42.34 / 37.84 / 68.57 / 20.52 / 13.01, mean ratio to copy 0.3024):

* *every hidden joint from its nearest visible joint in the tree* as the second candidate (knees
  and hip from the ankles, elbows, shoulders and clavicles from the wrists): 42.94 / 37.56 / 66.26
  / 19.88 / 11.82 (walk right elbow 54.7 → 64.3, right knee 50.1 → 52.8, although their suit CV
  improved by 2 and 18 mm; dance left knee 112 → 85). A margin rule (the nearer origin only when
  it wins by two standard errors over the folds) keeps the walk's left toe on the head (t = −2.2)
  but not its right (−1.8), the opposite of what the walk needs;
* with the toes from their ankle: *a λ per hidden joint* from the same CV, grid up to 1: 43.06 /
  36.91 / 64.10 / 19.80 / 12.06 (walk trunk +1 to +3 mm at λ 0.3-1); on the present grid 42.34 /
  37.14 / 66.80 / 19.87 / 11.97; one λ on a grid up to 1: 43.68 / 37.55 / 64.58 / 20.14 / 11.70
  (the walk picks 0.3). The walk wants less shrinkage than its suit take's CV picks (fixed λ 0.01:
  41.35 / 39.51 / 69.82 / 21.36 / 12.07; 0.03: 41.67 / 42.00 / 66.24 / 20.43 / 11.75; the walk's
  suit CV is 70.9 mm at 0.01 against 59.5 at 0.1). The CV scored by the median error: the same
  choices on the walk (slow walk 12.12); heading λ over (1e-3, 1e-2, 1e-1, 1): 43.30 / 38.44 /
  66.92 / 20.14 / 11.33.
* *Kernel ridge on the hidden stage's residuals* (offline, on the takes as read by
  ``load_take``, the slow walk with its T-pose frame):
  an RBF kernel on the standardised inputs, bandwidth 0.5 / 1 / 2 × their median distance, λ
  1e-3 / 1e-2 / 1e-1 per training frame, chosen by the same blocked cross-validation (which
  prefers it on every pair): pose model alone 53.0 / 41.4 / 103.3 / 27.1 / 16.9 → 50.3 / 41.8 /
  107.7 / 25.5 / 17.0 mm; the dance loses what the walk and the dribble gain (the suit take's
  cross-validation does not foresee the second take's departure), so it was not fused.

Measured in session 9 (fused IK, occluded MPJPE in mm, walk / sword / dance / dribble / slow
walk; 42.34 / 37.55 / 66.80 / 20.14 / 11.76 with the toes from their ankle) and not adopted, robust
cross-validation scores (the suit take's T-pose is left out by :func:`wasou_ik.steps.prepare_ik`
instead):

* *Tukey's fence*: each setting scored on the frames whose held-out error is within
  ``Q_3 + k (Q_3 − Q_1)`` of that setting's errors (σ still from every frame): k 3 (the
  far-out fence) 41.67 / 37.55 / 65.26 / 20.14 / 11.76 (mean ratio 0.2908; the walk at λ 0.03, the
  dance at heading λ 0.1), but k 1.5 leaves every choice as it is and k 5 gives the walk back
  (42.34 / 37.55 / 65.26 / 20.14 / 11.76): the walk's gain sits on one value of k (13 frames of
  its suit take near frame 374 are 202 mm off at every setting, the fence 194 mm);
* *the median of the five fold means*: 42.34 / 37.55 / 66.80 / 20.14 / 11.46 (the slow walk's
  heading λ 0.1 → 0.01); on the uncropped slow walk it keeps the lag set but its σ (RMS over every
  frame, the T-pose's 250-740 mm included) is 96 mm against 16;
* *importance-weighted cross-validation* (each suit frame's held-out error weighted by a density
  ratio of the kimono take's visible features to the suit's, from the share of kimono frames
  among its k nearest neighbours in the pooled standardised features; offline, the choices only):
  k 10 keeps the walk's and the sword's settings and moves the dance and the dribble to the lag
  set; k 30 moves the walk to the lag set, the sword to λ 0.001 and the dribble to λ 0.03 (the
  choice follows k, and never to the walk's less shrunk λ 0.03), so it was not fused;
* *the toes from both origins averaged*, ``w μ^{head} + (1 − w) μ^{ankle}``: the pose model alone
  is worse at every w > 0 on every pair (walk toes 44 / 75 / 76 / 120 mm at w 0, 47 / 80 / 78 / 123
  at 0.5).

Where the walk's error is (session 8): from kimono frame ~280 to ~1040 (61 % of the take) the
actor walks with the head bowed 40-55° at the neck (neck → head tilt median 43°; the suit take's
p90 is 24°). There the hidden joints are 48 mm off against 34 mm elsewhere (head top 72 / 10,
neck 48 / 7, upper spine 37 / 10 mm): both priors keep the head upright and the IK leans the trunk
(hip → upper spine 18.5° against the truth's 9.4°, medians over the take) to bring the measured
head forward. With the toes curled ~35° further down than in the suit take (toe_end height,
median, 89 / 66 mm in the reconstruction against 42 / 29) and the left foot's turn above, most of the walk's
remaining error is style the suit take never shows.

The walk's head top and neck (session 11; 47.6 / 32.0 mm against 6-34 / 2-15 on the other pairs)
are the bow, not a per-take constant: the bones upper spine → neck → head → head top are 91.1 /
90.3 / 92.2 mm in the suit fit, the reconstruction and the kimono's truth alike, and the head sits
within 0.7 mm of its target. On the 740 kimono frames with the neck → head tilt above 35° (median
48° against 6° elsewhere; reconstruction 17 / 8°, pose model 18 / 10°, reference 12 / 10°) the neck
is 49 mm off against 8 and the head top 73 against 11 (trunk hip → upper spine 19.9° against the
truth's 11.9° there). Oracles on the output (walk 42.34): the take's mean body-frame error of
neck and head top removed 41.25 (with the upper spine, clavicles and shoulders 39.41); one mean
per stretch (bowed / upright, split by the truth) 39.48; the truth's neck and head top 38.36.
Nothing visible tells the bow, as the suit take has learned it: the pose model's σ (neck 16, head
top 21 mm; suit CV RMS 20 / 26) is the same in both stretches (the novelty does not flag them)
while its error there is 46 / 68 mm; in the suit take the head's forward offset from the wrists'
midpoint goes with the trunk's lean (correlation −0.42), not the neck's (−0.01), and the kimono's
bowed stretch (head 83 mm further forward of the wrists, 85 mm lower above them than in its
upright stretch) sits at the suit's 9th and 45th percentiles of those two (the upright stretch at
the 64th and 58th): poses the suit take shows, with its neck upright. A balance prior
cannot tell either: the reconstruction's centre of mass (Dempster's segment masses) sits 1.5 mm
(mean; sd 7) from the truth's, forward of the ankles' midpoint, on the bowed frames (suit spread
sd 89 mm). At equal angle weights the posture term makes the neck ~130 × dearer than the trunk per
mm² of head travel (lever 90 mm against ~590, the lean shared by three spine joints), and the neck weight re-checked on main (20: 42.34 /
37.55 / 66.80 / 20.14 / 11.76, mean ratio 0.2936; 10: 42.20 / 37.66 / 67.06 / 20.14 / 11.75,
0.2936; 5: 42.01 / 37.76 / 67.31 / 20.17 / 11.75, 0.2937) trades the walk against the sword and
the dance as in session 8: leave-one-pair-out over {5, 10, 20} keeps 20 for the walk.

Measured in session 14 and not adopted (fused IK, ``evaluate``, occluded MPJPE in mm, walk / sword /
dance / dribble / slow walk; main 41.57 / 37.37 / 66.92 / 20.12 / 11.76, mean ratio to copy 0.2920,
pose model alone 51.0 / 40.1 / 94.9 / 24.8 / 14.6): **the suit take's mirror image as more training
data** (mirrored in a vertical plane, left and right columns swapped: an actor is nearly symmetric,
and a linear map learned from one take picks up couplings that are only the phrase's). It is the
strongest lever on the dance yet seen, and wrong for one-sided acts:

* both stages on both takes, settings as chosen without it: 41.53 / 40.04 / 61.87 / 27.40 / 11.80
  (0.3114); alone 50.5 / 41.9 / **51.2** / 31.1 / 14.2 (the dance's hip 112 → 46, knees 115 / 144 →
  62 / 69 mm; the dribble's trunk 19-22 → 32-39 mm: the right-handed dribble's lean is averaged away);
* the hidden stage alone: 40.59 / 35.47 / 61.68 / 27.05 / 11.92 (0.3046); the heading stage alone:
  40.46 / 41.33 / 66.09 / 20.58 / 11.22 (0.2917); the mirror images at weight 0.25 / 0.5 in a
  weighted ridge (hidden stage, re-cross-validated): 0.3091 / 0.3118, the dribble 25.4 / 26.8;
* *centred* (the slopes from both takes, the means from the suit take alone, so a constant lean is
  kept): 40.04 / 43.01 / 61.42 / 22.55 / 12.65 (0.3005);
* mirror or not chosen per take by the same blocked cross-validation: held-out 59.45 / 29.41 / 112.77
  / 34.43 / 14.74 mm without, 60.20 / 30.71 / 93.71 / 34.54 / 13.51 with, so it picks the mirror on
  the dance and the slow walk: 41.57 / 37.37 / 59.50 / 20.12 / 13.76 (0.2944), centred 41.57 / 37.37 /
  61.42 / 20.12 / 12.65 (0.2910); the slow walk's second take loses what its suit take's
  cross-validation promised (11.76 → 12.65-13.76), and the dribble's cross-validation (34.43 against
  34.54) does not foresee that its second take loses 5-7 mm with the mirror;
* both models, per frame the one with the smaller predictive σ: 40.82 / 37.56 / 56.99 / 24.91 / 13.79
  (0.3051): the mirror model's σ is the smaller on 213 of the dribble's 264 frames, where it is worse.

The best of these per pair, chosen with the truth (walk centred 40.04, sword hidden stage 35.47, dance
per frame 56.99, dribble without 20.12, slow walk heading stage 11.22), would give a mean ratio of
0.276 against issue 10's 0.28 (the walk still 0.385). **Why the dance gains**: its second take is the
first one performed to the other side. Its visible poses are nearer the suit take's mirror image than
the suit take on 96 % of its frames (median nearest-pose distance ratio 0.44; 0.77-0.91 of the frames
the other way on the other four pairs), so a model that has seen the mirror image predicts it. That is
now found and handled in the matching (:mod:`matching.handedness`; the suit take's mirror image is
then what the pose model learns, :func:`wasou_ik.steps.suit_as_matched`): the dance's pose model alone
94.9 → 54.1 mm and its IK 66.9 → 40.8 mm, without touching the other four.

**Hyper-parameters** (``λ`` and the lag set) are chosen by blocked cross-validation in time inside
the suit take only: ``folds`` contiguous blocks, each predicted by a model fitted on the frames
more than ``gap_s`` away from it; the choice minimises the held-out mean 3-D error over the hidden
joints. The second take is never looked at.

**Uncertainty** (mm, per hidden joint ``h`` and frame ``n``): with ``e_h`` the held-out 3-D errors
at the chosen setting, ``σ_h = \\sqrt{mean_n e_h(n)^2}``, scaled by the frame's novelty
``ν(n)`` (mean distance of ``z(n)`` to its ``k`` nearest training frames, in standard units):

.. math::

    σ_h(n) = σ_h \\sqrt{α + β ν(n)^2},

where ``α, β ≥ 0`` are the least-squares fit of ``mean_h e_h(n)^2 / σ_h^2 ≈ α + β ν(n)^2`` over the
held-out frames (ν measured against the fold's own training frames). A pose unlike anything in
the suit take gets a larger σ. Measured in session 15 (``bench_accuracy.py --reverse``, README):
the fit is held down by the few held-out frames of very large ν (on ``002_09`` as the suit take, 78
of 517 at ν ≥ 12 with a relative error² of about 4 give β 0.0074), so at ν 8-12 it predicts 1.1
where those held-out frames show 1.2 and the reversed sword's kimono frames 11.5: a different
performance is worse at the same ν than a held-out stretch of the same one (walk, ν 2-3: 0.36 in
the cross-validation, 1.04 on ``131_02``), and the reversed sword's pose-model σ covers 59 % of its
errors at 2σ. Not changed: the forward pairs' output σ is in the 85-99 % band with it. Measured and
not adopted, ``α + β ν`` in place of ``α + β ν²``: fused 41.4 / 38.1 / 40.3 / 20.2 / 11.8 mm held
out (mean ratio 0.361 → 0.360), 2σ coverage 87.4 / 94.6 / 93.3 / 97.7 / 88.4 % at the shipped τ and
κ; reversed 0.423 → 0.419, coverage 85.5 / 82.2 / 84.8 / 93.1 / 88.1 % (the sword 73.8 → 82.2, the
walk 92.2 → 85.5). The suit takes' own held-out frames do not prefer it: the fit's least-squares
residual is lower at ν² on four of the ten takes (by 6-62 %) and at ν on six (by 3-28 %); and a
linear map extrapolating from its training poses errs in proportion to the distance, whose square
is what ``β ν²`` scales. An isotonic (non-decreasing, least-squares) fit of the relative error² on ν
in place of the line (no form assumed) narrows σ at low ν and covers less: 83.5 / 95.1 / 91.8 / 97.8 /
86.9 % forward (the walk below the band), 82.6 / 74.5 / 80.7 / 92.1 / 86.9 % reversed, mean ratios
0.361 and 0.421.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InputError
from ..sides import lateral_pairs
from matching.body_frame import heading_rotations, to_body, to_body_vectors


@dataclass(frozen=True)
class PoseModelSettings:
    """Candidates and protocol of the blocked cross-validation (module docstring).

    Attributes
    ----------
    ridges:
        Candidate ``λ`` of the hidden-joint stage (per training frame, on standardised features).
    ridges_heading:
        Candidate ``λ`` of the heading stage.
    lag_sets:
        Candidate sets of velocity lags in seconds (``()``: positions only).
    folds:
        Number of contiguous blocks of the suit take.
    gap_s:
        Frames within this many seconds of a held-out block are left out of its training set (at
        most a quarter of a block's length on short takes).
    neighbours:
        ``k`` of the novelty ``ν``.
    limb_origins:
        Let the cross-validation predict a hidden joint from the visible joint it hangs from
        (``origin_candidates`` of :func:`fit_pose_model`) instead of the head (module docstring).
    """

    ridges: tuple[float, ...] = (1e-3, 3e-3, 1e-2, 3e-2, 1e-1)
    ridges_heading: tuple[float, ...] = (1e-2, 1e-1)
    lag_sets: tuple[tuple[float, ...], ...] = ((), (0.1,))
    folds: int = 5
    gap_s: float = 0.5
    neighbours: int = 5
    limb_origins: bool = True


@dataclass(frozen=True)
class CvScore:
    """Held-out mean 3-D error (mm) of one candidate setting."""

    ridge: float
    lags_s: tuple[float, ...]
    mpjpe_mm: float
    ridge_heading: float = 0.0


@dataclass(frozen=True)
class PosePrediction:
    """The pose model's hidden joints for ``K`` frames.

    Attributes
    ----------
    hidden:
        Hidden joint names (columns).
    mean_mm:
        ``(K, H, 3)`` world positions ``μ_h``; NaN where a visible joint needed is missing.
    sigma_mm:
        ``(K, H)`` predictive σ (root-mean-square 3-D error) in mm; NaN with ``mean_mm``.
    novelty:
        ``(K,)`` the novelty ``ν`` of each frame.
    origin_var_mm2:
        ``(K,)`` the variance (mm² per axis) left in the body frame's origin (the reference joint)
        where it is an estimate (:func:`condition_on_estimates`), 0 where it is measured; ``None``
        when no input is an estimate.
    """

    hidden: tuple[str, ...]
    mean_mm: np.ndarray
    sigma_mm: np.ndarray
    novelty: np.ndarray
    origin_var_mm2: np.ndarray | None = None


@dataclass(frozen=True)
class PoseFeatures:
    """How features are made from a take's visible joints (module docstring)."""

    joints: tuple[str, ...]
    visible: tuple[str, ...]
    reference: str
    lags_s: tuple[float, ...]
    #: The rig's explicit ``(left, right)`` pairs (:attr:`wasou_ik.rig.Rig.sides`), used before the name rule.
    sides: tuple[tuple[str, str], ...] = ()

    def lateral_pairs(self) -> tuple[list[int], list[int]]:
        """Columns of the visible left-side joints and their right-side partners (:func:`wasou_ik.sides.lateral_pairs`,
        the rig's :attr:`sides` first)."""
        pairs = lateral_pairs(self.visible, self.visible, explicit=self.sides)
        return [self.joints.index(a) for a, _ in pairs], [self.joints.index(b) for _, b in pairs]

    def frame(self, positions_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Head positions ``(F, 3)`` and visible-joint body rotations ``R_0`` ``(F, 3, 3)``."""
        pos = np.asarray(positions_mm, float)
        left, right = self.lateral_pairs()
        head = pos[:, self.joints.index(self.reference)]
        return head, heading_rotations(head, pos[:, left], pos[:, right])

    def compute(self, positions_mm: np.ndarray, fps: float, head: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """Features ``(F, D)`` in the body frame ``rot`` from the visible joints only."""
        pos = np.asarray(positions_mm, float)
        vis = [self.joints.index(j) for j in self.visible]
        limbs = [self.joints.index(j) for j in self.visible if j != self.reference]
        parts = [to_body(pos[:, limbs], head, rot).reshape(len(pos), -1), head[:, 2:3]]
        n = len(pos)
        for lag in self.lags_s:
            step = max(1, int(round(lag * fps)))
            ahead = np.minimum(np.arange(n) + step, n - 1)
            behind = np.maximum(np.arange(n) - step, 0)
            dt = np.maximum(ahead - behind, 1) / float(fps)
            vel = (pos[ahead][:, vis] - pos[behind][:, vis]) / dt[:, None, None]
            parts.append(to_body_vectors(vel, rot).reshape(n, -1))
        return np.concatenate(parts, axis=1)


def _yaw(vectors: np.ndarray) -> np.ndarray:
    return np.arctan2(vectors[..., 1], vectors[..., 0])


def _turn(rot: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``R R_z(δ)`` for ``(F, 3, 3)`` rotations and ``(F,)`` angles."""
    c, s = np.cos(delta), np.sin(delta)
    rz = np.zeros((len(delta), 3, 3))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s, s, c, 1.0
    return rot @ rz


@dataclass(frozen=True)
class _Linear:
    """Standardisation and ridge weights of one linear map ``y = ȳ + ((φ − m)/s) W``."""

    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray
    output_mean: np.ndarray

    @classmethod
    def fit(cls, phi: np.ndarray, y: np.ndarray, lam: float) -> "_Linear":
        m, s = _standardise(phi)
        w, ym = _ridge((phi - m) / s, y, lam)
        return cls(m, s, w, ym)

    def z(self, phi: np.ndarray) -> np.ndarray:
        return (phi - self.mean) / self.scale

    def __call__(self, phi: np.ndarray) -> np.ndarray:
        return np.einsum("ni,ij->nj", self.z(phi), self.weights) + self.output_mean


@dataclass(frozen=True)
class _Maps:
    """The two fitted stages: heading correction (optional) and hidden joints."""

    heading: _Linear | None
    hidden: _Linear

    def frames(self, phi0: np.ndarray, rot0: np.ndarray) -> np.ndarray:
        """Corrected body rotations ``R = R_0 R_z(δ̂)``."""
        return _corrected(self.heading, phi0, rot0)


def _corrected(heading: _Linear | None, phi0: np.ndarray, rot0: np.ndarray) -> np.ndarray:
    """``R_0 R_z(δ̂)`` with ``δ̂ = atan2`` of the heading stage's ``(cos, sin)`` (``R_0`` without one)."""
    if heading is None:
        return rot0
    cs = heading(phi0)
    return _turn(rot0, np.arctan2(cs[:, 1], cs[:, 0]))


def _stage_inputs(feat: PoseFeatures, pos: np.ndarray, fps: float, head: np.ndarray, rot: np.ndarray,
                  phi0: np.ndarray, corrected: bool) -> np.ndarray:
    """Inputs of the hidden-joint stage: features in the corrected frame, plus ``φ_0`` when corrected."""
    if not corrected:
        return phi0
    return np.concatenate([feat.compute(pos, fps, head, rot), phi0], axis=1)


def _fit_maps(feat: PoseFeatures, pos: np.ndarray, fps: float, head: np.ndarray, rot0: np.ndarray, phi0: np.ndarray,
              hidden_cols: list[int], delta: np.ndarray | None, rows: np.ndarray, lam_heading: float,
              lam: float, origin_cols: list[int]) -> _Maps:
    """Both stages fitted on ``rows``; output ``k`` is joint ``hidden_cols[k]`` relative to joint
    ``origin_cols[k]`` in the body frame, ``Rᵀ (X_h − X_o)``."""
    heading = None
    rot = rot0[rows]
    if delta is not None:
        heading = _Linear.fit(phi0[rows], np.stack([np.cos(delta[rows]), np.sin(delta[rows])], axis=1), lam_heading)
        rot = _corrected(heading, phi0[rows], rot0[rows])
    x = _stage_inputs(feat, pos[rows], fps, head[rows], rot, phi0[rows], heading is not None)
    y = _targets(pos[rows], hidden_cols, origin_cols, rot).reshape(len(rows), -1)
    return _Maps(heading, _Linear.fit(x, y, lam))


def _targets(pos: np.ndarray, hidden_cols: list[int], origin_cols: list[int], rot: np.ndarray) -> np.ndarray:
    """``(F, H, 3)`` body-frame offsets ``Rᵀ (X_h − X_o)`` of the hidden joints from their origins."""
    return to_body_vectors(pos[:, hidden_cols] - pos[:, origin_cols], rot)


def visible_ancestors(joints: tuple[str, ...], parents: tuple[str | None, ...],
                      visible: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
    """For every hidden joint below a visible joint in the tree ``parents`` (each joint's parent
    name, ``None`` at the root), that nearest visible ancestor: the candidate origin of
    :func:`fit_pose_model` besides the reference (paper25: each toe its ankle; the head top's is
    the head, the reference itself). Hidden joints with no visible ancestor are left out."""
    joints, visible = tuple(joints), set(visible)
    parent = dict(zip(joints, parents))
    out: dict[str, tuple[str, ...]] = {}
    for h in joints:
        if h in visible:
            continue
        p = parent.get(h)
        while p is not None and p not in visible:
            p = parent.get(p)
        if p is not None:
            out[h] = (p,)
    return out


def _predict_maps(maps: _Maps, feat: PoseFeatures, pos: np.ndarray, fps: float, head: np.ndarray, rot0: np.ndarray,
                  phi0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body-frame hidden joints ``(F, 3H)``, their frames ``(F, 3, 3)`` and standardised inputs."""
    rot = maps.frames(phi0, rot0)
    x = _stage_inputs(feat, pos, fps, head, rot, phi0, maps.heading is not None)
    return maps.hidden(x), rot, maps.hidden.z(x)


def _ridge(z: np.ndarray, y: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """``(W, ȳ)`` of ridge regression on already standardised ``z``.

    The products are ``einsum`` (no threaded BLAS): on a loaded machine a threaded BLAS spends
    25× longer waiting than computing on these small matrices.
    """
    ym = y.mean(axis=0)
    a = np.einsum("ni,nj->ij", z, z) + lam * len(z) * np.eye(z.shape[1])
    return np.linalg.solve(a, np.einsum("ni,nj->ij", z, y - ym)), ym


def _standardise(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    m = phi.mean(axis=0)
    s = phi.std(axis=0)
    return m, np.where(s > 1e-9, s, 1.0)


def _novelty(tree: cKDTree, z: np.ndarray, k: int, skip_self: bool = False) -> np.ndarray:
    """Mean distance of each row of ``z`` to its ``k`` nearest training rows (NaN rows → NaN)."""
    out = np.full(len(z), np.nan)
    ok = np.isfinite(z).all(axis=1)
    if ok.any():
        kk = min(k + int(skip_self), tree.n)
        d, _ = tree.query(z[ok], k=kk)
        d = np.atleast_2d(d.T).T if kk == 1 else d
        out[ok] = d[:, int(skip_self):].mean(axis=1)
    return out


def _blocks(n: int, folds: int, gap: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(train, test) row indices of contiguous blocked folds with a gap."""
    edges = np.linspace(0, n, folds + 1).astype(int)
    out = []
    for k in range(folds):
        a, b = edges[k], edges[k + 1]
        test = np.arange(a, b)
        train = np.r_[0:max(0, a - gap), min(n, b + gap):n].astype(int)
        out.append((train, test))
    return out


@dataclass(frozen=True)
class PoseModel:
    """The fitted pose model (module docstring); :func:`fit_pose_model` makes one.

    Attributes
    ----------
    features:
        The feature recipe (joints, visible joints, reference joint, chosen lags).
    hidden:
        Hidden joints predicted (output columns).
    heading_joints:
        The hidden ``(left, right)`` pair whose heading the first stage learns, or ``None``.
    ridge, ridge_heading:
        The chosen ``λ`` of the two stages.
    maps:
        The fitted stages.
    sigma_mm:
        ``(H,)`` held-out RMS 3-D error per hidden joint.
    novelty_fit:
        ``(α, β)`` of the novelty scaling.
    train_z:
        Standardised training inputs of the hidden-joint stage (for ``ν``).
    neighbours:
        ``k`` of ``ν``.
    cv:
        Held-out score of every candidate setting.
    cv_error_mm:
        ``(N, H)`` held-out 3-D errors at the chosen setting (NaN for frames without features).
    origins:
        ``(H,)`` the visible joint each hidden joint is predicted from (``μ_h = X_o + R ŷ_h``; the
        reference joint unless the cross-validation chose a nearer one; empty: the reference).
    """

    features: PoseFeatures
    hidden: tuple[str, ...]
    heading_joints: tuple[str, str] | None
    ridge: float
    ridge_heading: float
    maps: _Maps
    sigma_mm: np.ndarray
    novelty_fit: tuple[float, float]
    train_z: np.ndarray
    neighbours: int
    cv: tuple[CvScore, ...]
    cv_error_mm: np.ndarray
    origins: tuple[str, ...] = ()

    def origin_cols(self) -> list[int]:
        """Columns (model joint order) of each hidden joint's origin."""
        joints = self.features.joints
        if not self.origins:
            return [joints.index(self.features.reference)] * len(self.hidden)
        return [joints.index(o) for o in self.origins]

    def world(self, positions_mm: np.ndarray, rot: np.ndarray, body_mm: np.ndarray) -> np.ndarray:
        """``(F, H, 3)`` world positions ``X_o + R y`` of body-frame offsets ``(F, H, 3)`` (origins from ``positions_mm``)."""
        return np.asarray(positions_mm, float)[:, self.origin_cols()] + np.einsum("fik,fpk->fpi", rot, body_mm)

    def predict(self, positions_mm: np.ndarray, fps: float,
                input_sigma_mm: np.ndarray | None = None) -> PosePrediction:
        """Hidden joints of ``(K, J, 3)`` positions in the model's joint order (hidden columns unread).

        ``input_sigma_mm`` ``(K, V)`` (the visible joints in :attr:`PoseFeatures.visible` order):
        the σ (3-D RMS, mm) of each visible sample that is an estimate (a gap fill), 0 where it
        is measured, ``inf`` where it is unknown. Frames with an estimated input are conditioned on
        it as a noisy observation (:func:`condition_on_estimates`); every other frame's prediction
        is the plain model's, bit for bit.
        """
        pos = np.asarray(positions_mm, float)
        if pos.ndim != 3 or pos.shape[1] != len(self.features.joints):
            raise InputError("pose model", "positions",
                             f"expected (frames, {len(self.features.joints)}, 3), got {pos.shape}")
        masked = pos.copy()
        masked[:, [self.features.joints.index(h) for h in self.hidden]] = np.nan
        head, rot0 = self.features.frame(masked)
        phi0 = self.features.compute(masked, fps, head, rot0)
        y, rot, z = _predict_maps(self.maps, self.features, masked, fps, head, rot0, phi0)
        body = y.reshape(len(pos), len(self.hidden), 3)
        mean = self.world(masked, rot, body)
        nu = _novelty(cKDTree(self.train_z), z, self.neighbours)
        a, b = self.novelty_fit
        sigma = self.sigma_mm[None, :] * np.sqrt(a + b * nu**2)[:, None]
        origin = None
        if input_sigma_mm is not None:
            mean, sigma, origin = condition_on_estimates(self, masked, fps, input_sigma_mm, mean, sigma, z)
        bad = ~np.isfinite(mean).all(axis=2) | ~np.isfinite(sigma)
        mean[bad] = np.nan
        sigma = np.where(bad, np.nan, sigma)
        return PosePrediction(hidden=self.hidden, mean_mm=mean, sigma_mm=sigma, novelty=nu, origin_var_mm2=origin)


#: Largest input σ (mm) used in the conditioning: an unknown (``inf``) estimate is this uncertain,
#: i.e. marginalised in effect (a body is ~2000 mm; the cap keeps the normal equations finite).
UNKNOWN_INPUT_SIGMA_MM = 1e4

#: Offset (mm) of the finite differences of the features and of the body frame in the conditioning.
_STEP_MM = 1.0


def condition_on_estimates(model: PoseModel, positions_mm: np.ndarray, fps: float, input_sigma_mm: np.ndarray,
                           mean_mm: np.ndarray, sigma_mm: np.ndarray,
                           z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hidden joints given visible inputs some of which are estimates (gap fills) with a σ.

    The hidden-joint stage is a linear-Gaussian model: standardised inputs ``z ~ N(0, C)`` with
    ``C = ZᵀZ/N + λI`` (the ridge's own regularised covariance of the suit take's inputs) and
    ``y = ȳ + Wᵀz``. An estimated visible joint ``j`` is its true position plus an error ``e_j``,
    one 3-D offset over its gap, ``e_j ~ N(0, σ_j²/3 · I)``; linearised (finite differences of
    ``_STEP_MM``), the observed inputs are ``ẑ = z + J e`` and the world prediction
    ``μ = X_h + R y`` moves by ``K e`` at fixed ``y`` (the head is the origin, the wrists and
    ankles turn the heading ``R``). Then, exactly for this model,

    .. math::

        P_e = (Σ_e^{-1} + Jᵀ C^{-1} J)^{-1}, \\qquad ê = P_e Jᵀ C^{-1} ẑ, \\qquad
        μ = μ(ẑ − J ê) − K ê,

    the inputs' errors that the suit take's covariance makes likely (e.g. a filled head that puts
    every measured limb where this actor's limbs never sit is moved back), and the remaining error
    adds ``tr(M_h P_e M_hᵀ)`` to ``σ_h²`` with ``M = R Wᵀ J + K``. With ``σ_j = 0`` nothing
    changes; with ``σ_j → ∞`` the joint's inputs are marginalised. ``input_sigma_mm`` ``(K, V)``
    (0 = measured, ``inf`` = unknown, capped at :data:`UNKNOWN_INPUT_SIGMA_MM`); the other arrays
    are :meth:`PoseModel.predict`'s (``mean_mm`` ``(K, H, 3)``, ``sigma_mm`` ``(K, H)``, ``z`` the
    standardised inputs). Returns the new mean and σ (copies), and ``(K,)`` the variance per axis
    left in the origin, ``tr(P_e^{(ref)}) / 3`` (mm², the reference joint's block of ``P_e``; 0 where
    the reference joint is measured): the part of every hidden joint's error that is one common
    offset, which the IK's prior term lets it take (:func:`.prior_term.prior_residuals`).
    """
    feat, maps = model.features, model.maps
    vis = list(feat.visible)
    sig_in = np.asarray(input_sigma_mm, float)
    if sig_in.shape != (len(positions_mm), len(vis)):
        raise InputError("pose model", "input_sigma_mm", f"expected {(len(positions_mm), len(vis))}, got {sig_in.shape}")
    sig_in = np.where(np.isnan(sig_in), 0.0, np.minimum(sig_in, UNKNOWN_INPUT_SIGMA_MM))
    rows = np.flatnonzero((sig_in > 0).any(axis=1) & np.isfinite(mean_mm).all(axis=(1, 2)))
    mean, sigma = np.array(mean_mm), np.array(sigma_mm)
    origin = np.zeros(len(positions_mm))
    ref_v = vis.index(feat.reference)
    pos = np.asarray(positions_mm, float)
    if len(rows) == 0:
        return mean, sigma, origin
    n_h = len(model.hidden)
    lin = maps.hidden
    n_train, dim = model.train_z.shape
    c = np.einsum("ni,nj->ij", model.train_z, model.train_z) / n_train + model.ridge * np.eye(dim)
    c_inv = np.linalg.inv(c)
    # body-frame prediction at the observed inputs, for K (μ's change at fixed y)
    head, rot0 = feat.frame(pos)
    phi0 = feat.compute(pos, fps, head, rot0)
    y_body, rot, _ = _predict_maps(maps, feat, pos, fps, head, rot0, phi0)
    y_body = y_body.reshape(len(pos), n_h, 3)
    jac = np.zeros((len(rows), dim, 3 * len(vis)))
    kmat = np.zeros((len(rows), 3 * n_h, 3 * len(vis)))
    for v, name in enumerate(vis):
        col = feat.joints.index(name)
        for ax in range(3):
            moved = pos.copy()
            moved[:, col, ax] += _STEP_MM
            h2, r02 = feat.frame(moved)
            p02 = feat.compute(moved, fps, h2, r02)
            r2 = maps.frames(p02, r02)
            x2 = _stage_inputs(feat, moved, fps, h2, r2, p02, maps.heading is not None)
            jac[:, :, 3 * v + ax] = (lin.z(x2)[rows] - z[rows]) / _STEP_MM
            mu2 = model.world(moved[rows], r2[rows], y_body[rows])
            mu1 = model.world(pos[rows], rot[rows], y_body[rows])
            kmat[:, :, 3 * v + ax] = ((mu2 - mu1) / _STEP_MM).reshape(len(rows), -1)
    for i, r in enumerate(rows):
        est = np.flatnonzero(sig_in[r] > 0)
        cols = np.concatenate([[3 * v, 3 * v + 1, 3 * v + 2] for v in est])
        jr = jac[i][:, cols]
        if not (np.isfinite(jr).all() and np.isfinite(kmat[i][:, cols]).all() and np.isfinite(z[r]).all()):
            continue
        prior_prec = np.repeat(3.0 / sig_in[r, est] ** 2, 3)
        jc = c_inv @ jr
        p_e = np.linalg.inv(np.diag(prior_prec) + jr.T @ jc)
        e_hat = p_e @ (jc.T @ z[r])
        # μ(ẑ − J ê) − K ê, in the body frame then turned into the world
        dy = -(lin.weights.T @ (jr @ e_hat)).reshape(n_h, 3)
        mean[r] = mean_mm[r] + (rot[r] @ dy.T).T - (kmat[i][:, cols] @ e_hat).reshape(n_h, 3)
        wj = (lin.weights.T @ jr).reshape(n_h, 3, -1)
        m = np.einsum("ik,hkc->hic", rot[r], wj) + kmat[i][:, cols].reshape(n_h, 3, -1)
        extra = np.einsum("hic,cd,hid->h", m, p_e, m)
        sigma[r] = np.sqrt(sigma_mm[r] ** 2 + extra)
        if ref_v in est:
            k = 3 * int(np.flatnonzero(est == ref_v)[0])
            origin[r] = float(np.trace(p_e[k:k + 3, k:k + 3])) / 3.0
    return mean, sigma, origin


def fit_pose_model(positions_mm: np.ndarray, fps: float, joints: tuple[str, ...], visible: tuple[str, ...],
                   reference: str, settings: PoseModelSettings | None = None,
                   heading_joints: tuple[str, str] | None = None,
                   sides: tuple[tuple[str, str], ...] = (),
                   origin_candidates: Mapping[str, tuple[str, ...]] | None = None) -> PoseModel:
    """Fit the pose model on a suit take's ``(N, J, 3)`` positions (every joint measured).

    ``sides``: the rig's explicit left/right pairs (:attr:`wasou_ik.rig.Rig.sides`) for the body frame.
    ``origin_candidates``: per hidden joint, visible joints it may be predicted from besides the
    reference (:func:`visible_ancestors` of the rig's tree); with ``settings.limb_origins`` the
    cross-validation picks one per joint (module docstring).

    ``heading_joints`` (two hidden joints, left then right, e.g. the pelvis pair) turn on the
    learned heading correction. Frames where a feature or a hidden joint is missing are left out
    of the fit. Raises :class:`InputError` when the visible joints have no left/right pair (no
    heading) or too few complete frames remain for the cross-validation.
    """
    st = settings or PoseModelSettings()
    joints, visible = tuple(joints), tuple(visible)
    if reference not in visible:
        raise InputError("pose model", "reference", f"reference joint {reference!r} is not visible")
    hidden = tuple(j for j in joints if j not in visible)
    hcols = [joints.index(h) for h in hidden]
    # every (hidden joint, origin) pair the cross-validation scores; the reference first
    extra = (origin_candidates or {}) if st.limb_origins else {}
    pairs = [(h, o) for h in hidden for o in (reference,) + tuple(
        o for o in extra.get(h, ()) if o in visible and o != reference)]
    pair_h = [joints.index(h) for h, _ in pairs]
    pair_o = [joints.index(o) for _, o in pairs]
    of_joint = [[k for k, (h2, _) in enumerate(pairs) if h2 == h] for h in hidden]
    if heading_joints is not None and any(j not in hidden for j in heading_joints):
        raise InputError("pose model", "heading_joints", f"{list(heading_joints)} must be hidden joints")
    pos = np.asarray(positions_mm, float)
    cands: list[CvScore] = []
    best = None
    short: list[str] = []  # the lag sets left out for want of frames
    for lags in st.lag_sets:
        feat = PoseFeatures(joints=joints, visible=visible, reference=reference, lags_s=tuple(lags),
                            sides=tuple(sides))
        if not feat.lateral_pairs()[0]:
            raise InputError("pose model", "visible", "no left/right pair among the visible joints: no heading")
        head, rot0 = feat.frame(pos)
        phi0 = feat.compute(pos, fps, head, rot0)
        delta = None
        if heading_joints is not None:
            lat = pos[:, joints.index(heading_joints[0])] - pos[:, joints.index(heading_joints[1])]
            delta = _yaw(lat) - _yaw(rot0[:, :, 0])
        ok = np.isfinite(phi0).all(axis=1) & np.isfinite(pos[:, hcols]).all(axis=(1, 2))
        if delta is not None:
            ok &= np.isfinite(delta)
        rows = np.flatnonzero(ok)
        need = max(8 * phi0.shape[1], 10 * st.folds)  # 8 frames per feature, 10 per fold
        if len(rows) < need:  # this lag set has too many features for so short a take: the others compete
            short.append(f"lags {tuple(lags)}: {len(rows)} complete frames for {phi0.shape[1]} features, "
                         f"at least {need} needed")
            continue
        # the gap never takes more than half of the training frames away (short suit takes)
        gap = min(int(round(st.gap_s * fps)), len(rows) // (4 * st.folds))
        for lam_h in (st.ridges_heading if delta is not None else (0.0,)):
            for lam in st.ridges:
                err_pairs = np.full((len(pos), len(pairs)), np.nan)
                for train, test in _blocks(len(rows), st.folds, gap):
                    tr, te = rows[train], rows[test]
                    maps = _fit_maps(feat, pos, fps, head, rot0, phi0, pair_h, delta, tr, lam_h, lam, pair_o)
                    y, rot, _ = _predict_maps(maps, feat, pos[te], fps, head[te], rot0[te], phi0[te])
                    truth = _targets(pos[te], pair_h, pair_o, rot)
                    err_pairs[te] = np.linalg.norm(y.reshape(len(te), -1, 3) - truth, axis=2)
                # each hidden joint from the origin it is best predicted from at this setting
                pick = [ks[int(np.argmin(np.nanmean(err_pairs[rows][:, ks], axis=0)))] for ks in of_joint]
                err = err_pairs[:, pick]
                score = float(np.nanmean(err))
                cands.append(CvScore(ridge=float(lam), lags_s=tuple(lags), mpjpe_mm=score, ridge_heading=float(lam_h)))
                if best is None or score < best[0]:
                    best = (score, lam, lam_h, feat, head, rot0, phi0, delta, rows, err, pick)
    if best is None:
        raise InputError("pose model", "suit take", "too few complete frames to learn the pose model from ("
                         + "; ".join(short) + ")")
    _, lam, lam_h, feat, head, rot0, phi0, delta, rows, err, pick = best
    ocols = [pair_o[k] for k in pick]
    gap = min(int(round(st.gap_s * fps)), len(rows) // (4 * st.folds))
    sigma = np.sqrt(np.nanmean(err[rows] ** 2, axis=0))
    # novelty of every held-out frame against its own fold's training frames
    nu = np.full(len(pos), np.nan)
    for train, test in _blocks(len(rows), st.folds, gap):
        tr, te = rows[train], rows[test]
        maps = _fit_maps(feat, pos, fps, head, rot0, phi0, hcols, delta, tr, lam_h, lam, ocols)
        z_tr = _predict_maps(maps, feat, pos[tr], fps, head[tr], rot0[tr], phi0[tr])[2]
        z_te = _predict_maps(maps, feat, pos[te], fps, head[te], rot0[te], phi0[te])[2]
        nu[te] = _novelty(cKDTree(z_tr), z_te, st.neighbours)
    r2 = np.mean(err[rows] ** 2 / sigma[None, :] ** 2, axis=1)
    a, b = _nonneg_line(nu[rows] ** 2, r2)
    maps = _fit_maps(feat, pos, fps, head, rot0, phi0, hcols, delta, rows, lam_h, lam, ocols)
    z = _predict_maps(maps, feat, pos[rows], fps, head[rows], rot0[rows], phi0[rows])[2]
    return PoseModel(features=feat, hidden=hidden, heading_joints=heading_joints, ridge=float(lam),
                     ridge_heading=float(lam_h), maps=maps, sigma_mm=sigma, novelty_fit=(a, b), train_z=z,
                     neighbours=st.neighbours, cv=tuple(cands), cv_error_mm=err,
                     origins=tuple(joints[c] for c in ocols))


def _nonneg_line(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares ``y ≈ α + β x`` with ``α, β ≥ 0`` (the constrained optimum of a 2-parameter fit)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    a_mat = np.stack([np.ones_like(x), x], axis=1)
    coef, *_ = np.linalg.lstsq(a_mat, y, rcond=None)
    if coef[0] >= 0 and coef[1] >= 0:
        return float(coef[0]), float(coef[1])
    options = [(float(max(y.mean(), 0.0)), 0.0)]
    xx = float(x @ x)
    if xx > 0:
        options.append((0.0, float(max(x @ y / xx, 0.0))))
    return min(options, key=lambda c: float(np.sum((c[0] + c[1] * x - y) ** 2)))
