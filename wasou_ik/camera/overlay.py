"""Overlays like the paper's Fig. 9: skeletons drawn over a video frame.

Colours follow Fig. 9: the suit take's joints **green**, the reconstruction **red**, and the
joints measured on the kimono take (the visible ones) **blue**. Each layer is drawn as its
skeleton edges (lines between the 2D positions of a bone's two joints, when both are visible)
and joint dots, with OpenCV's anti-aliased drawing on a copy of the frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from ..atomic import atomic_file
from ..errors import WasouError

#: BGR colours of the layers (OpenCV order).
GREEN = (0, 200, 0)
RED = (0, 0, 255)
BLUE = (255, 80, 0)


@dataclass(frozen=True)
class Layer:
    """One skeleton to draw: ``(J, 2)`` pixels, ``(J,)`` visibility, BGR colour, label."""

    xy: np.ndarray
    visible: np.ndarray
    color: tuple[int, int, int]
    label: str = ""


def draw_skeleton(image: np.ndarray, layer: Layer, edges: Sequence[tuple[int, int]] | None,
                  radius: int = 4, thickness: int = 2) -> np.ndarray:
    """Draw ``layer`` onto ``image`` in place (edges first, then joints) and return it."""
    xy, vis = np.asarray(layer.xy, float), np.asarray(layer.visible, bool)
    shift = 4  # sub-pixel drawing: coordinates in 1/16 px
    scale = float(1 << shift)
    for a, b in edges or ():
        if vis[a] and vis[b]:
            pa = tuple(int(round(c * scale)) for c in xy[a])
            pb = tuple(int(round(c * scale)) for c in xy[b])
            cv2.line(image, pa, pb, layer.color, thickness, cv2.LINE_AA, shift)
    for j in np.flatnonzero(vis):
        p = tuple(int(round(c * scale)) for c in xy[j])
        cv2.circle(image, p, int(radius * scale), layer.color, -1, cv2.LINE_AA, shift)
    return image


def render_overlay(image: np.ndarray, layers: Sequence[Layer], edges: Sequence[tuple[int, int]] | None = None,
                   legend: bool = True) -> np.ndarray:
    """A copy of ``image`` (BGR or gray) with every layer drawn, in order, and a small legend."""
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image.copy()
    for layer in layers:
        draw_skeleton(out, layer, edges)
    if legend:
        for k, layer in enumerate(l for l in layers if l.label):
            y = 20 + 18 * k
            cv2.circle(out, (12, y - 5), 5, layer.color, -1, cv2.LINE_AA)
            cv2.putText(out, layer.label, (22, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, layer.color, 1, cv2.LINE_AA)
    return out


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write ``image`` as PNG atomically."""
    p = Path(path)
    with atomic_file(p) as tmp:
        if not cv2.imwrite(str(tmp), image):
            raise WasouError(f"{p}: OpenCV could not write the PNG")
    return p
