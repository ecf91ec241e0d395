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
* ``τ``: one global number, the ratio between the pose model's σ and the posture term's implied
  stiffness, chosen leave-one-pair-out on the five shared pairs (``scripts/bench_accuracy.py``
  prints the held-out choice per pair).

A joint or frame without a prediction (a visible joint missing) gets weight 0: the IK of that
frame is exactly the matched-pose IK.

**Output uncertainty.** The reconstructed hidden joint's σ is the product-of-Gaussians fusion of
the two priors, ``σ_h(n) = (σ^{pm}_h(n)^{-2} + σ^{mp}_h(n)^{-2})^{-1/2}``, with the matched pose's
σ in mm ``σ^{mp}_h(n) = κ · σ^{mp}(n)`` (κ: one global number chosen leave-one-pair-out like
``τ``); 0 for the measured visible joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

#: ``τ``: the pose model's σ relative to the posture term (leave-one-pair-out, bench_accuracy.py).
PRIOR_TAU = 2.0

#: ``κ``: the matched pose's σ in mm per mm of visible-limb misfit (leave-one-pair-out, bench_accuracy.py).
MATCH_SIGMA_PER_MM = 0.25


def prior_residuals(x_hidden_mm: ca.SX, mu_mm: ca.SX, inv_s: ca.SX) -> ca.SX:
    """Residuals ``(X_h − μ_h) / s_h`` (``Q = ‖r‖²``) of ``(3, H)`` positions, ``(3, H)`` means, ``(H,)`` ``1/s``."""
    return ca.vec((x_hidden_mm - mu_mm) * ca.repmat(inv_s.T, 3, 1))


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
class PriorWeights:
    """Per-frame inputs of ``Q`` and the output σ (module docstring).

    Attributes
    ----------
    mean_mm:
        ``(K, H, 3)`` pose-model means ``μ_h(n)`` (NaN: no prior in that frame).
    inv_s:
        ``(K, H)`` ``1/s_h(n)`` per mm (0 where no prior).
    sigma_mm:
        ``(K, H)`` σ of the fused hidden joints (mm).
    """

    mean_mm: np.ndarray
    inv_s: np.ndarray
    sigma_mm: np.ndarray


def prior_weights(mean_mm: np.ndarray, sigma_pm_mm: np.ndarray, misfit_mm: np.ndarray, tau: float = PRIOR_TAU,
                  kappa: float = MATCH_SIGMA_PER_MM) -> PriorWeights:
    """``1/s_h(n)`` and the fused σ from the pose model's σ and the match misfit (module docstring)."""
    sig = np.asarray(sigma_pm_mm, float)
    mis = np.asarray(misfit_mm, float)
    typical = float(np.nanmedian(mis)) if np.isfinite(mis).any() else float("nan")
    rel = np.where(np.isfinite(mis) & (typical > 0), mis / typical, 1.0)
    ok = np.isfinite(sig) & (sig > 0) & np.isfinite(np.asarray(mean_mm, float)).all(axis=2)
    inv_s = np.where(ok, rel[:, None] / (tau * np.where(ok, sig, 1.0)), 0.0)
    s_mp = kappa * np.where(np.isfinite(mis), mis, np.nan)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        fused = np.where(ok, 1.0 / np.sqrt(1.0 / np.where(ok, sig, 1.0) ** 2 + 1.0 / s_mp**2), s_mp)
    return PriorWeights(mean_mm=np.where(ok[..., None], mean_mm, np.nan), inv_s=inv_s, sigma_mm=fused)
