"""The rest-pose template of the actor: T-pose bone directions, typical lengths, joint limits.

The values are rig data (the rig file's ``[rest]`` and ``[limits]`` tables,
``wasou_ik/data/rigs/paper25.toml`` for the paper's rig, read by :mod:`wasou_ik.rig`); this module
turns them into the actor's rest offsets (the URDF writer reads the limits with
:meth:`wasou_ik.rig.Rig.joint_limit`).

World frame (REP 103): ``x`` forward (the actor faces +x in the rest pose), ``y`` to the actor's
left, ``z`` up. In the rest pose every rotation angle is zero and each bone ``p -> c`` is the
vector ``o_c = ℓ_c · u_c`` in the parent's frame, with ``u_c`` the unit rest direction of the rig
and ``ℓ_c`` the bone length (measured median, or the rig's typical length). Legs and spine are
vertical, arms horizontal (a T-pose), feet point forward.

Joint limits are per Euler angle (radians) of the joint's three revolute joints
``θ_{j,x}, θ_{j,y}, θ_{j,z}`` (composed ``R_j = R_x(θ_x) R_y(θ_y) R_z(θ_z)``). On ``paper25`` anatomy
gives one-way hinges for knees and elbows:

* knee (shin along −z): flexion is ``θ_y ∈ [−10°, 160°]`` (``R_y(θ)·(0,0,−1) = (−sin θ, 0, −cos θ)``:
  the foot swings backward); ``θ_x, θ_z ∈ ±45°``.
* left elbow (forearm along +y): flexion is ``θ_z ∈ [−160°, 10°]`` (``R_z(θ)·(0,1,0)`` swings the hand
  forward for θ < 0); right elbow mirrored, ``θ_z ∈ [−10°, 160°]``; ``θ_x, θ_y ∈ ±45°``.

The thigh's and the upper arm's own twist is free, so a bent knee or elbow in any plane is
reachable with these limits. Every other angle is "wide": ``±2π`` (effectively unlimited, but
finite so that box-constrained solvers have bounds; :data:`wasou_ik.rig.WIDE_LIMIT_RAD`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..rig import Rig


def template_direction(rig: Rig, child: str) -> np.ndarray:
    """Unit rest direction ``u_c`` of the bone ending at ``child`` (the rig's ``[rest]``); error when absent."""
    d = rig.rest_direction(child)
    if d is None:
        raise InputError(rig.source or rig.name, f"rest.{child}",
                         "no rest-pose direction for this bone; add it to the rig's [rest] table or give the "
                         "bone offsets explicitly")
    return np.array(d, dtype=float)


def typical_offsets_mm(rig: Rig) -> dict[str, np.ndarray]:
    """Rest offsets ``o_c = ℓ_c u_c`` (mm) of the default actor for every bone of ``rig``."""
    out: dict[str, np.ndarray] = {}
    for _parent, child in rig.bones:
        length = rig.typical_length_mm(child)
        if length is None:
            raise InputError(rig.source or rig.name, f"rest.{child}.length_mm", "no typical length for this bone")
        out[child] = template_direction(rig, child) * length
    return out
