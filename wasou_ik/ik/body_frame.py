"""The head-relative, heading-normalised body frame the pose model works in.

From the visible joints only (head ``h``, wrists and ankles), frame ``n`` gets a rotation ``R(n)``
whose columns are the body axes in world coordinates (Z up):

.. math::

    a = (X_{la} − X_{ra}) + (X_{lw} − X_{rw}), \\qquad
    \\hat x = \\frac{(a_x, a_y, 0)}{‖(a_x, a_y, 0)‖}, \\quad \\hat z = e_z, \\quad \\hat y = \\hat z × \\hat x,

``R = [\\hat x\\; \\hat y\\; \\hat z]`` (``\\hat x`` points to the body's left, ``\\hat y`` forward).
A point ``X`` in the body frame is ``x = Rᵀ (X − X_h)``, and back ``X = X_h + R x``. The heading
is a yaw only: lean and height stay in the coordinates, so the model sees a crouch as a crouch.
Frames where a visible joint is missing or the left-right vector is vertical get NaN. Which
visible joints pair as left and right is told by the rig's ``[sides]`` table, then by their names
(:func:`wasou_ik.sides.lateral_pairs`: ``left_wrist``/``right_wrist``, ``HandL``/``HandR``, ``L_Foot``/``R_Foot``, ...).
"""

from __future__ import annotations

import numpy as np

#: Horizontal length (mm) below which the left-right vector gives no heading.
MIN_LATERAL_MM = 1e-6


def heading_rotations(head_mm: np.ndarray, left_mm: np.ndarray, right_mm: np.ndarray) -> np.ndarray:
    """``(F, 3, 3)`` rotations ``R(n)`` (module docstring); NaN where undefined.

    ``head_mm`` is ``(F, 3)``; ``left_mm``/``right_mm`` are ``(F, P, 3)``: the left and right member
    of each pair of visible joints (ankles, wrists), summed into ``a``.
    """
    a = np.sum(np.asarray(left_mm, float) - np.asarray(right_mm, float), axis=1)
    a[:, 2] = 0.0
    n = np.linalg.norm(a, axis=1)
    bad = ~np.isfinite(n) | (n < MIN_LATERAL_MM) | ~np.isfinite(np.asarray(head_mm, float)).all(axis=1)
    x = a / np.where(bad, 1.0, n)[:, None]
    z = np.zeros_like(x)
    z[:, 2] = 1.0
    y = np.cross(z, x)
    rot = np.stack([x, y, z], axis=2)
    rot[bad] = np.nan
    return rot


def to_body(points_mm: np.ndarray, head_mm: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Body-frame coordinates ``Rᵀ (X − X_h)`` of ``(F, P, 3)`` points."""
    return np.einsum("fik,fpi->fpk", rot, np.asarray(points_mm, float) - np.asarray(head_mm, float)[:, None, :])


def from_body(body_mm: np.ndarray, head_mm: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """World positions ``X_h + R x`` of ``(F, P, 3)`` body-frame points."""
    return np.asarray(head_mm, float)[:, None, :] + np.einsum("fik,fpk->fpi", rot, np.asarray(body_mm, float))


def to_body_vectors(vectors_mm: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Body-frame components ``Rᵀ v`` of ``(F, P, 3)`` free vectors (velocities)."""
    return np.einsum("fik,fpi->fpk", rot, np.asarray(vectors_mm, float))
