"""Frames of a synthetic camera: the actor's capsule proxy drawn as a person would be filmed.

For a camera with no video (a synthetic camera, the shipped STEP 4 example) every labelled frame
still needs an image that exists, so the proxy of :mod:`wasou_ik.camera.self_occlusion` is drawn:
each capsule projected (distortion included) as a thick anti-aliased stroke of width
``2 f r / Z_c`` between its end points, far capsules first (painter's algorithm on the depth
of the capsule's centre), shaded by depth, on a plain studio background. The drawing is the
same proxy the self-occlusion test uses, so what the picture hides is what ``v = 1`` says.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..rig import Rig
from ..sides import LEFT, RIGHT
from .camera_file import Camera
from .projection import project_points
from .self_occlusion import CapsuleProxy

_BACKGROUND = (214, 208, 200)
_FLOOR = (176, 170, 160)
_COLOURS = {"left": (90, 170, 60), "right": (50, 110, 210), "mid": (150, 120, 110)}


def render_proxy(world_mm: np.ndarray, camera: Camera, rig: Rig, proxy: CapsuleProxy) -> np.ndarray:
    """A BGR image of the proxy posed at ``(J, 3)`` world positions, seen by ``camera``."""
    w, h = camera.image_size
    img = np.empty((h, w, 3), np.uint8)
    img[:] = _BACKGROUND
    img[int(0.62 * h):] = _FLOOR
    x = np.asarray(world_mm, float)
    if not np.all(np.isfinite(x)):
        return img
    proj = project_points(x, camera)
    depth = proj.depth_mm
    f = float(camera.camera_matrix[0, 0])
    order = np.argsort([-(depth[a] + depth[b]) for a, b in proxy.bones])
    shift = 4
    for k in order:
        a, b = proxy.bones[k]
        if not (proj.in_front[a] and proj.in_front[b]):
            continue
        z = 0.5 * (depth[a] + depth[b])
        width = max(1, int(round(2.0 * f * proxy.radii_mm[k] / z)))
        name = rig.joints[b]
        side = {LEFT: "left", RIGHT: "right"}.get(rig.side(name), "mid")
        shade = float(np.clip(1.25 - z / 12000.0, 0.6, 1.0))
        colour = tuple(int(c * shade) for c in _COLOURS[side])
        pa = tuple(int(round(c * 16)) for c in proj.xy[a])
        pb = tuple(int(round(c * 16)) for c in proj.xy[b])
        cv2.line(img, pa, pb, colour, width, cv2.LINE_AA, shift)
        for p in (pa, pb):
            cv2.circle(img, p, int(8 * width), colour, -1, cv2.LINE_AA, shift)
    return img
