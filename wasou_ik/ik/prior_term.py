"""The pose-model prior term of the IK objective, and how strongly it pulls.

Two priors decide the hidden joints: the matched suit pose (the posture term ``P`` of
:mod:`.posture`, joint angles near ``θ_ref``) and the pose model of :mod:`.pose_model` (hidden joint
positions near ``μ_h(n)`` with predictive σ ``σ^{pm}_h(n)``). The objective of :mod:`.problem` adds

.. math::

    Q(x) = \\sum_{h ∈ J∖J'} \\frac{‖X_h(x) − μ_h(n)‖^2}{s_h(n)^2}, \\qquad
    \\frac{1}{s_h(n)^2} = \\frac{1}{τ^2\\, σ^{pm}_h(n)^2} \\cdot \\frac{σ^{mp}(n)^2}{\\overline{σ^{mp}}^2},

a weighted sum of squares like the rest of the objective (so the Levenberg-Marquardt predictor of
:mod:`.per_frame` sees it too). The weights come from the two priors' uncertainties, never from
the truth:

* ``σ^{pm}_h(n)``: the pose model's held-out error of joint ``h`` on the suit take (blocked
  cross-validation in time), scaled by how novel frame ``n``'s visible pose is;
* ``σ^{mp}(n)``: the matched pose's uncertainty from the match quality, the mean distance of the
  visible limbs of the head-aligned, re-oriented reference pose from the kimono's measured ones
  (:func:`match_misfit_mm`; the IK must move them that far, and the hidden joints with them),
  relative to its median over the take ``\\overline{σ^{mp}}``: where the matched pose fits badly
  the pose model pulls harder, where it fits well the posture term keeps its say;
* ``τ = τ_0 / \\sqrt{r}``: how far the pose model's σ is stretched against the posture term's implied
  stiffness. ``τ_0`` is one global number chosen leave-one-pair-out on the five shared pairs
  (``scripts/bench_accuracy.py`` prints the held-out choice per pair); ``r`` is the take's
  *disagreement* between the two priors in units of the pose model's σ (:func:`prior_disagreement`),

  .. math::

      r = \\max\\Big(1,\\ \\operatorname{median}_{n,h} \\frac{‖μ_h(n) − X^{ref}_h(n)‖}{σ^{pm}_h(n)}\\Big),

  with ``X^{ref}`` the IK's reference pose (the re-oriented matched suit pose). The pose model's σ
  is calibrated on the suit take; where the two priors disagree by more than it explains, the rest
  is the matched pose's error, so the pose model pulls harder (its weight ``∝ r``). Nothing here
  reads the second take's hidden joints. Measured (five pairs, occluded MPJPE walk / sword / dance /
  dribble / slow walk; ``r`` 1.00 / 3.93 / 1.26 / 1.02 / 1.49): one τ for every take (3) gave
  43.04 / 39.39 / 71.07 / 21.59 / 13.20 mm (mean ratio to copy 0.3115; a single τ of 0.5 / 1 / 2 /
  4 / 6: 0.348 / 0.334 / 0.318 / 0.312 / 0.317, the sword best at τ ≤ 1 where the other four want
  4 to 6: the swordplay takes do not repeat one act, copy 213 mm, so its matched pose is far off);
  ``τ_0 / \\sqrt{r}`` at ``τ_0`` 4 / 4.5 / 5 / 6: 0.3084 / 0.3081 / 0.3082 / 0.3094. With
  ``τ_0 / r`` (weight ``∝ r^2``) the mean was as good (0.3076 at ``τ_0`` 5), but the sword's τ fell
  to 1.3, where the Levenberg-Marquardt predictor of :mod:`.per_frame` ends 70 % of its frames
  instead of 92 % and its median IK time per frame trebled (1.5 → 5.0 ms, same run).

Measured in session 8 (with the toes predicted from their ankle, :mod:`.pose_model`; 42.34 /
37.55 / 66.80 / 20.14 / 11.76 mm) and not adopted: the pose-model weight ``1/s_h²`` × 2.25 / × 0.45
in the frames the matching flags doubtful (a second match-quality signal beside the misfit):
42.70 / 36.82 / 65.77 / 20.11 / 11.75 and 42.51 / 39.50 / 67.77 / 20.17 / 11.78 (the walk loses
both ways). For the output σ: the matched pose's σ shaped per joint, ``κ c_h σ^{mp}(n)`` with
``c_h`` the suit take's held-out RMS error of copying joint ``h`` from the look-alike training
frame (mean 1; neck 0.14-0.24, toes 1.5-2.3): walk coverage 82.7 % held out (83.1 % at the
shipped τ, κ; the bowed head makes the walk's neck and head top miss); the two priors' spread
added, ``σ_h² + w(1 − w) ‖μ_h − X^{ref}_h‖²`` with ``w`` the pose model's share of the product:
walk 85.1 % but sword 99.3 % held out.

Measured in session 9 (toes from their ankle, the matched pose's σ of :func:`matched_sigma_mm`;
42.34 / 37.55 / 66.80 / 20.14 / 11.76 mm, mean ratio 0.2936) and not adopted:

* *a disagreement per hidden joint*, ``τ_h = τ_0 / \\sqrt{r_h}`` with ``r_h`` the median over
  frames of ``‖μ_h − X^{ref}_h‖ / σ^{pm}_h`` (1.0-1.5 on the walk's trunk and arms, 1.7-11.6 on
  the toes of every pair, whose reference lies as far off as its ankle): 42.45 / 37.24 / 64.64 /
  20.36 / 11.87 (mean 0.2927; the walk's right toes gain 2-3 mm, its turned-in left toes lose 4-6);
* *the weight's misfit factor in the σ's own form*, ``\\sqrt{(σ^{mp}/\\overline{σ^{mp}})^2 + 1} / \\sqrt 2``
  in place of ``σ^{mp}/\\overline{σ^{mp}}``: 42.40 / 37.07 / 67.36 / 20.15 / 11.75 (mean 0.2937);
* *the head height above the take's own floor* (the kimono's input heights shifted by the
  ankles' 1 % drop from the suit take, :func:`.floor.floor_shift_mm`, −1 to −7 mm on the five
  pairs): 42.34 / 37.56 / 66.87 / 19.99 / 11.89;
* for scale, offline on the outputs (not a reconstruction: bone lengths break): the fused joints
  moved 20 % of the way to ``μ_h`` give 41.74 / 36.52 / 65.24 / 20.18 / 12.04, a Gaussian
  smoothing in time of 0.03 s 42.15 / 37.35 / 65.94 / 20.07 / 11.99.

A joint or frame without a prediction (a visible joint missing) gets weight 0: the IK of that
frame is exactly the matched-pose IK.

**Gap-filled inputs.** A filled visible sample is an estimate with its cross-validated σ
(:mod:`wasou_ik.gap_filling`), not a measurement: the frame's prediction is conditioned on it as
a noisy observation (:func:`.pose_model.condition_on_estimates`, exact for the linear-Gaussian
model), which moves a filled head (the body frame's origin) back where the measured limbs say it
is and adds the inputs' remaining uncertainty to ``σ^{pm}``. What is left of a filled origin's
error, variance ``v_o(n)`` per axis (the posterior's block of the reference joint), moves every
predicted joint by the same vector, so ``Q`` lets the means share one offset ``t`` (per frame,
``t ~ N(0, γ I)``) and takes its minimum over ``t`` in closed form (:func:`prior_residuals`):

.. math::

    Q = \\min_t \\sum_h \\frac{‖X_h − μ_h − t‖^2}{s_h^2} + \\frac{‖t‖^2}{γ}, \\qquad
    γ(n) = \\Big(\\frac{τ\\,\\overline{σ^{mp}}}{σ^{mp}(n)}\\Big)^2 v_o(n)

(:func:`prior_shift_var`: the offset scaled like ``s_h``, so it is held as loosely, for its σ, as
each joint's own error). The pose model then says where the hidden joints sit relative to each
other, and the measured wrists and ankles, through the skeleton, where the whole body is.
``γ = 0`` (a measured head) is the plain term, to the bit. The coupled form is built only for a
take that has a filled head somewhere (:class:`.problem.FrameModel` ``shared_shift``, chosen by
:func:`wasou_ik.steps.solve_ik` from :meth:`.solution.IKProblem.has_prior_shift`): through ``d̄``
every residual depends on every hidden joint, which made the IK about a quarter slower per frame
on all five shared pairs when it was built for every take; a take without a filled head keeps
the plain model, its figures bit-identical and its speed unchanged. Measured on ``bench_gaps`` (rise of the occluded MPJPE over the
full take, seeds 0-4): the slow walk
+11.8 / +12.1 / +15.6 / +0.9 / +7.0 % → +9.1 / +10.0 / +15.8 / +0.3 / +9.1 %, the dribble
+18.3 / +4.1 / +5.8 / +29.1 / +17.5 → +18.9 / +4.3 / +5.8 / +28.9 / +17.9, the sword's medians +3.4 → +3.9,
the dance's +7.5 → +7.1, the walk's +2.2 → +2.3 (README, gaps section); an
offset free on every frame with a filled head (``γ = ∞``) +8.8 / +9.9 / +16.1 / +2.0 / +13.6 on the
slow walk and +20.7 / +5.5 / +6.2 / +29.0 / +19.2 on the dribble.

**Re-anchoring at the IK's own head** (:func:`wasou_ik.steps.reanchor`, session 12). The shared
offset lets the means move with what is left of the filled head's error, but the prediction itself
(the body frame, the features, the origin) is still made at the fill. The IK's solve places the head
from the measured wrists and ankles through the skeleton and both priors; on the frames whose head
is filled the prior is predicted again with that solved head ``X̂_head = X_head(x^{(1)})`` as the
head input (still conditioned on as an estimate with the fill's σ, :meth:`PosePrior.reanchored`), and
those frames alone are solved again, each from its first solution; every other frame keeps its
first solve to the bit (a take without a filled head is not touched: ``evaluate`` on the five shared
pairs is bit-identical). It is one step of the fixed point ``X_head = X_head(x^*(μ(X_head)))``: a
second step moves every seed of ``bench_gaps`` on the slow walk and the dribble by at most 0.2
points (slow walk seeds 0 / 1 +9.2 / +9.2 → +9.1 / +9.0 %, the medians +9.2 → +9.1 and +13.0 → +13.0). Measured (``bench_gaps``, rise in
%, seeds 0-4, main 2250d3c → this): walk +0.9 / +5.8 / +2.4 / +2.3 / +1.6 → +0.9 / +5.8 / +2.3 / +2.3
/ +1.6 (median +2.3), sword +2.6 / +7.7 / +3.9 / +2.3 / +6.0 → +2.5 / +7.9 / +3.7 / +2.3 / +6.1 (+3.9 →
+3.7), dance +14.6 / +5.0 / +25.5 / +7.9 / +6.0 → +14.6 / +4.9 / +25.4 / +8.0 / +5.8 (+7.9 → +8.0),
dribble +21.6 / +3.1 / +5.4 / +29.3 / +12.9 → +21.2 / +3.1 / +5.4 / +28.0 / +13.0 (+12.9 → +13.0), slow
walk +9.6 / +11.1 / +17.3 / +1.5 / +14.4 → +9.2 / +9.2 / +16.1 / +1.2 / +14.0 (+11.1 → +9.2). On seeds
5-19 as well the slow walk gains on 14 of 15 seeds (0.1-4.3 points; seed 11 +7.9 → +8.0): median over
seeds 0-19 +10.7 → +9.75 %; the dribble is flat (seeds 0-19 median +15.8 → +15.8 %, within ±0.7 on every
seed). Not a gain on every gap: the slow walk with its head missing on frames 0-44 and the left wrist
and ankle on 28-57 and 45-89 has the first solve's head 18.9 mm off against the fill's 16.3, and those
frames lose 1.2 mm (``tests/test_ik_resolve.py``). The cost is one more solve of the filled-head
frames (a fifth of the frames of a ``bench_gaps`` take).
Tried in session 11 with it and not adopted: the solved head as a measurement (σ 0) in the
re-prediction, slow walk seeds 1 / 2 / 4 +13.5 / +19.8 / +13.4; every filled input re-anchored at
the IK's joint, dribble seeds 0 / 3 / 4 +21.3 / +27.8 / +14.2, slow walk 1 / 2 / 4 +9.3 / +16.4 /
+13.7; the filled-head frames taken from a re-solve of the whole take warm-started frame to frame
(session 11): the same medians. The dribble's median seed (4) does not move: its rise sits on 29 frames where the
head, the right wrist (81 mm off) and the left ankle are filled at once (excess 15-35 mm on every
hidden joint, the measured left wrist's arm included: the whole body shifted, with only the left
wrist and right ankle measured), and there no estimate of the head differs (the fill 20.7 mm off,
the IK's head 19.8, the conditioning's posterior head 20.8).

Measured in session 11 and not adopted, *the conditioning's posterior head as the IK's head
target*: the filled head moved by the head's block of ``ê`` (:func:`.pose_model.condition_on_estimates`)
is nearer the truth than the fill (mean 3-D error on the filled frames, slow walk seeds 1 / 2 / 4:
25.1 / 20.6 / 16.3 → 20.7 / 13.8 / 8.9 mm, dribble 0 / 3 / 4: 42.3 / 53.4 / 20.7 → 35.3 / 38.7 / 20.8;
its σ, 10.9-20.5 mm, is over-confident by up to 1.9 ×) and than the IK's solved head (slow walk 2 / 4:
15.8 / 11.1, dribble 0 / 3 / 4: 37.7 / 43.4 / 19.8), but as the target (with the fill's σ) the slow
walk 1 / 2 / 4 rise +12.7 / +16.8 / +11.8 and the dribble 0 / 3 / 4 +20.8 / +27.5 / +13.0 (with its own
σ: +13.0 / +16.9 / +12.6, +21.0 / +27.7 / +13.1; with the re-anchoring as well: +10.7 / +15.4 / +11.3,
+19.9 / +27.3 / +13.7). A few points of the dance's rise are the per-frame solver's warm-start path
(a frame started elsewhere ends in another minimum), not the fills: its seed 0 gave +14.6 re-solved
over the whole take but +21.1 with the filled-head frames alone taken from a re-solve warm-started
frame to frame (each frame started from its own first solution, as landed: +14.6).

**Output uncertainty.** The reconstructed hidden joint's σ is the product-of-Gaussians fusion of
the two priors' own uncertainties: the pose model's predictive σ (its cross-validated, novelty-scaled
``σ^{pm}_h(n)``) and the matched pose's,

.. math::

    σ_h(n) = \\big(σ^{pm}_h(n)^{-2} + σ^{mp}_h(n)^{-2}\\big)^{-1/2}, \\qquad
    σ^{mp}_h(n) = κ \\sqrt{σ^{mp}(n)^2 + \\overline{σ^{mp}}^2},

with ``κ`` (mm of matched-pose σ per mm of visible-limb misfit) one global number chosen
leave-one-pair-out (bench_accuracy.py); 0 for the measured visible joints. The reported σ adds, in
quadrature, how far the IK's solution ``X_h(n)`` lies from the pose model's prediction,

.. math::

    σ^{out}_h(n) = \\sqrt{σ_h(n)^2 + ‖X_h(n) − μ_h(n)‖^2}

(:meth:`PosePrior.output_sigma_mm`): the fusion above holds if both priors are unbiased with the σ
they claim; where the matched pose, the skeleton and the d-bound pulled a joint away from the pose
model's prediction, that pull is evidence of a bias of the size of the distance, and of unknown sign.
No weight is fitted on it (its factor is 1). Until session 14 the
pose model entered with the objective's stretched scale ``τ σ^{pm}_h(n)`` (the take's ``τ = τ_0 /
\\sqrt{r}``, about 4.5), which left the output σ the matched pose's alone wherever the pose model is
sure: once the dance pair was matched against the suit take's mirror image
(:mod:`matching.handedness`) its visible misfit fell from 344 to 92 mm (median) while its hidden
errors stayed near 41 mm, and 2σ covered 68.9 % of them (κ 0.15; walk / sword / dribble / slow walk
91.8 / 95.9 / 96.9 / 95.9 %); no one κ suits both (held out: 99.0 / 99.1 / 68.9 / 100 / 99.6 % at
κ 0.25 / 0.25 / 0.15 / 0.25 / 0.25). With the pose model's own σ: at κ 0.25, 89.0 / 88.7 / 86.3 /
98.9 / 93.8 %; held out (grid of ``KAPPAS``), κ 0.25 / 0.25 / 0.2 / 0.3 / 0.25 give 89.0 / 88.7 /
79.8 / 99.5 / 93.8 %: the dance and the dribble sit at the two ends (the dance's pose-model σ, from
the blocked cross-validation of a phrase that never repeats inside its suit take, is twice its real
error, 107 against 54 mm; the dribble's 1.4 times). The distance from the pose model's prediction
tells them apart (IK to pose model 43.7 mm on the dance against its error of 40.8, 15.9 against 20.1
on the dribble): with it, held out κ 0.125 / 0.125 / 0.125 / 0.15 / 0.125 give 87.4 / 93.5 / 93.2 /
98.7 / 88.4 %, and the shipped 0.125 87.4 / 93.5 / 93.2 / 97.6 / 88.4 %. Measured beside it (held
out, walk / sword / dance / dribble / slow walk): the distance from the matched pose added as well
(factor 0.1: 86.3 / 98.3 / 94.0 / 97.2 / 88.7 %, factor 0.25: 86.0 / 98.6 / 94.9 / 96.6 / 88.1 %)
and instead (factor 0.25: 90.8 / 98.4 / 81.9 / 99.5 / 95.6 %), or half of the pose model's
(85.1 / 91.6 / 89.5 / 99.0 / 89.9 %). The take's typical misfit ``\\overline{σ^{mp}}`` (its median) is added in quadrature
because a frame whose visible limbs happen to fit well is not, in its hidden joints, a better match
than the take's typical one: the visible misfit is the part of the matched pose's error that shows,
and the rest does not vanish with it. Measured (session 9, toes from their ankle, bench_accuracy's
leave-one-pair-out κ, 2σ coverage walk / sword / dance / dribble / slow walk): with ``κ σ^{mp}(n)``
alone the walk's first 100 frames (misfit 46 mm against the take's 203) were covered 53 % (σ 12
against an error of 22 mm) and the walk's held-out coverage was 82.5 % (κ 0.2 on the grid 0.15 /
0.2 / 0.25 / ...; 85.7 % at 0.225 with steps of 0.025, the rest 94.3 / 94.4 / 97.2 / 92.5): one
κ could not suit the walk and the dribble at once. With the quadrature floor: held out κ 0.15 on
every pair, on the coarse grid and in steps of 0.025, coverage 91.1 / 95.9 / 92.3 / 96.9 / 95.7 %
(all five in the 85-99 % band for any κ from 0.125 to 0.175). Tried as well (same protocol, held
out walk coverage): the honest variance of the IK's weighted average ``w² σ^{pm 2} + (1 − w)²
(κ σ^{mp})²``, 87.7 % but at κ 0.2 81.7 %; the matched pose's σ shaped per joint by the pose
model's ``(σ^{pm}_h / \\bar σ^{pm})^p``, p 0.25-1: 80.0-83.9 %; a floor of the pose model's own
``σ^{pm}_h`` (``\\sqrt{(κσ^{mp})^2 + σ^{pm 2}}``): the dribble 100 %; the take's median misfit at
half weight: 91.0 % coarse but 87.2 % fine. A larger
``τ`` leans on the matched pose more, and σ grows with it (with the pose model's own σ in place of
``τ σ^{pm}`` the 2σ coverage fell below 85 % on the sword pair whenever its held-out ``τ`` was 4).
Measured in session 15 and not adopted (README, *Held-out direction*): ``κ`` per take by the method
of moments from the two priors' disagreement ``D_h(n) = ‖μ_h(n) − X^{ref}_h(n)‖``, ``E D² = σ^{pm 2} +
σ^{mp 2}`` for independent errors, ``κ² = Σ (D² − σ^{pm 2}) / Σ (σ^{mp}(n)^2 + \\overline{σ^{mp}}^2)``
over the take's samples (no number set on the pairs): its matched-pose σ is near that pose's real
error (RMS 126 / 203 / 0 / 76 / 81 mm against 143 / 205 / 84 / 85 / 85), but the output σ then covers
92.8 / 97.3 / 87.7 / 100 / 97.0 % (the dribble above the band), and on the pairs reversed
(``bench_accuracy.py --reverse``) 96.6 / 81.9 / 87.9 / 99.3 / 98.3 % against the shipped κ's 92.2 /
73.8 / 84.5 / 93.6 / 87.7 %; the same with medians instead of sums is unstable (κ 0.05 on the walk).

Measured in session 15 and not adopted: the matched pose's *absolute* misfit in the weight, the take's
τ ``C / (\\sqrt{r}\\, \\overline{σ^{mp}})`` with one constant ``C`` in mm in place of ``τ_0 / \\sqrt r``, so
that ``1/s_h(n)^2 = r\\, σ^{mp}(n)^2 / (C^2 σ^{pm}_h(n)^2)``: the product-of-Gaussians ratio of the two
priors' σ, the matched pose's σ its visible misfit in mm rather than relative to the take's median (a
take whose matched poses all misfit by 300 mm then trusts the pose model more than one at 90 mm).
Occluded MPJPE, walk / sword / dance / dribble / slow walk, shipped → ``C`` = 675 mm (the
leave-one-pair-out choice on four of the five; 560 on the walk): 41.57 / 37.36 / 40.78 / 20.12 / 11.76
→ 41.74 / 36.46 / 40.97 / 20.11 / 11.51 (mean ratio to copy 0.3605 → 0.3594); the pairs reversed 0.4231
→ 0.4230; 20 clips of the second takes (30-70 %, 0-50 %, 50-100 % and 20-100 % of each) 0.3458 →
0.3397, 12 better and 7 worse, the gain mostly one unstable clip (the dance's first half 66.2 → 51.2 mm,
but 67.7 at ``C`` 450 and 79.0 at 790; its pose model alone is 43.9). Too small and too uneven for a
change of the weight's form.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..errors import InputError
from ..sides import lateral_pairs
from .pose_model import PoseModel, PoseModelSettings, fit_pose_model

#: ``τ_0``: the pose model's σ relative to the posture term at disagreement ``r = 1`` (a take's
#: ``τ = τ_0 / √r``; leave-one-pair-out, bench_accuracy.py).
PRIOR_TAU = 4.5

#: ``κ``: the matched pose's σ in mm per mm of visible-limb misfit, the frame's and the take's
#: median in quadrature (:func:`matched_sigma_mm`; leave-one-pair-out, bench_accuracy.py).
MATCH_SIGMA_PER_MM = 0.125


def prior_residuals(x_hidden_mm: ca.SX, mu_mm: ca.SX, inv_s: ca.SX, shift_var: ca.SX | float = 0.0) -> ca.SX:
    """Residuals ``ρ_h`` (``Q = ‖ρ‖²``) of ``(3, H)`` positions, ``(3, H)`` means, ``(H,)`` ``1/s`` and
    the variance ``γ`` (mm² per axis) of one offset ``t`` common to every mean (module docstring),
    minimised over ``t``. With ``w_h = 1/s_h²``, ``W = Σ_h w_h``, ``d_h = X_h − μ_h`` and
    ``d̄ = Σ_h w_h d_h / W``, the minimiser is ``t* = β d̄``, ``β = Wγ / (1 + Wγ)``, and

    .. math::

        \\min_t \\sum_h w_h ‖d_h − t‖^2 + \\frac{‖t‖^2}{γ} = \\sum_h w_h ‖d_h‖^2 − β W ‖d̄‖^2
        = \\sum_h w_h ‖d_h − α d̄‖^2, \\qquad α = 1 − \\frac{1}{\\sqrt{1 + Wγ}}

    (``2α − α² = β``), so ``ρ_h = (d_h − α d̄) / s_h``: as many residuals as without the offset, and
    at ``γ = 0`` (``α = 0``) the plain ``d_h / s_h``, to the bit."""
    d = x_hidden_mm - mu_mm
    if isinstance(shift_var, (int, float)) and shift_var == 0:
        # the frame model of a take without a filled head (:class:`.problem.FrameModel`,
        # ``shared_shift=False``): the plain residuals, no coupling of the hidden joints in the
        # Jacobian (the coupled form costs the IK about a quarter more time per frame)
        return ca.vec(d * ca.repmat(inv_s.T, 3, 1))
    w = inv_s**2
    big_w = ca.sum1(w) + 1e-300
    alpha = 1 - 1 / ca.sqrt(1 + big_w * shift_var)
    dbar = ca.mtimes(d, w) / big_w  # (3, 1)
    return ca.vec((d - alpha * ca.repmat(dbar, 1, d.shape[1])) * ca.repmat(inv_s.T, 3, 1))


def match_misfit_mm(reference_mm: np.ndarray, targets_mm: np.ndarray, visible_cols: list[int],
                    reference_index: int) -> np.ndarray:
    """``σ^{mp}(n)``: mean distance (mm) of the reference pose's visible limbs from the targets.

    ``reference_mm`` ``(K, J, 3)``; ``targets_mm`` ``(K, V, 3)`` in the order of ``visible_cols``;
    the reference joint (aligned by construction) is left out. NaN where no limb is measured.
    """
    limbs = [k for k, c in enumerate(visible_cols) if c != reference_index]
    d = np.linalg.norm(np.asarray(reference_mm, float)[:, [visible_cols[k] for k in limbs]]
                       - np.asarray(targets_mm, float)[:, limbs], axis=2)
    out = np.full(len(d), np.nan)
    ok = np.isfinite(d).any(axis=1)
    out[ok] = np.nanmean(d[ok], axis=1)
    return out


@dataclass(frozen=True)
class PosePrior:
    """The pose model's prior for the ``K`` frames of one kimono take (prepared once).

    Attributes
    ----------
    model:
        The pose model fitted on the suit take.
    mean_mm:
        ``(K, H, 3)`` predicted hidden joints ``μ_h(n)`` (NaN where a visible joint is missing).
    sigma_mm:
        ``(K, H)`` the pose model's σ ``σ^{pm}_h(n)``.
    misfit_mm:
        ``(K,)`` the matched pose's visible-limb misfit ``σ^{mp}(n)`` (:func:`match_misfit_mm`).
    disagreement:
        The take's ``r ≥ 1`` (:func:`prior_disagreement`): the IK runs at ``τ = τ_0 / √r``.
    origin_var_mm2:
        ``(K,)`` the variance (mm² per axis) left in the pose model's origin where it is a gap
        fill (:attr:`.pose_model.PosePrediction.origin_var_mm2`), 0 where measured; ``None``: none.
    inputs_mm, fps, input_sigma_mm:
        What the prediction was made from: ``(K, J, 3)`` positions in the model's joint order (the
        hidden columns are never read), their rate, and ``(K, V)`` the visible inputs' σ of
        :meth:`.pose_model.PoseModel.predict` (0 = measured), kept for :meth:`reanchored`;
        ``None``: not kept (the prior cannot be re-anchored).
    """

    model: PoseModel
    mean_mm: np.ndarray
    sigma_mm: np.ndarray
    misfit_mm: np.ndarray
    disagreement: float = 1.0
    origin_var_mm2: np.ndarray | None = None
    inputs_mm: np.ndarray | None = None
    fps: float = 0.0
    input_sigma_mm: np.ndarray | None = None

    def filled_origin(self) -> np.ndarray:
        """``(K,)`` bool: the frames whose origin (the model's reference joint, the head) is an
        estimate, a gap fill with ``σ > 0`` in :attr:`input_sigma_mm`, and that have a prediction;
        all False when the inputs were not kept."""
        k = len(self.mean_mm)
        if self.input_sigma_mm is None or self.inputs_mm is None:
            return np.zeros(k, bool)
        feat = self.model.features
        sig = np.nan_to_num(np.asarray(self.input_sigma_mm, float)[:, feat.visible.index(feat.reference)], nan=0.0)
        return (sig > 0) & np.isfinite(np.asarray(self.mean_mm, float)).all(axis=(1, 2))

    def reanchor_rows(self, origin_mm: np.ndarray) -> np.ndarray:
        """``(K,)`` bool: the frames :meth:`reanchored` predicts again from ``origin_mm`` ``(K, 3)``,
        those with a filled origin (:meth:`filled_origin`) where ``origin_mm`` is finite; the frames
        the IK then solves again (:func:`wasou_ik.steps.reanchor`)."""
        return self.filled_origin() & np.isfinite(np.asarray(origin_mm, float)).all(axis=1)

    def reanchored(self, origin_mm: np.ndarray) -> "PosePrior":
        """The prior re-predicted from the IK's own origin on the frames whose origin is filled
        (module docstring, *re-anchoring*; the frames of :meth:`reanchor_rows`): there the
        reference joint's input becomes ``origin_mm`` ``(K, 3)`` (the IK's solved head), still
        conditioned on as an estimate with the fill's σ; every other frame, the misfit and the
        disagreement ``r`` are kept to the bit.
        ``self`` when no origin is filled (or ``origin_mm`` is missing on every such frame)."""
        origin_mm = np.asarray(origin_mm, float)
        rows = self.reanchor_rows(origin_mm)
        if not rows.any():
            return self
        feat = self.model.features
        pos = np.array(self.inputs_mm, float)
        pos[rows, feat.joints.index(feat.reference)] = origin_mm[rows]
        pred = self.model.predict(pos, self.fps, self.input_sigma_mm)
        mean, sigma = np.array(self.mean_mm), np.array(self.sigma_mm)
        mean[rows], sigma[rows] = pred.mean_mm[rows], pred.sigma_mm[rows]
        origin = None if self.origin_var_mm2 is None else np.array(self.origin_var_mm2)
        if origin is not None and pred.origin_var_mm2 is not None:
            origin[rows] = pred.origin_var_mm2[rows]
        return replace(self, mean_mm=mean, sigma_mm=sigma, origin_var_mm2=origin)

    def take_tau(self, tau0: float = PRIOR_TAU) -> float:
        """This take's ``τ = τ_0 / √r`` (module docstring)."""
        return float(tau0) / float(np.sqrt(self.disagreement))

    def inv_scales(self, tau0: float = PRIOR_TAU) -> np.ndarray:
        """``(K, H)`` ``1/s_h(n)`` per mm at ``τ = τ_0 / √r`` (module docstring); 0 where there is no prediction."""
        return prior_inv_scales(self.mean_mm, self.sigma_mm, self.misfit_mm, self.take_tau(tau0))

    def shift_vars(self, tau0: float = PRIOR_TAU) -> np.ndarray | None:
        """``(K,)`` ``γ(n)`` of the common offset at ``τ = τ_0 / √r`` (:func:`prior_shift_var`); ``None`` without one."""
        if self.origin_var_mm2 is None:
            return None
        return prior_shift_var(self.origin_var_mm2, self.misfit_mm, self.take_tau(tau0))

    def fused_sigma_mm(self, kappa: float = MATCH_SIGMA_PER_MM) -> np.ndarray:
        """``(K, H)`` the two priors' own σ fused (module docstring, *Output uncertainty*; the
        objective's ``τ`` weighs the solve, not the uncertainty)."""
        return fused_sigma_mm(self.sigma_mm, self.misfit_mm, kappa, 1.0)

    def output_sigma_mm(self, hidden_mm: np.ndarray, kappa: float = MATCH_SIGMA_PER_MM) -> np.ndarray:
        """``(K, H)`` σ of the reconstructed hidden joints ``hidden_mm`` ``(K, H, 3)`` (the IK's solution,
        columns :attr:`PoseModel.hidden`): :meth:`fused_sigma_mm` and, in quadrature, how far the IK
        put each joint from the pose model's prediction, ``\\sqrt{σ_h^2 + ‖X_h − μ_h‖^2}`` (module
        docstring); the fused σ alone where the pose model has no prediction."""
        base = self.fused_sigma_mm(kappa)
        moved = np.linalg.norm(np.asarray(hidden_mm, float) - self.mean_mm, axis=2)
        return np.where(np.isfinite(moved), np.sqrt(base**2 + np.where(np.isfinite(moved), moved, 0.0) ** 2), base)


