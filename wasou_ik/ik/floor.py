"""The floor: no hidden joint goes lower than the suit take ever measured it.

Both takes are recorded in one studio on one floor, and the suit take shows how low each joint of
this actor gets: a toe on the floor sits at the height of its marker above the sole, an ankle a
little higher, a knee only when the actor kneels. Nothing in the matched pose or the pose model
knows the floor, so a foot turned from a moment when it was lifted can end up pointing through it
(dance: the right toe_end in mid-floor, median -10 mm in the slowest 30 % of frames, against
+122 mm measured).

For every hidden joint ``h`` the **floor height** is a low quantile of its measured height in the
suit take,

.. math::

    z^{floor}_h = Q_{q}\\left(\\{X_{h,z}(n)\\}_n\\right), \\qquad q = ``FLOOR_QUANTILE``

(a quantile rather than the minimum: a single marker glitch would otherwise set the floor), and the
IK adds the one-sided residual

.. math::

    r^{floor}_h(x) = \\max(0,\\; z^{floor}_h − X_{h,z}(x)) / σ_{floor}

to the sum of squares of :mod:`.problem` (``σ_floor = FLOOR_SIGMA_MM``, half the posture term's
σ: stiff, so a joint is lifted to its floor rather than traded against the priors). The squared hinge is zero above the
floor, so a pose that keeps its joints above it is unchanged, and it is continuously
differentiable, so the Levenberg-Marquardt predictor and IPOPT's Newton steps stay well defined.
The vertical axis is ``z`` (every take is z-up after loading, :mod:`wasou_ik.units`).

**Whose floor.** The suit take's, unless the kimono take's ankles, measured in both takes, get
lower than the suit's: then every floor goes down by the mean difference of the ankles' low
quantiles, ``Δ`` of :func:`floor_shift_mm` (a stage, another calibration, a thicker mat under the
suit take). It is never raised (a kimono take whose feet never get as low, all tiptoe or never
standing, must not push the toes up). On the five pairs ``Δ`` is 0 / −2.3 / −1.3 / −7.2 / −7.0 mm
(walk / sword / dance / dribble / slow walk) and the figures move by at most 0.13 mm (below); with
the kimono take 100 mm lower than the suit's the walk and the dance come out at 42.36 and 69.00 mm
(at 51.79 and 73.43 with the suit's floor).

**Which joints.** The feet only: the joints below each leg's end, found from the rig
(:func:`wasou_ik.steps.foot_floor_joints`; the toes on ``paper25``). A knee or a hip held above the
lowest height the suit take saw it at is a range on the pose, not a floor: with every hidden joint
floored the sword went 38.08 → 46.35 mm and the slow walk 13.00 → 14.73.

**Measured** (fused IK, ``evaluate``, occluded MPJPE in mm, walk / sword / dance / dribble / slow
walk; before: 42.84 / 38.08 / 70.96 / 21.15 / 13.00, mean ratio to copy 0.3077):

* floor on the feet at the ankles' old posture weight 5/rad²: 42.94 / 37.77 / 71.09 / 20.95 / 13.07.
  The dance's right toe, lifted out of the floor, came up *turned* (toe_base 129 → 138 mm): the
  thigh's twist (0.5/rad²) was cheaper than the ankle's pitch;
* the ankle weight 1/rad² alone: 42.72 / 37.91 / 70.77 / 20.72 / 13.15 (0.3066);
* both (shipped): **42.65 / 37.81 / 69.08 / 20.30 / 13.16** (0.3036); ankle 0.5: 42.73 / 37.84 /
  68.52 / 20.44 / 13.32 (0.3044); ankle 2: 42.73 / 37.79 / 69.96 / 20.34 / 13.05 (0.3041).
  Leave-one-pair-out over the ankle weights {0.5, 1, 2, 5} picks 1 for four held-out pairs and 2
  for the dance (69.96 held out; mean ratio 0.3044 held out);
* the synthetic demo (``wasou-ik demo``, seeds 0-4; its second take restyles stride, knee bend,
  lean, arms and head but never the ankles, so a stiff ankle is right there by construction):
  28.32 / 12.30 / 11.64 / 17.09 / 21.14 → 29.04 / 12.68 / 11.90 / 17.50 / 23.08 mm; the floor
  alone (ankle 5) 27.87 / 12.30 / 11.61 / 17.09 / 21.14, the ankle 1 alone 29.66 / 12.68 / 11.94 /
  17.49 / 23.08, ankle 2 with the floor 28.68 / 12.56 / 11.81 / 17.34 / 22.40. The real pairs
  decide;
* the quantile: the minimum 0.3037, 1 % 0.3036, 5 % 0.3045 (mean ratio);
* ``σ_floor``: 1, 3 and 5 mm give the same figures within 0.01 mm, 10 mm loses 0.8 mm on the dance
  (69.84). At 1 mm the IK took 2.2 × as long on the dance (IPOPT on 49 % of the frames, 9.9
  iterations, against 25 % and 1.4: so stiff a hinge pulls the ankle off its target and the
  bound becomes active) and one sword frame ended infeasible; at 5 mm the per-frame median is
  1.02-1.37 × the floorless IK's over the five pairs (solved alternately frame by frame, same
  run), and no frame is flagged.

**Why no floor or stance-contact prior fixes the walk's toes** (sessions 10-11, main b9f1e6a; the
walk's largest errors are its toes: left toe_end 101 mm, toe_base 63, right toe_end 76). In stance
(ankle speed in the slowest third) the kimono walk's toe_end sits 27-34 mm above the floor against
64-72 mm in the suit walk: the second performance puts the foot down flatter, a style the suit
take never shows, so a floor taken from the suit take sits *below* those toes and is inactive, and
a contact prior at the suit's stance height would hold them up where they are not. The error is
mostly horizontal, not vertical: the left toe_end in stance 77.7 mm horizontal against 37.4 mm
vertical, i.e. the foot's yaw (turned in), which no height prior sees; the stance error of the
left and right toe_end is 65 and 77 mm. Nothing visible (the ankle is the only measured foot
joint) constrains a foot's yaw about the shank.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

#: Quantile of a joint's suit-take heights taken as its floor height.
FLOOR_QUANTILE = 0.01

#: Scale of the floor residual (mm): a joint ``FLOOR_SIGMA_MM`` under its floor costs like a
#: visible joint ``σ_v`` off its target (module docstring: why 5).
FLOOR_SIGMA_MM = 5.0

#: Floor height that switches the term off for a joint (mm; finite, so derivatives stay finite).
NO_FLOOR_MM = -1.0e6


def floor_heights(positions_mm: np.ndarray, quantile: float = FLOOR_QUANTILE) -> np.ndarray:
    """``(H,)`` floor height (mm) of each joint of ``positions_mm`` ``(F, H, 3)``: the ``quantile``
    of its measured heights (NaN samples ignored; NaN for a joint never measured)."""
    z = np.asarray(positions_mm, dtype=float)[..., 2]
    out = np.full(z.shape[1], np.nan)
    for h in range(z.shape[1]):
        col = z[:, h][np.isfinite(z[:, h])]
        if col.size:
            out[h] = float(np.quantile(col, quantile))
    return out


def floor_shift_mm(suit_ends_mm: np.ndarray, kimono_ends_mm: np.ndarray,
                   quantile: float = FLOOR_QUANTILE) -> float:
    """How far (mm, ≤ 0) the floor of the kimono take lies below the suit take's, from the joints
    both takes measure at the bottom of the legs (the ankles), ``(F, E, 3)`` each (module docstring):

    .. math::

        Δ = \\min\\left(0,\\; \\tfrac{1}{E} \\sum_e Q_q(z^{kimono}_e) − Q_q(z^{suit}_e)\\right)

    (0 when a leg end is never measured in either take)."""
    d = floor_heights(kimono_ends_mm, quantile) - floor_heights(suit_ends_mm, quantile)
    if not np.isfinite(d).all() or d.size == 0:
        return 0.0
    return min(0.0, float(np.mean(d)))


def floor_residuals(z_mm: ca.SX, floor_mm: ca.SX, sigma_mm: float = FLOOR_SIGMA_MM) -> ca.SX:
    """``max(0, z^floor − z) / σ`` per joint (module docstring): ``z_mm`` and ``floor_mm`` ``(H,)``."""
    return ca.fmax(0, floor_mm - z_mm) / sigma_mm


def floor_param(floor_mm: np.ndarray | None, n_hidden: int) -> np.ndarray:
    """``(H,)`` parameter values: the floor heights, :data:`NO_FLOOR_MM` where a joint has none
    (``None``: no floor at all)."""
    if floor_mm is None:
        return np.full(n_hidden, NO_FLOOR_MM)
    f = np.asarray(floor_mm, dtype=float)
    return np.where(np.isfinite(f), f, NO_FLOOR_MM)
