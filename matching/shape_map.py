"""Shape time map: which suit moment shows the same body shape, judged frame pair by frame pair.

The MRF (eq. 1, eq. 10) compares positions after *one* rigid alignment of the whole take
(:mod:`matching.alignment`). Two takes that cover different ground (``131_01`` walks 2.6 m,
``131_02`` 1.7 m at a quarter of the speed; ``007_05`` walks 0.8 m further than ``007_04``) have no
single alignment under which the same moments coincide, and the map then follows the place on
the floor instead of the pose. This module gives a second, independent estimate that does not
care where the actor stands or faces in either take:

* the **shape distance** of two frames ``a`` and ``b`` (``(J, 3)`` mm, the same joints) is the
  root-mean-square joint distance after the best turn ``ψ`` about the vertical axis and the best
  shift ``t`` (3-D) *for that pair of frames*,

      d(a, b) = sqrt( min_{ψ, t} (1/J) Σ_j ‖R(ψ) a_j + t − b_j‖² ).

  With ``ā``, ``b̄`` the joints centred on their frame's mean, ``h`` the two horizontal
  coordinates and ``u`` the vertical one, the minimum is in closed form (the planar Procrustes
  problem): ``J d² = Σ|ā_h|² + Σ|b̄_h|² − 2 sqrt(P² + Q²) + Σ(ā_u − b̄_u)²`` with
  ``P = Σ ā_h · b̄_h`` and ``Q = Σ ā_h × b̄_h``; every term is a matrix product, so the whole
  ``(Na, Nb)`` table costs a few BLAS calls;
* the **shape map** is the dynamic time warping (:func:`matching.invariant.dtw_rows`) through that
  table with no step cost (the only prior is that time runs forward in both takes): every kimono
  frame is on the path, its start and end in the suit are free. ``k2s(c)`` is the mean suit frame
  the path pairs with kimono frame ``c``. It runs on every :data:`STEP`-th frame of both takes
  (15 fps at 59.94 fps, 16 times fewer cells) and is interpolated back; it is used to judge the
  MRF map at the 0.5 s scale of the flags (:mod:`matching.diagnostics`), far coarser than 4 frames.

Missing samples are interpolated linearly in time for this estimate only.
The evaluation's oracle (:mod:`wasou_ik.evaluation.match_oracle`) uses the same distance on
every joint of the hidden truth; here it sees the visible joints only.
"""

from __future__ import annotations

import numpy as np

from .invariant import STEP, _filled, dtw_rows


def filled(x: np.ndarray) -> np.ndarray:
    """``(N, J, 3)`` with missing samples interpolated linearly in time per joint (edges held)."""
    return _filled(x)


def _axes(up: int) -> tuple[int, int]:
    return [(1, 2), (2, 0), (0, 1)][up]


def shape_distance(a: np.ndarray, b: np.ndarray, up: int = 2) -> np.ndarray:
    """``(Na, Nb)`` shape distance (mm, see the module) between the frames of ``a`` ``(Na, J, 3)`` and ``b`` ``(Nb, J, 3)``."""
    h1, h2 = _axes(up)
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
    h1, h2 = _axes(up)
    ac = np.asarray(a, float) - np.mean(a, axis=1, keepdims=True)
    bc = np.asarray(b, float) - np.mean(b, axis=1, keepdims=True)
    P = (ac[..., h1] * bc[..., h1] + ac[..., h2] * bc[..., h2]).sum(axis=1)
    Q = (ac[..., h1] * bc[..., h2] - ac[..., h2] * bc[..., h1]).sum(axis=1)
    horiz = (ac[..., h1] ** 2 + ac[..., h2] ** 2 + bc[..., h1] ** 2 + bc[..., h2] ** 2).sum(axis=1) - 2.0 * np.hypot(P, Q)
    vert = ((ac[..., up] - bc[..., up]) ** 2).sum(axis=1)
    return np.sqrt(np.maximum(horiz + vert, 0.0) / ac.shape[1])


def shape_map(kimono: np.ndarray, suit: np.ndarray, up: int = 2, step: int = STEP) -> np.ndarray:
    """``(Nc,)`` fractional suit row of every kimono row by the shape DTW (see the module); both at one rate."""
    k = filled(kimono)
    s = filled(suit)
    nc = k.shape[0]
    rows = np.arange(0, nc, step)
    cols = np.arange(0, s.shape[0], step)
    path = dtw_rows(shape_distance(k[rows], s[cols], up))
    return np.interp(np.arange(nc, dtype=float), rows.astype(float), path * step)
