"""3D labels in camera coordinates, per image, with the camera: ``labels_3d.json`` and ``labels_3d.npz``.

What single-image 3D pose loaders want (Human3.6M's COCO-style ``joint_3d`` + ``camera``,
3DPW's ``cam_poses`` / ``cam_intrinsics``): every labelled image's joints in the camera frame and
the camera that took it.

Conventions (written into the file as ``conventions``):

* **camera frame** (OpenCV): origin at the optical centre, ``x`` right, ``y`` down, ``z`` forward
  (along the optical axis); millimetres;
* **world frame**: the take's, millimetres, Z up;
* ``R`` (3×3) and ``t`` (3, mm) map world to camera: ``X_c = R X_w + t``; the camera centre is
  ``−Rᵀ t``;
* **pixels**: ``u = π(K, dist, X_c)``, OpenCV's pin-hole with distortion: ``(x, y) = (X_c/Z_c,
  Y_c/Z_c)`` distorted by ``dist`` = ``k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, τx, τy]]]]``
  (``cv2.projectPoints`` with zero rotation and translation), then ``u = K (x_d, y_d, 1)``; pixel
  ``(0, 0)`` is the centre of the top-left pixel;
* ``keypoints_3d_cam`` / ``keypoints_3d_world``: ``J × 3`` mm, ``null`` (JSON) / NaN (NPZ) where
  the joint has no 3D position or the joint set cannot give it (``joint_mask`` False);
* ``sigma_mm``: per-joint 1-σ uncertainty of the 3D position (mm) when the reconstruction
  provides it, otherwise absent;
* ``image_id`` / annotation ``id`` are those of the COCO keypoint file beside it.

The NPZ holds the same content as arrays (``N`` annotated images): ``K`` (3, 3), ``dist`` (n,),
``R`` (3, 3), ``t`` (3,), ``width``, ``height``, ``joints`` (J,), ``joint_mask`` (J,),
``image_id``, ``video_frame``, ``mocap_frame`` (N,), ``file_name`` (N,), ``keypoints_2d``
(N, J, 2) px, ``visibility`` (N, J) COCO flags, ``keypoints_3d_cam``, ``keypoints_3d_world``
(N, J, 3) mm and, when present, ``sigma_mm`` (N, J).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..jsonable import jsonable
from .camera_file import Camera

FORMAT = "wasou-ik labels_3d"
VERSION = 1
CONVENTIONS = {
    "camera_frame": "OpenCV: x right, y down, z forward (optical axis); millimetres",
    "world_frame": "the take's: millimetres, Z up",
    "extrinsics": "X_cam = R @ X_world + t (R 3x3, t mm); camera centre = -R.T @ t",
    "projection": "OpenCV pin-hole with distortion: cv2.projectPoints(X_cam, 0, 0, K, dist); pixel (0,0) is the "
                  "centre of the top-left pixel",
    "distortion": "OpenCV order k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4[, tx, ty]]]]",
    "missing": "null (JSON) / NaN (NPZ): no 3D position, or the joint set cannot give the joint (joint_mask false)",
    "sigma_mm": "1-sigma 3D uncertainty per joint (mm), present only when the reconstruction provides it",
}


@dataclass(frozen=True)
class Labels3D:
    """Camera-frame 3D labels of ``N`` images (see the module docstring for the conventions).

    Attributes
    ----------
    joints, joint_mask:
        ``J`` names and which of them the joint set can give.
    image_id, video_frame, mocap_frame:
        ``(N,)`` ints (``image_id`` as in the COCO file).
    file_name:
        ``N`` image file names.
    keypoints_2d, visibility:
        ``(N, J, 2)`` px (NaN where ``v == 0``) and ``(N, J)`` COCO flags.
    world_mm, cam_mm:
        ``(N, J, 3)`` positions in the world and in the camera frame.
    sigma_mm:
        ``(N, J)`` or ``None``.
    """

    joints: tuple[str, ...]
    joint_mask: np.ndarray
    image_id: np.ndarray
    video_frame: np.ndarray
    mocap_frame: np.ndarray
    file_name: tuple[str, ...]
    keypoints_2d: np.ndarray
    visibility: np.ndarray
    world_mm: np.ndarray
    cam_mm: np.ndarray
    sigma_mm: np.ndarray | None = None


def to_camera(world_mm: np.ndarray, camera: Camera) -> np.ndarray:
    """``X_c = R X_w + t`` for ``(..., 3)`` world points (NaN stays NaN)."""
    return np.asarray(world_mm, float) @ camera.rotation.T + camera.tvec


def labels_3d(camera: Camera, joints: tuple[str, ...], joint_mask: np.ndarray, image_id: np.ndarray,
              video_frame: np.ndarray, mocap_frame: np.ndarray, file_name: tuple[str, ...], keypoints_2d: np.ndarray,
              visibility: np.ndarray, world_mm: np.ndarray, sigma_mm: np.ndarray | None = None) -> Labels3D:
    """Assemble :class:`Labels3D`; masked joints are NaN in every array."""
    m = np.asarray(joint_mask, bool)
    w = np.where(m[None, :, None], np.asarray(world_mm, float), np.nan)
    s = None if sigma_mm is None else np.where(m[None, :], np.asarray(sigma_mm, float), np.nan)
    return Labels3D(joints=tuple(joints), joint_mask=m, image_id=np.asarray(image_id, np.int64),
                    video_frame=np.asarray(video_frame, np.int64), mocap_frame=np.asarray(mocap_frame, np.int64),
                    file_name=tuple(file_name), keypoints_2d=np.asarray(keypoints_2d, float),
                    visibility=np.asarray(visibility, np.int64), world_mm=w, cam_mm=to_camera(w, camera), sigma_mm=s)


def camera_block(camera: Camera) -> dict:
    """``{"K", "dist", "R", "t", "width", "height"}`` of a posed camera (world → camera, mm)."""
    return {"K": camera.camera_matrix.tolist(), "dist": camera.dist_coeffs.tolist(),
            "R": camera.rotation.tolist(), "t": camera.tvec.tolist(),
            "width": int(camera.image_size[0]), "height": int(camera.image_size[1])}


def _points(a: np.ndarray, nd: int = 4) -> list:
    return [None if not np.all(np.isfinite(p)) else jsonable(p, nd) for p in a]


def save_labels_3d(labels: Labels3D, camera: Camera, json_path: str | Path, npz_path: str | Path) -> None:
    """Write ``labels_3d.json`` and ``labels_3d.npz`` (layouts in the module docstring), atomically."""
    cam = camera_block(camera)
    images, anns = [], []
    for i in range(len(labels.image_id)):
        images.append({"id": int(labels.image_id[i]), "file_name": labels.file_name[i],
                       "video_frame": int(labels.video_frame[i]), "mocap_frame": int(labels.mocap_frame[i]),
                       "camera": cam})
        ann = {"id": i + 1, "image_id": int(labels.image_id[i]),
               "keypoints_3d_cam": _points(labels.cam_mm[i]), "keypoints_3d_world": _points(labels.world_mm[i])}
        if labels.sigma_mm is not None:
            ann["sigma_mm"] = jsonable(labels.sigma_mm[i], 3)
        anns.append(ann)
    doc = {"format": FORMAT, "version": VERSION, "conventions": CONVENTIONS, "joints": list(labels.joints),
           "joint_mask": [bool(v) for v in labels.joint_mask], "images": images, "annotations": anns}
    with atomic_file(Path(json_path)) as tmp:
        tmp.write_text(json.dumps(doc), encoding="utf-8")
    arrays = dict(K=camera.camera_matrix, dist=camera.dist_coeffs, R=camera.rotation, t=camera.tvec,
                  width=np.int64(camera.image_size[0]), height=np.int64(camera.image_size[1]),
                  joints=np.array(labels.joints), joint_mask=labels.joint_mask, image_id=labels.image_id,
                  video_frame=labels.video_frame, mocap_frame=labels.mocap_frame, file_name=np.array(labels.file_name),
                  keypoints_2d=labels.keypoints_2d, visibility=labels.visibility,
                  keypoints_3d_cam=labels.cam_mm, keypoints_3d_world=labels.world_mm)
    if labels.sigma_mm is not None:
        arrays["sigma_mm"] = labels.sigma_mm
    with atomic_file(Path(npz_path)) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
