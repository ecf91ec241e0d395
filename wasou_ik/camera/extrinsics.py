"""Camera pose from 3D–2D pairs (paper §8.4: extrinsics from the suit take and K_p images).

Given world points ``X_i`` (mm; joints or markers of a take at given frames) and their clicked
image positions ``u_i`` (px), find the world → camera pose ``(R, t)`` minimising

    E(R, t) = Σ_i || u_i − π(K, D, R X_i + t) ||²

with the intrinsics ``K, D`` fixed. A robust start comes from ``cv2.solvePnPRansac``
(EPnP on minimal sets; a pair is an inlier when its reprojection error is below
``threshold_px``), then ``cv2.solvePnPRefineLM`` (Levenberg–Marquardt on ``E``) refines the
pose on the inliers only. The reprojection error ``e_i = ||u_i − π(·)||`` of *every* pair under
the final pose is reported; pairs with ``e_i > threshold_px`` are flagged as outliers (wrong
clicks, or the wrong joint / frame).

Minimum input: 4 pairs when the 3D points are coplanar (a homography fixes the pose), 6 when
they are not (the DLT count; EPnP needs 4 but would leave RANSAC no redundancy); collinear
points never fix a pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError, WasouError
from .camera_file import Camera

#: Default inlier threshold in pixels (a clicked joint is rarely more than a few px off).
THRESHOLD_PX = 4.0
#: Relative singular value below which a point set counts as planar / linear.
_FLAT = 1e-3


@dataclass(frozen=True)
class ExtrinsicsResult:
    """Outcome of :func:`solve_extrinsics`.

    Attributes
    ----------
    camera:
        The input camera with ``rvec``, ``tvec`` and ``per_point_error_px`` set.
    rvec, tvec:
        World → camera Rodrigues vector (rad) and translation (mm).
    errors_px:
        ``(N,)`` reprojection error of every pair under the final pose.
    outliers:
        ``(N,)`` bool, True where ``errors_px > threshold_px``.
    rms_px:
        RMS of the errors over the inliers.
    threshold_px:
        The threshold used.
    """

    camera: Camera
    rvec: np.ndarray
    tvec: np.ndarray
    errors_px: np.ndarray
    outliers: np.ndarray
    rms_px: float
    threshold_px: float

    @property
    def outlier_indices(self) -> tuple[int, ...]:
        """Indices of the flagged pairs."""
        return tuple(int(i) for i in np.flatnonzero(self.outliers))


def point_set_rank(points_mm: np.ndarray) -> int:
    """Affine dimension of a point set: 0 point, 1 line, 2 plane, 3 general (relative tolerance 1e-3)."""
    centred = points_mm - points_mm.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    if s[0] <= 0:
        return 0
    return int(np.sum(s / s[0] > _FLAT))


def reprojection_errors(points_3d_mm: np.ndarray, points_2d: np.ndarray, camera: Camera,
                        rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    """``(N,)`` pixel distance between ``points_2d`` and ``cv2.projectPoints`` of ``points_3d_mm``."""
    proj, _ = cv2.projectPoints(points_3d_mm.reshape(-1, 1, 3), rvec, tvec, camera.camera_matrix, camera.dist_coeffs)
    return np.linalg.norm(proj.reshape(-1, 2) - points_2d, axis=1)


def solve_extrinsics(points_3d_mm: np.ndarray, points_2d: np.ndarray, camera: Camera,
                     threshold_px: float = THRESHOLD_PX, source: str = "points") -> ExtrinsicsResult:
    """World → camera pose from ``(N, 3)`` mm world points and ``(N, 2)`` px image points.

    Raises :class:`InputError` for mismatched shapes, non-finite values, too few pairs or
    degenerate geometry, and :class:`WasouError` when RANSAC finds no consistent pose.
    """
    X = np.asarray(points_3d_mm, dtype=np.float64).reshape(-1, 3)
    u = np.asarray(points_2d, dtype=np.float64).reshape(-1, 2)
    if X.shape[0] != u.shape[0]:
        raise InputError(source, "points", f"{X.shape[0]} 3D points but {u.shape[0]} 2D points")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(u))):
        raise InputError(source, "points", "3D and 2D points must be finite (a joint missing in that frame?)")
    n = X.shape[0]
    if n < 4:
        raise InputError(source, "points", f"{n} 3D-2D pairs; a camera pose needs at least 4 (6 if not coplanar)")
    rank = point_set_rank(X)
    if rank < 2:
        raise InputError(source, "points", f"the {n} 3D points are {'one point' if rank == 0 else 'collinear'}; they cannot fix a camera pose")
    if rank == 3 and n < 6:
        raise InputError(source, "points", f"{n} non-coplanar 3D-2D pairs; need at least 6 (or 4 coplanar)")
    K, D = camera.camera_matrix, camera.dist_coeffs
    ok, rvec, tvec, inliers = cv2.solvePnPRansac(X.reshape(-1, 1, 3), u.reshape(-1, 1, 2), K, D,
                                                 iterationsCount=1000, reprojectionError=float(threshold_px),
                                                 confidence=0.999,
                                                 flags=cv2.SOLVEPNP_EPNP if rank == 3 else cv2.SOLVEPNP_IPPE)
    if not ok or inliers is None or len(inliers) < 4:
        raise WasouError(f"{source}: no camera pose fits the points within {threshold_px} px (RANSAC found "
                         f"{0 if inliers is None else len(inliers)} consistent pairs of {n})")
    idx = np.ravel(inliers)
    rvec, tvec = cv2.solvePnPRefineLM(X[idx].reshape(-1, 1, 3), u[idx].reshape(-1, 1, 2), K, D, rvec, tvec)
    # A second pass: re-select inliers under the refined pose and refine again on them.
    err = reprojection_errors(X, u, camera, rvec, tvec)
    idx2 = np.flatnonzero(err <= threshold_px)
    if len(idx2) >= 4 and not np.array_equal(idx2, np.sort(idx)):
        rvec, tvec = cv2.solvePnPRefineLM(X[idx2].reshape(-1, 1, 3), u[idx2].reshape(-1, 1, 2), K, D, rvec, tvec)
        err = reprojection_errors(X, u, camera, rvec, tvec)
    rvec, tvec = np.ravel(rvec).copy(), np.ravel(tvec).copy()
    outliers = err > threshold_px
    inl = err[~outliers]
    rms = float(np.sqrt(np.mean(inl ** 2))) if inl.size else float("nan")
    posed = camera.with_pose(rvec, tvec, per_point_error_px=tuple(float(e) for e in err))
    return ExtrinsicsResult(camera=posed, rvec=rvec, tvec=tvec, errors_px=err, outliers=outliers,
                            rms_px=rms, threshold_px=float(threshold_px))
