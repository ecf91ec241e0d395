"""Shape distance: how alike two body shapes are, whatever the place and heading of each frame.

The MRF (eq. 1, eq. 10) compares positions after *one* rigid alignment of the whole take
(:mod:`matching.alignment`). Two takes that cover different ground (``131_01`` walks 2.6 m,
``131_02`` 1.7 m at a quarter of the speed; ``007_05`` walks 0.8 m further than ``007_04``) have no
single alignment under which the same moments coincide, and the map then follows the place on
the floor instead of the pose. The distance of this module does not
care where the actor stands or faces in either frame:

* the **shape distance** of two frames ``a`` and ``b`` (``(J, 3)`` mm, the same joints) is the
  root-mean-square joint distance after the best turn ``ψ`` about the vertical axis and the best
  shift ``t`` (3-D) *for that pair of frames*,

      d(a, b) = sqrt( min_{ψ, t} (1/J) Σ_j ‖R(ψ) a_j + t − b_j‖² ).

  With ``ā``, ``b̄`` the joints centred on their frame's mean, ``h`` the two horizontal
  coordinates and ``u`` the vertical one, the minimum is in closed form (the planar Procrustes
  problem): ``J d² = Σ|ā_h|² + Σ|b̄_h|² − 2 sqrt(P² + Q²) + Σ(ā_u − b̄_u)²`` with
  ``P = Σ ā_h · b̄_h`` and ``Q = Σ ā_h × b̄_h``; every term is a matrix product, so the whole
  ``(Na, Nb)`` table costs a few BLAS calls;
* it is one of the evaluation's candidate oracles (:mod:`wasou_ik.evaluation.match_oracle`,
  placement ``"shape"``): a DTW through the table of all joints. It fits the hidden joints better
  than the matching's map on the five shared pairs, but worse than the head-relative posture of
  :mod:`matching.posture_map`, which is how the IK places the suit pose (no turn per frame pair).

Its callers interpolate missing samples first (:func:`matching.invariant.filled`, linear in time).
"""

from __future__ import annotations

import numpy as np

from .body_frame import horizontal_axes


def shape_distance(a: np.ndarray, b: np.ndarray, up: int = 2) -> np.ndarray:
    """``(Na, Nb)`` shape distance (mm, see the module) between the frames of ``a`` ``(Na, J, 3)`` and ``b`` ``(Nb, J, 3)``."""
    h1, h2 = horizontal_axes(up)
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    J = a.shape[1]
    ac = a - a.mean(axis=1, keepdims=True)
    bc = b - b.mean(axis=1, keepdims=True)
    a1, a2, au = ac[..., h1], ac[..., h2], ac[..., up]
    b1, b2, bu = bc[..., h1], bc[..., h2], bc[..., up]
    P = a1 @ b1.T + a2 @ b2.T
    Q = a1 @ b2.T - a2 @ b1.T
    horiz = (a1 ** 2 + a2 ** 2).sum(axis=1)[:, None] + (b1 ** 2 + b2 ** 2).sum(axis=1)[None, :] - 2.0 * np.hypot(P, Q)
    vert = (au ** 2).sum(axis=1)[:, None] + (bu ** 2).sum(axis=1)[None, :] - 2.0 * (au @ bu.T)
    return np.sqrt(np.maximum(horiz + vert, 0.0) / J)


def shape_pairs(a: np.ndarray, b: np.ndarray, up: int = 2) -> np.ndarray:
    """``(N,)`` shape distance of frame ``a[i]`` to frame ``b[i]`` (both ``(N, J, 3)``), the diagonal of :func:`shape_distance`."""
    h1, h2 = horizontal_axes(up)
    ac = np.asarray(a, float) - np.mean(a, axis=1, keepdims=True)
    bc = np.asarray(b, float) - np.mean(b, axis=1, keepdims=True)
    P = (ac[..., h1] * bc[..., h1] + ac[..., h2] * bc[..., h2]).sum(axis=1)
    Q = (ac[..., h1] * bc[..., h2] - ac[..., h2] * bc[..., h1]).sum(axis=1)
    horiz = (ac[..., h1] ** 2 + ac[..., h2] ** 2 + bc[..., h1] ** 2 + bc[..., h2] ** 2).sum(axis=1) - 2.0 * np.hypot(P, Q)
    vert = ((ac[..., up] - bc[..., up]) ** 2).sum(axis=1)
    return np.sqrt(np.maximum(horiz + vert, 0.0) / ac.shape[1])
