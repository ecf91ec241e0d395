"""The rest-pose template of the actor: T-pose bone directions, typical lengths, joint limits.

World frame (REP 103): ``x`` forward (the actor faces +x in the rest pose), ``y`` to the actor's
left, ``z`` up. In the rest pose every rotation angle is zero and each bone ``p -> c`` is the
vector ``o_c = ℓ_c · u_c`` in the parent's frame, with ``u_c`` the unit template direction below
and ``ℓ_c`` the bone length (measured median, or :data:`TYPICAL_LENGTHS_MM`). Legs and spine are
vertical, arms horizontal (a T-pose), feet point forward.

Joint limits are per Euler angle (radians) of the joint's three revolute joints
``θ_{j,x}, θ_{j,y}, θ_{j,z}`` (composed ``R_j = R_x(θ_x) R_y(θ_y) R_z(θ_z)``). Anatomy gives one-way
hinges for knees and elbows:

* knee (shin along −z): flexion is ``θ_y ∈ [−10°, 160°]`` (``R_y(θ)·(0,0,−1) = (−sin θ, 0, −cos θ)``:
  the foot swings backward); ``θ_x, θ_z ∈ ±45°``.
* left elbow (forearm along +y): flexion is ``θ_z ∈ [−160°, 10°]`` (``R_z(θ)·(0,1,0)`` swings the hand
  forward for θ < 0); right elbow mirrored, ``θ_z ∈ [−10°, 160°]``; ``θ_x, θ_y ∈ ±45°``.

The thigh's and the upper arm's own twist is free, so a bent knee or elbow in any plane is
reachable with these limits. Every other angle is "wide": ``±2π`` (effectively unlimited, but
finite so that box-constrained solvers have bounds).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..rig import Rig


def _unit(*v: float) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    a = a / np.linalg.norm(a)
    return (float(a[0]), float(a[1]), float(a[2]))


#: Unit direction of each bone (keyed by its child joint) in the parent's frame, rest pose.
TEMPLATE_DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "right_pelvis": _unit(0.0, -0.6, -0.8),
    "right_knee": _unit(0.0, 0.0, -1.0),
    "right_ankle": _unit(0.0, 0.0, -1.0),
    "right_toe_base": _unit(2.0, 0.0, -1.0),
    "right_toe_end": _unit(1.0, 0.0, 0.0),
    "left_pelvis": _unit(0.0, 0.6, -0.8),
    "left_knee": _unit(0.0, 0.0, -1.0),
    "left_ankle": _unit(0.0, 0.0, -1.0),
    "left_toe_base": _unit(2.0, 0.0, -1.0),
    "left_toe_end": _unit(1.0, 0.0, 0.0),
    "lower_spine": _unit(0.0, 0.0, 1.0),
    "middle_spine": _unit(0.0, 0.0, 1.0),
    "upper_spine": _unit(0.0, 0.0, 1.0),
    "right_clavicle": _unit(0.0, -0.4, 0.9),
    "right_shoulder": _unit(0.0, -1.0, 0.0),
    "right_elbow": _unit(0.0, -1.0, 0.0),
    "right_wrist": _unit(0.0, -1.0, 0.0),
    "left_clavicle": _unit(0.0, 0.4, 0.9),
    "left_shoulder": _unit(0.0, 1.0, 0.0),
    "left_elbow": _unit(0.0, 1.0, 0.0),
    "left_wrist": _unit(0.0, 1.0, 0.0),
    "neck": _unit(0.0, 0.0, 1.0),
    "head": _unit(0.0, 0.0, 1.0),
    "head_top": _unit(0.0, 0.0, 1.0),
}

#: Typical adult bone lengths in millimetres (the default actor ``actor25``, about 1.72 m tall).
TYPICAL_LENGTHS_MM: dict[str, float] = {
    "right_pelvis": 110.0, "right_knee": 430.0, "right_ankle": 420.0,
    "right_toe_base": 140.0, "right_toe_end": 60.0,
    "left_pelvis": 110.0, "left_knee": 430.0, "left_ankle": 420.0,
    "left_toe_base": 140.0, "left_toe_end": 60.0,
    "lower_spine": 110.0, "middle_spine": 120.0, "upper_spine": 120.0,
    "right_clavicle": 130.0, "right_shoulder": 150.0, "right_elbow": 290.0, "right_wrist": 260.0,
    "left_clavicle": 130.0, "left_shoulder": 150.0, "left_elbow": 290.0, "left_wrist": 260.0,
    "neck": 160.0, "head": 100.0, "head_top": 140.0,
}

#: "Wide" limit of an angle without an anatomical bound, radians.
WIDE = 2.0 * math.pi

_DEG = math.pi / 180.0

#: Anatomical limits (lower, upper) in radians per (joint, axis); absent = ``±WIDE``.
ANATOMICAL_LIMITS: dict[tuple[str, str], tuple[float, float]] = {
    **{(f"{s}_knee", "x"): (-45 * _DEG, 45 * _DEG) for s in ("left", "right")},
    **{(f"{s}_knee", "y"): (-10 * _DEG, 160 * _DEG) for s in ("left", "right")},
    **{(f"{s}_knee", "z"): (-45 * _DEG, 45 * _DEG) for s in ("left", "right")},
    **{(f"{s}_elbow", "x"): (-45 * _DEG, 45 * _DEG) for s in ("left", "right")},
    **{(f"{s}_elbow", "y"): (-45 * _DEG, 45 * _DEG) for s in ("left", "right")},
    ("left_elbow", "z"): (-160 * _DEG, 10 * _DEG),
    ("right_elbow", "z"): (-10 * _DEG, 160 * _DEG),
}


def joint_limits(joint: str, axis: str) -> tuple[float, float]:
    """``(lower, upper)`` radians of ``θ_{joint,axis}``: anatomical where known, else ``±WIDE``."""
    return ANATOMICAL_LIMITS.get((joint, axis), (-WIDE, WIDE))


def template_direction(rig: Rig, child: str) -> np.ndarray:
    """Unit rest direction ``u_c`` of the bone ending at ``child``; error when the template lacks it."""
    if child not in TEMPLATE_DIRECTIONS:
        raise InputError(rig.source or rig.name, f"joints.{child}",
                         "no rest-pose template direction for this joint (the template covers the paper25 "
                         "names); give the bone offsets explicitly")
    return np.array(TEMPLATE_DIRECTIONS[child], dtype=float)


def typical_offsets_mm(rig: Rig) -> dict[str, np.ndarray]:
    """Rest offsets ``o_c = ℓ_c u_c`` (mm) of the default actor for every bone of ``rig``."""
    out: dict[str, np.ndarray] = {}
    for _parent, child in rig.bones:
        if child not in TYPICAL_LENGTHS_MM:
            raise InputError(rig.source or rig.name, f"joints.{child}", "no typical length for this joint")
        out[child] = template_direction(rig, child) * TYPICAL_LENGTHS_MM[child]
    return out
