"""The head-relative, heading-normalised body frame: a frame's pose seen from its own head, facing forward.

From the visible joints only (an origin ``o``, the head, and the left/right pairs: wrists and
ankles), frame ``n`` gets a rotation ``R(n)`` whose columns are the body axes in world
coordinates. With ``(a, b, u)`` the right-handed world axes whose ``u`` is up (``x, y, z`` for Z up):

.. math::

    l = \\sum_p (X_{l_p} − X_{r_p}), \\qquad
    \\hat x = \\frac{l_a e_a + l_b e_b}{‖(l_a, l_b)‖}, \\quad \\hat z = e_u, \\quad \\hat y = \\hat z × \\hat x,

``R = [\\hat x\\; \\hat y\\; \\hat z]`` (``\\hat x`` points to the body's left, ``\\hat y`` forward).
A point ``X`` in the body frame is ``x = Rᵀ (X − X_o)``, and back ``X = X_o + R x``. The heading
is a turn about the vertical only: lean and height stay in the coordinates, so a crouch stays a
crouch. Frames where a joint is missing or the left-right vector is vertical get NaN.

Two users, one recipe: the pose model of the IK (:mod:`wasou_ik.ik.pose_model`; which visible
joints pair as left and right is told by the rig, :func:`wasou_ik.sides.lateral_pairs`) and the
mirror test of the matching (:func:`matching.handedness.body_features`), which must see poses the
same way wherever either take stands or faces.
"""

from __future__ import annotations

import numpy as np

#: Horizontal length (mm) below which the left-right vector gives no heading.
MIN_LATERAL_MM = 1e-6


def horizontal_axes(up: int) -> tuple[int, int]:
    """The two horizontal axes ``(a, b)`` with ``(a, b, up)`` right-handed."""
    return [(1, 2), (2, 0), (0, 1)][up]


def heading_rotations(origin_mm: np.ndarray, left_mm: np.ndarray, right_mm: np.ndarray, up: int = 2) -> np.ndarray:
    """``(F, 3, 3)`` rotations ``R(n)`` (module docstring); NaN where undefined.

    ``origin_mm`` is ``(F, 3)``; ``left_mm``/``right_mm`` are ``(F, P, 3)``: the left and right member
    of each pair of joints (ankles, wrists), summed into ``l``; ``up`` the world's vertical axis.
    """
    a, b = horizontal_axes(up)
    lat = np.sum(np.asarray(left_mm, float) - np.asarray(right_mm, float), axis=1)
    n = np.sqrt(lat[:, a] ** 2 + lat[:, b] ** 2)
    bad = ~np.isfinite(n) | (n < MIN_LATERAL_MM) | ~np.isfinite(np.asarray(origin_mm, float)).all(axis=1)
    nn = np.where(bad, 1.0, n)
    c, s = lat[:, a] / nn, lat[:, b] / nn
    rot = np.zeros((len(lat), 3, 3))
    rot[:, a, 0], rot[:, b, 0] = c, s  # x̂: to the left
    rot[:, a, 1], rot[:, b, 1] = -s, c  # ŷ = ẑ × x̂: forward
    rot[:, up, 2] = 1.0  # ẑ: up
    rot[bad] = np.nan
    return rot


def to_body(points_mm: np.ndarray, origin_mm: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Body-frame coordinates ``Rᵀ (X − X_o)`` of ``(F, P, 3)`` points."""
    return np.einsum("fik,fpi->fpk", rot, np.asarray(points_mm, float) - np.asarray(origin_mm, float)[:, None, :])


def from_body(body_mm: np.ndarray, origin_mm: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """World positions ``X_o + R x`` of ``(F, P, 3)`` body-frame points."""
    return np.asarray(origin_mm, float)[:, None, :] + np.einsum("fik,fpk->fpi", rot, np.asarray(body_mm, float))


def to_body_vectors(vectors_mm: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Body-frame components ``Rᵀ v`` of ``(F, P, 3)`` free vectors (velocities)."""
    return np.einsum("fik,fpi->fpk", rot, np.asarray(vectors_mm, float))
