"""Pick calibration frames from a chessboard video: sharp ones, spread over the image and poses.

A video holds hundreds of near-identical board views, many blurred by motion. Frames are read
every ``step`` frames; in each the board is looked for (with the fast check) and its sharpness
measured as the variance of the Laplacian inside the board's bounding box. Sharpness depends
on how large and how textured the board appears, so a frame is compared with its neighbours in
time, which show nearly the same view: a frame whose sharpness is below ``min_sharpness_ratio``
(0.5) × the largest sharpness among the found frames within ``window`` frames of it is motion
blurred and dropped.
From the rest, ``count`` frames are chosen by greedy farthest-point sampling on a descriptor
of where and how the board appears::

    f = (c_x / w, c_y / h, sqrt(A) / sqrt(w h), a_x, a_y)

with ``c`` the board centre, ``A`` its image area (convex hull of the corners) and
``a = (|top edge| − |bottom edge|, |left edge| − |right edge|) / sqrt(A)`` its perspective
foreshortening (tilt). Farthest-point sampling starts from the sharpest frame and then adds,
one by one, the frame whose descriptor is farthest from every frame chosen so far, so the
chosen views cover different image regions, distances and tilts (what Zhang's method needs).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from .calibration import BoardView
from .chessboard import find_corners, to_gray


@dataclass(frozen=True)
class VideoSample:
    """Frames chosen from a video, and the numbers behind the choice.

    Attributes
    ----------
    views:
        The chosen board views, named ``"<video>#<frame>"`` (0-based frame numbers).
    frames:
        Chosen frame numbers, in choice order.
    scanned:
        Number of frames examined.
    found:
        Frame numbers where the board was found.
    sharpness:
        Variance of the Laplacian per found frame.
    """

    views: tuple[BoardView, ...]
    frames: tuple[int, ...]
    scanned: int
    found: tuple[int, ...]
    sharpness: dict[int, float]


def board_descriptor(corners: np.ndarray, image_size: tuple[int, int], pattern: tuple[int, int]) -> np.ndarray:
    """The 5-vector ``f`` of the module docstring for one view."""
    w, h = image_size
    pts = corners.reshape(int(pattern[1]), int(pattern[0]), 2)
    area = float(cv2.contourArea(cv2.convexHull(corners.reshape(-1, 1, 2).astype(np.float32))))
    root = np.sqrt(max(area, 1e-9))
    top = np.linalg.norm(pts[0, -1] - pts[0, 0])
    bottom = np.linalg.norm(pts[-1, -1] - pts[-1, 0])
    left = np.linalg.norm(pts[-1, 0] - pts[0, 0])
    right = np.linalg.norm(pts[-1, -1] - pts[0, -1])
    c = pts.reshape(-1, 2).mean(axis=0)
    return np.array([c[0] / w, c[1] / h, root / np.sqrt(w * h), (top - bottom) / root, (left - right) / root])


def board_sharpness(image: np.ndarray, corners: np.ndarray) -> float:
    """Variance of the Laplacian inside the bounding box of the corners."""
    gray = to_gray(image)
    x, y, bw, bh = cv2.boundingRect(corners.reshape(-1, 1, 2).astype(np.float32))
    roi = gray[max(y, 0):y + bh, max(x, 0):x + bw]
    return float(cv2.Laplacian(roi, cv2.CV_64F).var()) if roi.size else 0.0


def farthest_point_order(features: np.ndarray, first: int, count: int) -> list[int]:
    """Greedy farthest-point sampling: ``count`` row indices of ``features`` starting at ``first``."""
    chosen = [first]
    dist = np.linalg.norm(features - features[first], axis=1)
    while len(chosen) < min(count, len(features)):
        nxt = int(np.argmax(dist))
        if dist[nxt] <= 0:
            break
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(features - features[nxt], axis=1))
    return chosen


def sharp_frames(sharpness: dict[int, float], window: int, ratio: float) -> list[int]:
    """Frames whose sharpness is at least ``ratio`` × the maximum within ``±window`` frames."""
    frames = np.array(sorted(sharpness), dtype=np.int64)
    values = np.array([sharpness[f] for f in frames])
    keep = []
    for f, v in zip(frames, values):
        near = np.abs(frames - f) <= window
        if v >= ratio * values[near].max():
            keep.append(int(f))
    return keep


def sample_video(path: str | Path, pattern: tuple[int, int] = (9, 6), count: int = 20, step: int = 5,
                 min_sharpness_ratio: float = 0.5, window: int = 30) -> VideoSample:
    """Scan every ``step``-th frame of ``path`` and choose up to ``count`` sharp, diverse views.

    ``window`` is in video frames (compare a frame with the views around it).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "video", "file not found")
    if step < 1 or count < 1:
        raise InputError(p, "step/count", "must be positive")
    cap = cv2.VideoCapture(str(p))
    if not cap.isOpened():
        raise InputError(p, "video", "not a video OpenCV can read")
    corners: dict[int, np.ndarray] = {}
    sharp: dict[int, float] = {}
    size: tuple[int, int] | None = None
    scanned = 0
    frame_no = -1
    try:
        while True:
            ok = cap.grab()
            if not ok:
                break
            frame_no += 1
            if frame_no % step:
                continue
            ok, img = cap.retrieve()
            if not ok:
                break
            scanned += 1
            size = (int(img.shape[1]), int(img.shape[0]))
            c = find_corners(img, pattern, fast=True)
            if c is not None:
                corners[frame_no] = c
                sharp[frame_no] = board_sharpness(img, c)
    finally:
        cap.release()
    if scanned == 0:
        raise InputError(p, "video", "no frames could be read")
    found = tuple(sorted(corners))
    if not found:
        return VideoSample(views=(), frames=(), scanned=scanned, found=(), sharpness={})
    keep = sharp_frames(sharp, window, min_sharpness_ratio)
    feats = np.array([board_descriptor(corners[f], size, pattern) for f in keep])
    first = int(np.argmax([sharp[f] for f in keep]))
    order = [keep[i] for i in farthest_point_order(feats, first, count)]
    views = tuple(BoardView(name=f"{p.name}#{f}", image_size=size, corners=corners[f]) for f in order)
    return VideoSample(views=views, frames=tuple(order), scanned=scanned, found=found, sharpness=sharp)
