"""The posture term: what decides the hidden joints.

Five visible joints (15 coordinates) cannot determine ~60 angles; the paper leaves the problem
under-determined and lets COBYLA stop near its start, the reference pose θ_ref (§7.2). Here that
preference is explicit. With ``x = (t, δ, θ)`` (root translation, root rotation relative to the
reference, revolute angles) the posture cost is

.. math::

    P(x) = \\sum_k a_{j(k)} (θ_k − θ_{ref,k})^2
           + a_δ ‖δ‖^2
           + \\sum_{h ∈ J∖J'} b_h ‖X_h(x) − X_h^{ref}‖^2 / σ^2

* **Angle part** with a weight per rig joint ``a_j`` (per rad²): stiff at the core (spine, neck,
  clavicles, the root rotation), compliant at the limbs (shoulders, elbows, hips, knees). A single
  weight for all angles spreads a wrist correction over spine, clavicle and shoulder, because
  many small rotations near the core cost less than one larger rotation at the shoulder; making
  the core stiff sends the correction to the joints that really moved.
* **Position part** (per mm², σ = 10 mm): hidden joints stay near where the head-aligned
  reference pose has them, which prefers the least Cartesian displacement of the body (a knee
  moves about half as far as its ankle, as in a two-link chain pulled at its end).

The weights are rig data: the ``[posture]`` table of the rig file (``wasou_ik/data/rigs/paper25.toml``
for the paper's rig; the root's entry is ``a_δ``), read by :meth:`PostureWeights.for_rig`. A rig
without them gets ``a_j = 1`` and ``a_δ = 50`` and a warning (:meth:`wasou_ik.rig.Rig.ik_defaults_warning`).
The record of how the paper25 values were chosen stays here.

Weights were tuned on ``cmu_131`` 01→02 and validated on ``cmu_sword`` 08→09 (occluded MPJPE as a
fraction of the copy baseline, whole takes, default matching): the spine 50 → 20 (walk 0.456 →
0.415 on a 120-frame crop; sword crop 0.486 → 0.469), hips and knees 1 → 0.5 (walk 0.476 → 0.472;
sword 0.611 → 0.588). Tried and rejected on the walk: a world-frame position term on the hidden
joints (b = 0.1: 0.46 → 0.81; it holds the body where the head-aligned suit pose has it, which is
exactly what is wrong), a softer root rotation (a_δ = 5: 0.53), a softer neck (5: 0.65), softer
shoulders (0.3: 0.52), and rotating the reference onto the visible joints (Kabsch about the head:
walk 0.73, although sword 0.48; the gated re-orientation of :mod:`.orientation` replaced it).

Re-checked on the sword after the re-orientation (whole take, IK occluded MPJPE 92.7 mm): root
rotation 20 / 100 → 94.0 / 92.2, spine 10 / 40 → 95.0 / 92.4, clavicles 20 → 92.5, neck 10 →
92.9, shoulders 0.5 → 94.0, elbows 0.5 → 93.7, hips and knees 1 → 99.4: flat within 1 mm except
the legs, so the weights stay.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..rig import DEFAULT_ANGLE_WEIGHT, DEFAULT_ROOT_ROTATION_WEIGHT, Rig

@dataclass(frozen=True)
class PostureWeights:
    """Weights of the posture term (see the module docstring for the formula).

    Attributes
    ----------
    angle:
        Per rig joint weight ``a_j`` on its angles' deviation from the reference (per rad²); the
        rig's values come from :meth:`for_rig`.
    angle_default:
        ``a_j`` for joints not in ``angle``.
    root_rotation:
        ``a_δ``, weight on the root rotation relative to the reference (per rad²).
    position:
        ``b``: weight on every hidden joint's displacement from the reference, per (10 mm)².
    visible:
        Weight of the visible-joint objective ``Σ_j ‖X_j − X^c_j‖²`` per (10 mm)².
    """

    angle: dict[str, float] = field(default_factory=dict)
    angle_default: float = DEFAULT_ANGLE_WEIGHT
    root_rotation: float = DEFAULT_ROOT_ROTATION_WEIGHT
    position: float = 0.0
    visible: float = 1.0

    @classmethod
    def for_rig(cls, rig: Rig) -> "PostureWeights":
        """The rig's own weights (its ``[posture]`` table; defaults where it has none)."""
        return cls(angle={j: rig.posture_weight(j) for j in rig.rotating}, root_rotation=rig.root_rotation_weight)

    def angle_weight(self, joint: str) -> float:
        """``a_j`` of one rig joint."""
        return float(self.angle.get(joint, self.angle_default))

    def scaled(self, **changes: float) -> "PostureWeights":
        """A copy with some fields replaced (``angle`` entries by ``angle_<joint>=...``)."""
        angle = dict(self.angle)
        kw = {}
        for k, v in changes.items():
            if k.startswith("angle_") and k != "angle_default":
                angle[k[6:]] = float(v)
            else:
                kw[k] = v
        return PostureWeights(angle=angle, **{**dict(angle_default=self.angle_default,
                                                     root_rotation=self.root_rotation,
                                                     position=self.position, visible=self.visible), **kw})


#: Length scale σ of the position terms, mm.
SIGMA_MM = 10.0


def posture_residuals(theta: ca.SX, theta_ref: ca.SX, delta: ca.SX, x_mm: ca.SX, x_ref_mm: ca.SX,
                      rev_joints: list[str], hidden_cols: list[int], weights: PostureWeights) -> ca.SX:
    """Residual vector ``r_P`` with ``P(x) = ‖r_P‖²`` (the posture cost is a sum of squares).

    ``theta``/``theta_ref`` are the revolute angles and their reference, ``rev_joints[k]`` the rig
    joint of angle ``k``; ``x_mm``/``x_ref_mm`` are ``(3, J)`` positions in mm; ``hidden_cols``
    the columns of the hidden joints.
    """
    a = np.sqrt([weights.angle_weight(j) for j in rev_joints])
    parts = [ca.DM(a) * (theta - theta_ref), np.sqrt(weights.root_rotation) * delta]
    if weights.position > 0 and hidden_cols:
        dx = x_mm[:, hidden_cols] - x_ref_mm[:, hidden_cols]
        parts.append(np.sqrt(weights.position) / SIGMA_MM * ca.vec(dx))
    return ca.vertcat(*parts)
