"""Chessboard corners: detection with sub-pixel refinement, and the board's 3D model.

The board has ``pattern = (columns, rows)`` *inner* corners (9 × 6 for the classic OpenCV board)
on a square grid of side ``square_mm``. Its model points lie in the board plane ``Z = 0``::

    P_{r c} = (c · s, r · s, 0),   c = 0..columns-1, r = 0..rows-1

in the row-major order that ``cv2.findChessboardCorners`` returns the image corners in.
Detection is ``cv2.findChessboardCorners`` followed by ``cv2.cornerSubPix`` (window 5 × 5,
stop after 30 iterations or a step below 0.1 px), exactly the procedure of OpenCV's own
calibration test.
"""

from __future__ import annotations

import cv2
import numpy as np

#: cornerSubPix half window (px), as in OpenCV's calibration test.
SUBPIX_WINDOW: tuple[int, int] = (5, 5)
#: cornerSubPix stop criteria: 30 iterations or a step below 0.1 px.
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.1)


def board_points(pattern: tuple[int, int], square_mm: float) -> np.ndarray:
    """``(columns·rows, 3)`` float32 model points of the inner corners in millimetres (Z = 0)."""
    cols, rows = int(pattern[0]), int(pattern[1])
    grid = np.zeros((rows * cols, 3), np.float32)
    grid[:, :2] = np.indices((cols, rows)).T.reshape(-1, 2) * float(square_mm)
    return grid


def to_gray(image: np.ndarray) -> np.ndarray:
    """An 8-bit single-channel view of ``image`` (BGR or gray)."""
    if image.ndim == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    return image


def find_corners(image: np.ndarray, pattern: tuple[int, int], fast: bool = False) -> np.ndarray | None:
    """``(N, 1, 2)`` float32 sub-pixel corner positions, or ``None`` when the board is not found.

    ``fast`` adds ``CALIB_CB_FAST_CHECK`` (a quick rejection of frames without a board, for
    scanning videos).
    """
    gray = to_gray(image)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE
    if fast:
        flags += cv2.CALIB_CB_FAST_CHECK
    found, corners = cv2.findChessboardCorners(gray, (int(pattern[0]), int(pattern[1])), flags=flags)
    if not found:
        return None
    return cv2.cornerSubPix(gray, corners, SUBPIX_WINDOW, (-1, -1), SUBPIX_CRITERIA)


def sharpness(image: np.ndarray) -> float:
    """Variance of the Laplacian (a focus / motion-blur measure; larger is sharper)."""
    return float(cv2.Laplacian(to_gray(image), cv2.CV_64F).var())
