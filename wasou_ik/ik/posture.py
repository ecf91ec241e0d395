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

The ankles 5 → 1/rad² came with the floor term of :mod:`.floor` (session 7, all five shared
pairs, leave-one-pair-out; figures there): a foot lifted out of the floor should pitch at its
ankle, not turn with the thigh.
Re-checked in session 9 with the toes predicted from their ankle (fused IK, walk / sword / dance /
dribble / slow walk; ankles 1: 42.34 / 37.55 / 66.80 / 20.14 / 11.76 mm, mean ratio 0.2936): 0.5 →
42.23 / 37.57 / 66.10 / 20.20 / 11.84 (0.2933), 2 → 42.53 / 37.54 / 67.30 / 20.16 / 11.67 (0.2941);
leave-one-pair-out over {0.5, 1, 2} the other four's mean ratios are within 0.0002 of each other
(the walk's held-out choice 0.5 by 0.0002), so the ankles stay at 1.
The toes' own joint (``toe_base``: the toe end about the toe base), session 11, same base (1/rad²):
0.3 → 42.34 / 37.55 / 66.77 / 20.14 / 11.76 (0.2936), 3 → 42.33 / 37.55 / 66.20 / 20.13 / 11.75
(0.2930), 10 → 42.33 / 37.55 / 66.94 / 20.13 / 11.75 (0.2937), 30 the same as 10. Only the dance
moves, and not along the weight: at 3 its gain is IK solutions switching on a few frames (405-412
gain 21-32 mm each, 437-446 lose 12-16; left toe base / end −17.6 / −18.9 mm but left knee +15.4);
leave-one-pair-out picks 3 for the four others and 30 for the dance held out (the others' mean
ratio 0.28879 against 0.28880 at 3; dance held out 66.94), held-out mean 0.2937: the toes stay at 1.

The neck, session 8 (fused IK, occluded MPJPE in mm, walk / sword / dance / dribble / slow walk;
neck 20: 42.34 / 37.84 / 68.57 / 20.52 / 13.01): neck 10 / 5 / 2 → 42.21 / 37.95 / 68.72 / 20.54 /
13.00, 42.02 / 38.06 / 68.99 / 20.62 / 13.00, 41.72 / 38.17 / 69.85 / 20.80 / 13.00. A softer neck
lets the walk's bowed head (:mod:`.pose_model`) bend at the neck instead of leaning the trunk, but
leave-one-pair-out over {2, 5, 10, 20} picks 20 for the walk (10 sword, 5 dance and dribble, 20 slow
walk; held out the walk stays at 42.34), so the neck stays at 20.
Re-checked in session 11 on main (10 / 5: walk 42.20 / 42.01, sword 37.66 / 37.76, dance 67.06 /
67.31; :mod:`.pose_model` has where the walk's bowed head comes from): leave-one-pair-out over {5, 10,
20} keeps 20 for the walk. A softer head (the head top about the head; 5/rad²): 1 → 42.32 / 37.56 /
67.04 / 20.16 / 11.76 (0.2938), 0.2 → 42.34 / 37.57 / 67.71 / 20.21 / 11.76 (0.2947): the walk's
head top follows its pose model either way (47.3 mm alone), and the dance's pose model is far
worse there (73.7 against the IK's 33.5), so the head stays at 5.

Re-checked on the sword after the re-orientation (whole take, IK occluded MPJPE 92.7 mm): root
rotation 20 / 100 → 94.0 / 92.2, spine 10 / 40 → 95.0 / 92.4, clavicles 20 → 92.5, neck 10 →
92.9, shoulders 0.5 → 94.0, elbows 0.5 → 93.7, hips and knees 1 → 99.4: flat within 1 mm except
the legs, so the weights stay.

**The dance torso (issue 10), session 6.** Measured (not adopted unless said), fused IK, occluded
MPJPE in mm walk / sword / dance / dribble / slow walk (base 42.84 / 38.08 / 70.96 / 21.15 / 13.00, dance torso
1.016 × copy), "torso" the group mean over hip, spine, neck and head top against the copy's:

* *Where it comes from*: least squares of ``truth − copy ≈ α (ref − copy) + β (IK − ref)`` over the
  torso joints gives α 0.48, β 0.50 on the dance (0.8 to 1.5 on the other four): both the
  re-orientation (aligned reference torso 1.26 × copy) and the IK's own torso motion go twice as
  far as the dance's truth, while the re-orientation improves its neck and head top (11.0 / 25.4
  against 13.4 / 31.0 mm), which the IK, turning the spine, loses again (14.6 / 32.2).
* *Head top held relative to the head* (``b ‖(X_ht − X_head) − (X^ref_ht − X^ref_head)‖² / σ²``):
  b 1: 43.67 / 40.08 / 69.25 / 21.44 / 13.05 (dance torso 0.957); b 0.1: 43.34 / 39.29 / 69.29 /
  21.32 / 12.98 (0.955); the neck too, b 1: 46.14 / 42.55 / 67.75 / 21.82 / 13.06 (0.912), b 0.1:
  44.07 / 39.76 / 68.57 / 21.34 / 12.97 (0.937). The head's angle prior in that global form at equal
  stiffness (``a_head`` 0, ``b = 5 · 100 / L²``, L the head-top bone): walk 43.14, sword 38.38,
  dance 70.50 (0.988); both forms 43.22 / 38.39 / 69.71 (0.966). The walk's and the sword's head
  top follow their spine, which the IK turns the right way there.
* *A position prior toward the reference* at the matched pose's σ ``κ σ^{mp}(n)``, fused with the
  pose-model term: torso joints 47.65 / 55.91 / 70.65 (walk / sword / dance); neck and head top
  43.57 / 39.02 / 69.65; every hidden joint 72.75 / 80.07 / 92.65. *Toward the head-aligned copy*
  (not re-oriented), torso joints, σ = s κ σ^{mp}(n): dance s 1 / 2 / 4 67.29 / 68.20 / 69.44 mm
  (torso 0.849 / 0.886 / 0.942), but dribble (s 3) 22.30 (torso 0.469 → 0.550), and the walk,
  sword and slow walk lose too (s 4: 44.46 / 45.87 / 13.65).
* *Trunk hold gated by the suit take* (measured on a session-6 branch, not on main): the same hold on the
  hidden joints from the root to the head (hip, spine, neck), weight
  ``g_h / (κ σ^{mp}(n))²`` with ``g_h = max(0, 1 − (σ^{copy}_h / σ_h)²)``, ``σ^{copy}_h`` the RMS
  error of copying the joint from the nearest training frame in the pose model's inputs on the
  pose model's own blocked folds, ``σ_h`` its held-out RMS: ``g_h`` 0 on the trunk of the walk,
  sword and dribble, 0.10 at the slow walk's neck, 0.17-0.23 on the dance's trunk (suit ratio
  ``σ^{copy}/σ`` 0.87-0.91 there, 1.03-1.76 on the others): 42.84 / 38.08 / **68.51** / 21.15 /
  13.00 mm, dance torso **0.901** (hip 49.9, spine 51.2 / 58.3 / 42.8, neck 13.4, head top 29.5),
  mean ratio 0.3054, held-out (bench_accuracy) 0.307, σ coverage 89.1 / 94.0 / 93.6 / 96.5 / 89.1 %.
  Not adopted: ``g_h`` rests on the tails of the held-out errors (with medians in place of the RMS
  it is 0 on the dance too), and so does any outlier block of the suit take: on the slow walk read
  without the T-pose crop (``tests/test_rig_ik_data.py``) the suit's one T-pose frame (frame 0 of
  225) gives ``g_h`` 0.34-0.84 and the occluded MPJPE goes 12.47 → 13.46 mm. Searched in the whole take more
  than the gap away (a shorter exclusion) the dribble's spine ``g_h`` is 0.20-0.36 (dribble 22.37).
  A per-frame gate (both σ scaled by the frame's novelty, the copy's ``α, β`` fitted like the pose
  model's) keeps little of the gain: dance 70.70 (torso 1.004), slow walk 13.06, dribble 21.15.
* *The pose-model weight per joint* scaled by the suit take's ``σ^{copy}_h / σ_h`` (neighbours from
  the whole take more than 0.5 s away): 43.10 / 37.94 / 70.91 / 21.20 / 13.02
  (dance torso 1.015). *Angle weights from the suit* (``a_j ∝ 1 /`` the joint's angle variance
  between visible-feature neighbours, geometric mean kept): walk 42.62 (torso 0.641), dance 72.44
  (1.064). The head's angle weight 50 or 1000: within 0.05 mm (the suit's head is rigid on its neck:
  head top from the neighbour's local head angles 0.1-5 mm, from its global head offset 6-68 mm).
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
