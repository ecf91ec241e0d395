"""Intrinsic calibration from chessboard images (paper §8.4: K_c images, 38.6 mm squares).

For board views ``i`` with model points ``P_ij`` and detected corners ``p_ij``,
``cv2.calibrateCameraExtended`` minimises the reprojection error over ``K``, the distortion
``D`` and one pose ``(R_i, t_i)`` per view (Zhang's method + Levenberg–Marquardt)::

    min Σ_i Σ_j || p_ij − π(K, D, R_i P_ij + t_i) ||²

The reported RMS is ``sqrt(Σ_ij ||e_ij||² / N)`` over all ``N`` corners (what OpenCV returns),
and per image ``sqrt(Σ_j ||e_ij||² / N_i)``. Intrinsics and RMS do not depend on the square
size; the per-view translations do (millimetres).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import cv2
import numpy as np

from ..errors import InputError, WasouError
from .camera_file import Camera
from .chessboard import board_points, find_corners

log = logging.getLogger(__name__)

#: Fewest board views that make a calibration (the paper used K_c = 4).
MIN_VIEWS = 3


@dataclass(frozen=True)
class BoardView:
    """One image (or video frame) and the corners found in it.

    ``corners`` is ``(N, 1, 2)`` px or ``None`` when the board was not found.
    """

    name: str
    image_size: tuple[int, int]
    corners: np.ndarray | None


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate_camera`.

    Attributes
    ----------
    camera:
        Intrinsics and distortion (unposed), with ``rms``, ``per_image_rms`` and ``not_found`` filled.
    rms:
        Overall reprojection RMS (px).
    per_image_rms:
        RMS per used image (px), by name.
    used:
        Names of the images that entered the calibration.
    not_found:
        Names of the images where the board was not found.
    rvecs, tvecs:
        Board pose per used image (board → camera; tvec in mm).
    """

    camera: Camera
    rms: float
    per_image_rms: dict[str, float]
    used: tuple[str, ...]
    not_found: tuple[str, ...]
    rvecs: tuple[np.ndarray, ...]
    tvecs: tuple[np.ndarray, ...]


def read_image(path: str | Path) -> np.ndarray:
    """An image from disk (BGR); a file OpenCV cannot read is an :class:`InputError`."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "image", "file not found")
    img = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if img is None:
        raise InputError(p, "image", "not an image OpenCV can read")
    return img


def detect_views(images: Iterable[tuple[str, np.ndarray]], pattern: tuple[int, int]) -> list[BoardView]:
    """Corners of the board in every ``(name, image)``; images must all have one size."""
    views: list[BoardView] = []
    for name, img in images:
        size = (int(img.shape[1]), int(img.shape[0]))
        if views and size != views[0].image_size:
            raise InputError(name, "image_size",
                             f"{size[0]}x{size[1]} differs from {views[0].name} ({views[0].image_size[0]}x{views[0].image_size[1]}); "
                             "one calibration needs one camera resolution")
        views.append(BoardView(name=name, image_size=size, corners=find_corners(img, pattern)))
    return views


def calibrate_views(views: Sequence[BoardView], pattern: tuple[int, int] = (9, 6), square_mm: float = 38.6,
                    source: str = "calibrate", min_views: int = MIN_VIEWS) -> CalibrationResult:
    """Calibrate from detected :class:`BoardView` s (see the module docstring for the maths)."""
    if square_mm <= 0:
        raise InputError(source, "square_mm", f"must be positive, got {square_mm}")
    if min_views < MIN_VIEWS:  # one view gave fx 939 against 533 from 13 views: too few to constrain K
        raise InputError(source, "min_views", f"must be at least {MIN_VIEWS}, got {min_views}")
    if not views:
        raise InputError(source, "images", "no images given")
    found = [v for v in views if v.corners is not None]
    missing = tuple(v.name for v in views if v.corners is None)
    if not found:
        raise InputError(source, "images", f"the {pattern[0]}x{pattern[1]} board was found in none of the {len(views)} images")
    if len(found) < min_views:
        raise InputError(source, "images",
                         f"the board was found in only {len(found)} image(s) ({', '.join(v.name for v in found)}); "
                         f"need at least {min_views}" + (f"; not found in: {', '.join(missing)}" if missing else ""))
    for name in missing:
        log.info("board not found in %s", name)
    model = board_points(pattern, square_mm)
    obj = [model] * len(found)
    img = [v.corners for v in found]
    size = found[0].image_size
    try:
        rms, k, d, rvecs, tvecs, _, _, per_view = cv2.calibrateCameraExtended(obj, img, size, None, None)
    except cv2.error as exc:  # pragma: no cover - OpenCV rejects degenerate input
        raise WasouError(f"{source}: calibrateCamera failed: {exc}") from None
    per_image = {v.name: float(e) for v, e in zip(found, np.ravel(per_view))}
    cam = Camera(image_size=size, camera_matrix=k, dist_coeffs=np.ravel(d), rms=float(rms),
                 per_image_rms=per_image, not_found=missing)
    return CalibrationResult(camera=cam, rms=float(rms), per_image_rms=per_image,
                             used=tuple(v.name for v in found), not_found=missing,
                             rvecs=tuple(np.ravel(r) for r in rvecs), tvecs=tuple(np.ravel(t) for t in tvecs))


def calibrate_camera(images: Sequence[str | Path | np.ndarray], pattern: tuple[int, int] = (9, 6),
                     square_mm: float = 38.6, names: Sequence[str] | None = None) -> CalibrationResult:
    """Calibrate a camera from chessboard images (paths or BGR/gray arrays).

    Images where the board is not found are listed in :attr:`CalibrationResult.not_found`;
    it is an :class:`InputError` when none (or fewer than :data:`MIN_VIEWS`) remain, or when
    the images differ in size.
    """
    def items():
        for i, im in enumerate(images):
            if isinstance(im, np.ndarray):
                yield (names[i] if names else f"image{i}"), im
            else:
                yield (names[i] if names else Path(im).name), read_image(im)

    return calibrate_views(detect_views(items(), pattern), pattern, square_mm)
