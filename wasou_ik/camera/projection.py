"""World points to pixels, with the visibility a 2D label needs.

For a posed :class:`~wasou_ik.camera.camera_file.Camera`, ``cv2.projectPoints`` maps a world
point ``X`` (mm) to ``u = π(K, D, R X + t)`` (distortion included). A projection is only
meaningful when the point lies in front of the camera, ``Z_c = (R X + t)_z > 0`` (for points
behind it the pin-hole formula still returns a pixel, mirrored through the centre), and is a
usable label only inside the image: in OpenCV's pixel convention pixel centres are at
integers, so the image covers ``-0.5 ≤ u < w − 0.5`` and ``-0.5 ≤ v < h − 0.5``.

A point must also lie where the distortion model is valid: with strong radial distortion the
polynomial folds back, and points far outside the field of view can land inside the image. So
the normalised radius ``r = ||(X_c, Y_c)|| / Z_c`` must not exceed ``fov_margin`` (1.5) times the
radius of the farthest image corner (undistorted with ``cv2.undistortPoints``); beyond it
``in_image`` is False.

Missing points (NaN) give NaN pixels and are not visible.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError
from .camera_file import Camera


#: Points per ``cv2.projectPoints`` call. The Python binding always computes the (2N × 15)
#: Jacobian; in blocks of ~2000 points it stays in cache (one 500k-point call is 15x slower).
_CHUNK = 2048


@dataclass(frozen=True)
class Projection:
    """Pixels and visibility of projected points; arrays have the input's leading shape.

    Attributes
    ----------
    xy:
        ``(..., 2)`` pixel coordinates (NaN for missing points and points behind the camera).
    visible:
        ``in_front & in_image`` (and the point was not missing).
    in_front:
        Depth ``Z_c > 0`` (False for missing points).
    in_image:
        Pixel inside the image and within the valid field of the distortion model.
    depth_mm:
        ``(...)`` camera-frame depth ``Z_c`` (NaN for missing points).
    """

    xy: np.ndarray
    visible: np.ndarray
    in_front: np.ndarray
    in_image: np.ndarray
    depth_mm: np.ndarray


def _fov_radius(camera: Camera) -> float:
    """Radius in normalised coordinates of the farthest image corner, undistorted."""
    w, h = camera.image_size
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]], np.float64)
    und = cv2.undistortPoints(corners.reshape(-1, 1, 2), camera.camera_matrix, camera.dist_coeffs).reshape(-1, 2)
    pinhole = cv2.undistortPoints(corners.reshape(-1, 1, 2), camera.camera_matrix, None).reshape(-1, 2)
    return float(max(np.linalg.norm(und, axis=1).max(), np.linalg.norm(pinhole, axis=1).max()))


def project_points(points_mm: np.ndarray, camera: Camera, fov_margin: float = 1.5) -> Projection:
    """Project ``(N, 3)`` or ``(F, J, 3)`` world points (mm) through a posed ``camera``.

    ``fov_margin`` scales the normalised radius of the image corners beyond which a point is
    treated as outside the image regardless of where the distortion polynomial puts it.
    """
    if not camera.is_posed:
        raise InputError(camera.source or "camera", "rvec", "camera has no extrinsics; run `wasou-ik pnp` first")
    pts = np.asarray(points_mm, dtype=np.float64)
    if pts.shape[-1:] != (3,):
        raise InputError("points", "shape", f"last axis must be 3 (x, y, z mm), got {pts.shape}")
    lead = pts.shape[:-1]
    flat = pts.reshape(-1, 3)
    ok = np.all(np.isfinite(flat), axis=1)
    # camera-frame coordinates X_c = R X + t (cv2.transform with the 3x4 matrix [R | t])
    rt = np.hstack([camera.rotation, camera.tvec.reshape(3, 1)])
    cam = cv2.transform(np.where(ok[:, None], flat, 0.0).reshape(-1, 1, 3), rt).reshape(-1, 3)
    depth = cam[:, 2].copy()
    depth[~ok] = np.nan
    in_front = ok & (depth > 0)
    xy = np.full((flat.shape[0], 2), np.nan)
    front_idx = np.flatnonzero(in_front)
    for start in range(0, front_idx.size, _CHUNK):
        idx = front_idx[start:start + _CHUNK]
        proj, _ = cv2.projectPoints(flat[idx].reshape(-1, 1, 3), camera.rvec, camera.tvec,
                                    camera.camera_matrix, camera.dist_coeffs)
        xy[idx] = proj.reshape(-1, 2)
    w, h = camera.image_size
    with np.errstate(invalid="ignore"):
        inside = (xy[:, 0] >= -0.5) & (xy[:, 0] < w - 0.5) & (xy[:, 1] >= -0.5) & (xy[:, 1] < h - 0.5)
        radius = np.full(flat.shape[0], np.inf)
        radius[in_front] = np.linalg.norm(cam[in_front, :2] / cam[in_front, 2:3], axis=1)
        in_fov = radius <= fov_margin * _fov_radius(camera)
    in_image = in_front & inside & in_fov
    return Projection(xy=xy.reshape(lead + (2,)), visible=in_image.reshape(lead), in_front=in_front.reshape(lead),
                      in_image=in_image.reshape(lead), depth_mm=depth.reshape(lead))
