"""Self-occlusion: is a joint hidden behind the actor's own body from a camera?

The body is a **capsule proxy**: one capsule per bone (parent joint ``A`` → child joint ``B``),
the points within radius ``r_b`` of the segment ``AB``. The radius comes from the actor's bone
lengths (:func:`capsule_radii`): ``r_b = ρ_b · ℓ_ref(b)``, a limb's girth as a fraction of a
reference length of the same actor (for a limb its own length; for the torso the shoulder span
``ℓ_span``, the sum of the four clavicle bones; for the pelvis its own half-width). The ratios ρ
are adult anthropometric averages (mid-segment circumference / 2π over segment length: thigh
0.14, shank 0.10, upper arm 0.14, forearm 0.11, torso 0.30 of the shoulder span, head 0.50 of
neck + head), rounded; a bone's segment (thigh, spine, clavicle, ...) is found from the rig by
:mod:`wasou_ik.roles`, and a bone of no segment (a hand) gets 0.10 of its own length.

A joint ``P`` seen from the camera centre ``C`` is **self-occluded** when the line of sight,
shortened by the joint's own radius ``r_P`` (the largest radius of the bones that meet at
``P``, so a joint on the body's surface is not hidden by itself),

.. math::

    S = \\{\\, C + s (P' - C) : s \\in [0, 1] \\,\\},\\qquad P' = P - r_P \\frac{P - C}{\\|P - C\\|},

passes through the capsule of any bone not incident to ``P``: ``dist(S, AB) < r_b``. The
segment–segment distance is the closed form of Ericson (*Real-Time Collision Detection*,
§5.1.9), vectorised over frames × joints × bones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rig import Rig
from ..roles import (CLAVICLE, CROWN, FEMUR, FOOT, FOREARM, HEAD, NECK, PELVIS, SPINE, TIBIA, TOE, UPPER_ARM,
                     body_roles)

#: Radius ratio per body segment (:mod:`wasou_ik.roles`, found from the rig, not from its names):
#: ``(ratio, reference)``, reference ``"own"`` (the bone's length), ``"span"`` (shoulder span: the
#: clavicle bones of both sides) or ``"head"`` (neck + head bones).
_RATIOS: dict[str, tuple[float, str]] = {
    PELVIS: (0.9, "own"), FEMUR: (0.14, "own"), TIBIA: (0.10, "own"), FOOT: (0.25, "own"), TOE: (0.30, "own"),
    SPINE: (0.30, "span"), CLAVICLE: (0.15, "span"), UPPER_ARM: (0.14, "own"), FOREARM: (0.11, "own"),
    NECK: (0.35, "own"), HEAD: (0.25, "head"), CROWN: (0.50, "head"),
}
_DEFAULT_RATIO = 0.10


@dataclass(frozen=True)
class CapsuleProxy:
    """Capsules along the rig's bones.

    Attributes
    ----------
    bones:
        ``(B, 2)`` int ``(parent, child)`` rig joint indices.
    radii_mm:
        ``(B,)`` capsule radii.
    joint_radius_mm:
        ``(J,)`` each joint's own radius ``r_P`` (largest radius of its incident bones).
    """

    bones: np.ndarray
    radii_mm: np.ndarray
    joint_radius_mm: np.ndarray


def capsule_radii(rig: Rig, bone_length_mm: dict[str, float]) -> dict[str, float]:
    """Radius (mm) of every bone, keyed by its child joint (see the module docstring).

    ``bone_length_mm`` maps a bone's child joint to its length (the actor's
    ``bone_lengths_mm()`` or :func:`wasou_ik.bones.bone_lengths` medians). Each bone's segment
    comes from :meth:`wasou_ik.roles.BodyRoles.bone_roles`; a rig whose limbs cannot be found is
    named in one warning line and its bones get the default ratio.
    """
    segment = body_roles(rig).bone_roles()
    span = sum(bone_length_mm.get(j, 0.0) for j, s in segment.items() if s == CLAVICLE)
    head = sum(bone_length_mm.get(j, 0.0) for j, s in segment.items() if s in (NECK, HEAD))
    out = {}
    for _parent, child in rig.bones:
        own = float(bone_length_mm.get(child, 0.0))
        ratio, ref = _RATIOS.get(segment.get(child, ""), (_DEFAULT_RATIO, "own"))
        length = {"own": own, "span": span, "head": head}[ref] or own
        out[child] = max(ratio * length, 5.0)
    return out


def bone_lengths_from_positions(rig: Rig, joints: tuple[str, ...], positions_mm: np.ndarray) -> dict[str, float]:
    """Median length (mm) of every rig bone over ``(F, J, 3)`` positions named ``joints``
    (for a reconstruction file, whose bones are the actor's: the IK keeps them fixed)."""
    col = {n: i for i, n in enumerate(joints)}
    x = np.asarray(positions_mm, float)
    out = {}
    for parent, child in rig.bones:
        if parent in col and child in col:
            d = np.linalg.norm(x[:, col[child]] - x[:, col[parent]], axis=-1)
            d = d[np.isfinite(d)]
            if d.size:
                out[child] = float(np.median(d))
    return out


def capsule_proxy(rig: Rig, bone_length_mm: dict[str, float]) -> CapsuleProxy:
    """The actor's :class:`CapsuleProxy` from its bone lengths."""
    radii = capsule_radii(rig, bone_length_mm)
    bones = np.array(rig.edges, np.int64).reshape(-1, 2)
    r = np.array([radii[rig.joints[c]] for _p, c in bones], float)
    own = np.zeros(len(rig.joints))
    for (p, c), rb in zip(bones, r):
        own[p] = max(own[p], rb)
        own[c] = max(own[c], rb)
    return CapsuleProxy(bones=bones, radii_mm=r, joint_radius_mm=own)


def _segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance between segments ``p1q1`` and ``p2q2`` (broadcast over leading axes)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.sum(d1 * d1, -1)
    e = np.sum(d2 * d2, -1)
    f = np.sum(d2 * r, -1)
    c = np.sum(d1 * r, -1)
    b = np.sum(d1 * d2, -1)
    eps = 1e-12
    denom = a * e - b * b
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(denom > eps, np.clip((b * f - c * e) / np.where(denom > eps, denom, 1.0), 0.0, 1.0), 0.0)
        s = np.where(a > eps, s, 0.0)
        t = np.where(e > eps, (b * s + f) / np.where(e > eps, e, 1.0), 0.0)
        # t outside [0, 1]: clamp and recompute s
        t_c = np.clip(t, 0.0, 1.0)
        s = np.where(t != t_c, np.where(a > eps, np.clip((t_c * b - c) / np.where(a > eps, a, 1.0), 0.0, 1.0), 0.0), s)
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t_c[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1)


def self_occluded(positions_mm: np.ndarray, camera_centre_mm: np.ndarray, proxy: CapsuleProxy) -> np.ndarray:
    """``(F, J)`` bool: joint hidden behind a capsule of another bone, seen from the camera.

    ``positions_mm`` is ``(F, J, 3)`` (or ``(J, 3)``) in the world frame; NaN joints are never
    occluded (they have no label anyway), and a NaN bone hides nothing.
    """
    x = np.asarray(positions_mm, float)
    single = x.ndim == 2
    if single:
        x = x[None]
    c = np.asarray(camera_centre_mm, float).reshape(1, 1, 3)
    ray = x - c
    dist = np.linalg.norm(ray, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        end = x - proxy.joint_radius_mm[None, :, None] * ray / dist
    a = x[:, proxy.bones[:, 0]]  # (F, B, 3)
    b = x[:, proxy.bones[:, 1]]
    d = _segment_distance(np.broadcast_to(c[:, :, None], end[:, :, None].shape), end[:, :, None],
                          a[:, None], b[:, None])  # (F, J, B)
    j = np.arange(x.shape[1])[:, None]
    incident = (proxy.bones[None, :, 0] == j) | (proxy.bones[None, :, 1] == j)  # (J, B)
    with np.errstate(invalid="ignore"):
        hit = (d < proxy.radii_mm[None, None, :]) & ~incident[None]
    out = hit.any(axis=-1) & np.all(np.isfinite(x), axis=-1)
    return out[0] if single else out