def typical_misfit_mm(misfit_mm: np.ndarray) -> float:
    """``\\overline{σ^{mp}}``: the take's median matched-pose misfit (mm), NaN where no frame has one."""
    mis = np.asarray(misfit_mm, float)
    return float(np.nanmedian(mis)) if np.isfinite(mis).any() else float("nan")


def relative_misfit(misfit_mm: np.ndarray) -> np.ndarray:
    """``(K,)`` ``σ^{mp}(n) / \\overline{σ^{mp}}``: each frame's matched-pose misfit over its median over
    the take (module docstring); 1 where the misfit is missing or the median is not positive."""
    mis = np.asarray(misfit_mm, float)
    typical = typical_misfit_mm(mis)
    return np.where(np.isfinite(mis) & (typical > 0), mis / typical, 1.0)


def prior_inv_scales(mean_mm: np.ndarray, sigma_pm_mm: np.ndarray, misfit_mm: np.ndarray,
                     tau: float = PRIOR_TAU) -> np.ndarray:
    """``1/s_h(n) = σ^{mp}(n) / (τ σ^{pm}_h(n) \\overline{σ^{mp}})``; 0 where μ, σ or the misfit is missing."""
    if not (tau > 0 and np.isfinite(tau)):
        raise InputError("IK", "prior_tau", f"must be a positive number, got {tau!r}")
    sig = np.asarray(sigma_pm_mm, float)
    rel = relative_misfit(misfit_mm)
    ok = np.isfinite(sig) & (sig > 0) & np.isfinite(np.asarray(mean_mm, float)).all(axis=2)
    return np.where(ok, rel[:, None] / (tau * np.where(ok, sig, 1.0)), 0.0)


