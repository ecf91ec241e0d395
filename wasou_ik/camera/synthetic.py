"""A camera placed by hand: looking at a point from a distance, for demos and tests.

The camera centre is ``C = T + d · (cos e cos a, cos e sin a, sin e)`` in the world's ground
plane axes (``a`` azimuth about the up axis, measured from the first ground axis; ``e`` elevation
above the ground), looking at the target ``T``. Its axes (OpenCV: x right, y down, z forward) are

    z_c = (T − C) / |T − C|,   x_c = z_c × up / |z_c × up|,   y_c = z_c × x_c,

so the world → camera rotation has rows ``x_c, y_c, z_c`` and ``t = −R C``. The focal length comes
from the horizontal field of view, ``f = (w / 2) / tan(fov / 2)`` (square pixels), with the
principal point at the image centre ``((w − 1) / 2, (h − 1) / 2)``.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..errors import InputError
from .camera_file import Camera

_AXES = {"x": 0, "y": 1, "z": 2}


def synthetic_camera(target_mm: np.ndarray, distance_mm: float, image_size: tuple[int, int] = (1920, 1080),
                     fov_deg: float = 60.0, azimuth_deg: float = 0.0, elevation_deg: float = 10.0,
                     up_axis: str = "z", dist_coeffs: np.ndarray | None = None) -> Camera:
    """A posed :class:`Camera` ``distance_mm`` from ``target_mm`` looking at it (see module docstring)."""
    if distance_mm <= 0:
        raise InputError("synthetic_camera", "distance_mm", f"must be positive, got {distance_mm}")
    if not 0 < fov_deg < 180:
        raise InputError("synthetic_camera", "fov_deg", f"must be in (0, 180), got {fov_deg}")
    if abs(elevation_deg) >= 90:
        raise InputError("synthetic_camera", "elevation_deg", "must be within (-90, 90): the view direction may not be vertical")
    if up_axis not in _AXES:
        raise InputError("synthetic_camera", "up_axis", f"must be x, y or z, got {up_axis!r}")
    u = _AXES[up_axis]
    g1, g2 = [(u + 1) % 3, (u + 2) % 3]
    up = np.zeros(3)
    up[u] = 1.0
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    direction = np.zeros(3)
    direction[g1], direction[g2], direction[u] = np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)
    target = np.asarray(target_mm, dtype=np.float64).reshape(3)
    centre = target + float(distance_mm) * direction
    z = (target - centre) / np.linalg.norm(target - centre)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.vstack([x, y, z])
    w, h = int(image_size[0]), int(image_size[1])
    f = (w / 2.0) / np.tan(np.radians(fov_deg) / 2.0)
    K = np.array([[f, 0.0, (w - 1) / 2.0], [0.0, f, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
    rvec = cv2.Rodrigues(R)[0].ravel()
    return Camera(image_size=(w, h), camera_matrix=K,
                  dist_coeffs=np.zeros(5) if dist_coeffs is None else np.asarray(dist_coeffs, float),
                  rvec=rvec, tvec=-R @ centre, source="synthetic")
