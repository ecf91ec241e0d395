"""The camera: intrinsics, distortion and (optionally) the pose of the world in the camera.

A :class:`Camera` is the pin-hole model of OpenCV. A world point ``X`` (millimetres) maps to the
camera frame by the extrinsics ``(rvec, tvec)`` (world → camera, Rodrigues vector and
translation in millimetres)::

    X_c = R(rvec) X + tvec

and to pixels by the camera matrix ``K`` after the distortion ``D`` of the normalised point
``(x, y) = (X_c / Z_c, Y_c / Z_c)`` (OpenCV order ``k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tx, ty]]]]``)::

    u = fx x_d + cx,   v = fy y_d + cy,   K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]

Pixel coordinates follow OpenCV: ``(0, 0)`` is the centre of the top-left pixel, ``x`` to the
right, ``y`` down.

File format (JSON, what ``wasou-ik calibrate`` writes and every later command reads)::

    {"format": "wasou-ik camera", "version": 1,
     "image_size": [width, height],
     "camera_matrix": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
     "dist_coeffs": [k1, k2, p1, p2, k3],
     "rms": 0.196,                             # px, calibration reprojection RMS (null if unknown)
     "rvec": [..3..], "tvec": [..3.. mm],      # optional: extrinsics, world -> camera
     "per_image_rms": {"left01.jpg": 0.17},    # optional: calibration RMS per image (px)
     "not_found": ["left10.jpg"],              # optional: images where the board was not found
     "per_point_error_px": [0.3, ...]}         # optional: PnP reprojection error per point

:func:`load_camera` checks every field and raises :class:`~wasou_ik.errors.InputError` naming the
file, the field and the problem.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

from ..atomic import atomic_file
from ..jsonable import jsonable
from ..errors import InputError

FORMAT = "wasou-ik camera"
VERSION = 1
_DIST_LENGTHS = (4, 5, 8, 12, 14)


@dataclass(frozen=True)
class Camera:
    """Pin-hole camera with OpenCV distortion and optional world → camera extrinsics.

    Attributes
    ----------
    image_size:
        ``(width, height)`` in pixels.
    camera_matrix:
        ``(3, 3)`` intrinsic matrix ``K`` in pixels.
    dist_coeffs:
        ``(n,)`` distortion coefficients in OpenCV order, ``n`` in 4, 5, 8, 12, 14.
    rms:
        Calibration reprojection RMS in pixels (``nan`` when unknown).
    rvec, tvec:
        Extrinsics (world → camera): Rodrigues vector (rad) and translation (mm); ``None`` if unposed.
    per_image_rms:
        Calibration RMS per image name (px).
    not_found:
        Calibration images in which the board was not found.
    per_point_error_px:
        Reprojection error of each PnP point (px), in the order of the point file.
    source:
        File the camera was read from, for messages.
    """

    image_size: tuple[int, int]
    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray = field(default_factory=lambda: np.zeros(5))
    rms: float = math.nan
    rvec: np.ndarray | None = None
    tvec: np.ndarray | None = None
    per_image_rms: dict[str, float] = field(default_factory=dict)
    not_found: tuple[str, ...] = ()
    per_point_error_px: tuple[float, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        src = self.source or "camera"
        w, h = (int(v) for v in self.image_size)
        if w <= 0 or h <= 0:
            raise InputError(src, "image_size", f"width and height must be positive, got {self.image_size!r}")
        k = np.array(self.camera_matrix, dtype=np.float64)
        _check_camera_matrix(k, src)
        d = np.array(self.dist_coeffs, dtype=np.float64).ravel()
        if d.size not in _DIST_LENGTHS or not np.all(np.isfinite(d)):
            raise InputError(src, "dist_coeffs", f"need {', '.join(map(str, _DIST_LENGTHS))} finite numbers, got {d.size}")
        if (self.rvec is None) != (self.tvec is None):
            raise InputError(src, "rvec/tvec", "give both extrinsics or neither")
        r = t = None
        if self.rvec is not None:
            r = np.array(self.rvec, dtype=np.float64).ravel()
            t = np.array(self.tvec, dtype=np.float64).ravel()
            for name, v in (("rvec", r), ("tvec", t)):
                if v.size != 3 or not np.all(np.isfinite(v)):
                    raise InputError(src, name, "must be 3 finite numbers")
            r.setflags(write=False)
            t.setflags(write=False)
        k.setflags(write=False)
        d.setflags(write=False)
        object.__setattr__(self, "image_size", (w, h))
        object.__setattr__(self, "camera_matrix", k)
        object.__setattr__(self, "dist_coeffs", d)
        object.__setattr__(self, "rvec", r)
        object.__setattr__(self, "tvec", t)
        object.__setattr__(self, "rms", float(self.rms) if self.rms is not None else math.nan)
        object.__setattr__(self, "per_image_rms", {str(a): float(b) for a, b in dict(self.per_image_rms).items()})
        object.__setattr__(self, "not_found", tuple(str(n) for n in self.not_found))
        object.__setattr__(self, "per_point_error_px", tuple(float(e) for e in self.per_point_error_px))

    @property
    def is_posed(self) -> bool:
        """True when the extrinsics are known."""
        return self.rvec is not None

    @property
    def rotation(self) -> np.ndarray:
        """``(3, 3)`` world → camera rotation ``R(rvec)`` (``cv2.Rodrigues``)."""
        self._need_pose("rotation")
        return cv2.Rodrigues(self.rvec)[0]

    @property
    def centre_mm(self) -> np.ndarray:
        """Camera centre in world millimetres, ``C = -R^T t``."""
        self._need_pose("centre_mm")
        return -self.rotation.T @ self.tvec

    def with_pose(self, rvec: np.ndarray, tvec: np.ndarray, **changes) -> "Camera":
        """The same intrinsics with extrinsics ``(rvec, tvec)`` (world → camera, mm)."""
        return replace(self, rvec=np.asarray(rvec, float).ravel(), tvec=np.asarray(tvec, float).ravel(), **changes)

    def _need_pose(self, what: str) -> None:
        if self.rvec is None:
            raise InputError(self.source or "camera", "rvec", f"{what} needs extrinsics; run `wasou-ik pnp` first")

    def to_dict(self) -> dict:
        """The JSON-ready content of the camera file (see the module docstring)."""
        out: dict = {
            "format": FORMAT,
            "version": VERSION,
            "image_size": list(self.image_size),
            "camera_matrix": self.camera_matrix.tolist(),
            "dist_coeffs": self.dist_coeffs.tolist(),
            "rms": jsonable(self.rms),
        }
        if self.rvec is not None:
            out["rvec"] = self.rvec.tolist()
            out["tvec"] = self.tvec.tolist()
        if self.per_image_rms:
            out["per_image_rms"] = dict(self.per_image_rms)
        if self.not_found:
            out["not_found"] = list(self.not_found)
        if self.per_point_error_px:
            out["per_point_error_px"] = list(self.per_point_error_px)
        return out


def _check_camera_matrix(k: np.ndarray, src: str) -> None:
    if k.shape != (3, 3) or not np.all(np.isfinite(k)):
        raise InputError(src, "camera_matrix", f"must be a finite 3x3 matrix, got shape {k.shape}")
    if not (k[0, 0] > 0 and k[1, 1] > 0):
        raise InputError(src, "camera_matrix", f"focal lengths must be positive, got fx={k[0, 0]}, fy={k[1, 1]}")
    if abs(k[1, 0]) > 0 or abs(k[2, 0]) > 0 or abs(k[2, 1]) > 0 or abs(k[2, 2] - 1.0) > 1e-9:
        raise InputError(src, "camera_matrix", "must be upper triangular with last row [0, 0, 1]")


def _numbers(data: dict, key: str, src: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        arr = np.array(data[key], dtype=np.float64)
    except KeyError:
        raise InputError(src, key, "missing") from None
    except (TypeError, ValueError):
        raise InputError(src, key, "must be numbers") from None
    if shape is not None and arr.shape != shape:
        raise InputError(src, key, f"must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(src, key, "must be finite numbers")
    return arr


def camera_from_dict(data: object, source: str = "camera") -> Camera:
    """A :class:`Camera` from parsed JSON ``data``; every field checked, errors name ``source``."""
    src = str(source)
    if not isinstance(data, dict):
        raise InputError(src, "json", "top level must be an object")
    if data.get("format", FORMAT) != FORMAT:
        raise InputError(src, "format", f"expected {FORMAT!r}, got {data.get('format')!r}")
    if int(data.get("version", VERSION)) > VERSION:
        raise InputError(src, "version", f"file version {data.get('version')} is newer than this program ({VERSION})")
    size = _numbers(data, "image_size", src, (2,))
    if np.any(size != np.round(size)) or np.any(size <= 0):
        raise InputError(src, "image_size", f"must be two positive integers, got {data['image_size']!r}")
    k = _numbers(data, "camera_matrix", src, (3, 3))
    _check_camera_matrix(k, src)
    d = _numbers(data, "dist_coeffs", src).ravel()
    if d.size not in _DIST_LENGTHS:
        raise InputError(src, "dist_coeffs", f"need {', '.join(map(str, _DIST_LENGTHS))} numbers, got {d.size}")
    rms = data.get("rms")
    if rms is not None and not isinstance(rms, (int, float)):
        raise InputError(src, "rms", f"must be a number or null, got {rms!r}")
    rvec = tvec = None
    if "rvec" in data or "tvec" in data:
        rvec = _numbers(data, "rvec", src, (3,))
        tvec = _numbers(data, "tvec", src, (3,))
    per_image = data.get("per_image_rms", {})
    if not isinstance(per_image, dict):
        raise InputError(src, "per_image_rms", "must be an object image -> rms")
    not_found = data.get("not_found", [])
    if not isinstance(not_found, list):
        raise InputError(src, "not_found", "must be a list of image names")
    errs = data.get("per_point_error_px", [])
    if not isinstance(errs, list):
        raise InputError(src, "per_point_error_px", "must be a list of numbers")
    try:
        per_image = {str(a): float(b) for a, b in per_image.items()}
        errs = [float(e) for e in errs]
    except (TypeError, ValueError):
        raise InputError(src, "per_image_rms", "values must be numbers") from None
    return Camera(image_size=(int(size[0]), int(size[1])), camera_matrix=k, dist_coeffs=d,
                  rms=math.nan if rms is None else float(rms), rvec=rvec, tvec=tvec,
                  per_image_rms=per_image, not_found=tuple(not_found), per_point_error_px=tuple(errs),
                  source=src)


def load_camera(path: str | Path) -> Camera:
    """Read a camera JSON file; a missing file, bad JSON or a bad field is an :class:`InputError`."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "camera", "file not found")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(p, "json", f"does not parse: {exc}") from None
    return camera_from_dict(data, str(p))


def save_camera(camera: Camera, path: str | Path) -> Path:
    """Write ``camera`` as JSON to ``path`` atomically; returns the path."""
    p = Path(path)
    with atomic_file(p) as tmp:
        tmp.write_text(json.dumps(camera.to_dict(), indent=2) + "\n", encoding="utf-8")
    return p