def prior_shift_var(origin_var_mm2: np.ndarray, misfit_mm: np.ndarray, tau: float = PRIOR_TAU) -> np.ndarray:
    """``γ(n) = (τ \\overline{σ^{mp}} / σ^{mp}(n))^2 · v_o(n)`` (mm²): the origin's variance ``v_o``
    scaled like the term's own ``s_h = τ σ^{pm}_h \\overline{σ^{mp}} / σ^{mp}`` (:func:`prior_inv_scales`),
    so that the common offset is held as loosely, relative to its σ, as every joint's own error;
    0 where ``v_o`` is 0 or missing."""
    v = np.asarray(origin_var_mm2, float)
    rel = relative_misfit(misfit_mm)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = v * (float(tau) / rel) ** 2
    return np.where(np.isfinite(g) & (v > 0), g, 0.0)


def matched_sigma_mm(misfit_mm: np.ndarray, kappa: float = MATCH_SIGMA_PER_MM) -> np.ndarray:
    """``(K,)`` the matched pose's σ ``κ \\sqrt{σ^{mp}(n)^2 + \\overline{σ^{mp}}^2}`` (module docstring:
    the frame's visible-limb misfit and, in quadrature, the take's median misfit); NaN where the
    frame's misfit is missing (the median alone where the take has no misfit at all is NaN too)."""
    mis = np.asarray(misfit_mm, float)
    return float(kappa) * np.sqrt(mis**2 + typical_misfit_mm(mis) ** 2)


