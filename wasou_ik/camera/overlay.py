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
        draw_legend(out, [(l.label, l.color) for l in layers if l.label])
    return out


def draw_legend(image: np.ndarray, entries: Sequence[tuple[str, tuple[int, int, int]]]) -> np.ndarray:
    """A legend in the top-left corner, in place: one coloured dot and label per entry on an
    opaque white box, text height about 2.2 % of the image height (at least 13 px) so it stays
    legible when the report shrinks the frame."""
    if not entries:
        return image
    h = image.shape[0]
    scale = max(0.45, 0.022 * h / 22.0)
    thick = max(1, int(round(scale * 1.6)))
    font = cv2.FONT_HERSHEY_SIMPLEX
    sizes = [cv2.getTextSize(t, font, scale, thick)[0] for t, _c in entries]
    line = int(max(s[1] for s in sizes) * 1.8)
    dot = max(4, line // 4)
    pad = max(4, line // 4)
    width = 2 * pad + 3 * dot + max(s[0] for s in sizes)
    height = 2 * pad + line * len(entries)
    cv2.rectangle(image, (4, 4), (4 + width, 4 + height), (255, 255, 255), -1)
    cv2.rectangle(image, (4, 4), (4 + width, 4 + height), (120, 120, 120), 1)
    for k, (text, colour) in enumerate(entries):
        y = 4 + pad + line * k + line // 2
        cv2.circle(image, (4 + pad + dot, y), dot, colour, -1, cv2.LINE_AA)
        cv2.putText(image, text, (4 + pad + 3 * dot, y + sizes[k][1] // 2), font, scale, (30, 30, 30), thick, cv2.LINE_AA)
    return image


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write ``image`` as PNG atomically."""
    p = Path(path)
    with atomic_file(p) as tmp:
        if not cv2.imwrite(str(tmp), image):
            raise WasouError(f"{p}: OpenCV could not write the PNG")
    return p