def fused_sigma_mm(sigma_pm_mm: np.ndarray, misfit_mm: np.ndarray, kappa: float = MATCH_SIGMA_PER_MM,
                   tau: float = PRIOR_TAU) -> np.ndarray:
    """``((τ σ^{pm}_h(n))^{-2} + σ^{mp}(n)^{-2})^{-1/2}`` with the matched pose's σ of
    :func:`matched_sigma_mm`; the matched pose's σ alone where the pose model has none."""
    sig = tau * np.asarray(sigma_pm_mm, float)
    s_mp = matched_sigma_mm(misfit_mm, kappa)[:, None] * np.ones_like(sig)
    ok = np.isfinite(sig) & (sig > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        both = 1.0 / np.sqrt(1.0 / np.where(ok, sig, 1.0) ** 2 + 1.0 / s_mp**2)
    return np.where(ok, np.where(np.isfinite(s_mp) & (s_mp > 0), both, sig), s_mp)


def prior_disagreement(mean_mm: np.ndarray, sigma_pm_mm: np.ndarray, reference_mm: np.ndarray) -> float:
    """``r = max(1, median_{n,h} ‖μ_h(n) − X^{ref}_h(n)‖ / σ^{pm}_h(n))`` (module docstring).

    ``mean_mm`` ``(K, H, 3)`` the pose model's hidden joints, ``sigma_pm_mm`` ``(K, H)`` their σ,
    ``reference_mm`` ``(K, H, 3)`` the reference pose's same joints; samples missing in any of
    them are left out (1 when none remains).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.linalg.norm(np.asarray(mean_mm, float) - np.asarray(reference_mm, float), axis=2) / np.asarray(
            sigma_pm_mm, float)
    q = q[np.isfinite(q)]
    return float(max(1.0, np.median(q))) if q.size else 1.0


def heading_pair(joints: tuple[str, ...], hidden: tuple[str, ...], root_children: tuple[str, ...],
                 sides: tuple[tuple[str, str], ...] = ()) -> tuple[str, str] | None:
    """The hidden ``(left, right)`` pair among the root's children (paper25: the pelvis), or ``None``;
    ``sides``: the rig's explicit pairs (:attr:`wasou_ik.rig.Rig.sides`), used before the name rule."""
    pairs = lateral_pairs(root_children, [j for j in root_children if j in hidden], explicit=sides)
    return pairs[0] if pairs else None


def pose_prior(suit_mm: np.ndarray, suit_fps: float, kimono_mm: np.ndarray, kimono_fps: float,
               reference_mm: np.ndarray, targets_mm: np.ndarray, joints: tuple[str, ...], visible: tuple[str, ...],
               reference: str, heading_joints: tuple[str, str] | None = None,
               settings: PoseModelSettings | None = None, input_sigma_mm: np.ndarray | None = None,
               sides: tuple[tuple[str, str], ...] = (),
               origin_candidates: Mapping[str, tuple[str, ...]] | None = None) -> PosePrior:
    """Fit the pose model on the suit take and predict every kimono frame (module docstring).

    ``suit_mm`` ``(N, J, 3)`` and ``kimono_mm`` ``(K, J, 3)`` in rig order (the kimono's hidden
    columns are never read); ``reference_mm`` ``(K, J, 3)`` the IK's reference poses and
    ``targets_mm`` ``(K, V, 3)`` the visible targets, for the misfit and the disagreement ``r``;
    ``input_sigma_mm`` ``(K, V)`` the σ of visible samples that are estimates (gap fills; 0 =
    measured, ``inf`` = unknown), on which the prediction is conditioned
    (:func:`.pose_model.condition_on_estimates`); ``origin_candidates`` the visible joints each
    hidden joint may be predicted from besides the reference (:func:`.pose_model.visible_ancestors`).
    """
    model = fit_pose_model(suit_mm, suit_fps, joints, visible, reference, settings, heading_joints=heading_joints,
                           sides=sides, origin_candidates=origin_candidates)
    pred = model.predict(kimono_mm, kimono_fps, input_sigma_mm)
    vis_cols = [joints.index(j) for j in visible]
    mis = match_misfit_mm(reference_mm, targets_mm, vis_cols, joints.index(reference))
    ref_hidden = np.asarray(reference_mm, float)[:, [joints.index(h) for h in model.hidden]]
    return PosePrior(model=model, mean_mm=pred.mean_mm, sigma_mm=pred.sigma_mm, misfit_mm=mis,
                     disagreement=prior_disagreement(pred.mean_mm, pred.sigma_mm, ref_hidden),
                     origin_var_mm2=pred.origin_var_mm2, inputs_mm=model_inputs(kimono_mm, joints, model.hidden),
                     fps=float(kimono_fps), input_sigma_mm=input_sigma_mm)


def model_inputs(kimono_mm: np.ndarray, joints: tuple[str, ...], hidden: tuple[str, ...]) -> np.ndarray:
    """``(K, J, 3)`` copy of the kimono take's positions with the hidden columns NaN: what a
    :class:`PosePrior` keeps for :meth:`PosePrior.reanchored` (it cannot read a hidden joint)."""
    out = np.array(kimono_mm, float)
    out[:, [joints.index(h) for h in hidden]] = np.nan
    return out
