"""2D training labels in the COCO keypoint format, and a per-frame CSV.

One category ``person`` whose ``keypoints`` are the rig's joint names (rig order) and whose
``skeleton`` lists the rig's bones as 1-based index pairs (COCO's convention). Each video frame
is an ``image`` (``id``, ``file_name``, ``width``, ``height``, plus ``video_frame`` and
``mocap_frame``); each frame with at least one labelled joint gets one ``annotation`` with
``keypoints = [x1, y1, v1, x2, y2, v2, ...]``.

Visibility flags (COCO: 0 not labelled, 1 labelled but not visible, 2 labelled and visible):

* ``v = 2``: the joint projects inside the image and is one the kimono leaves visible
  (the rig's ``visible`` joints J′, e.g. head, wrists, ankles);
* ``v = 1``: the joint projects inside the image but is hidden under the kimono (J \\ J′). Its
  position is known from the reconstruction, so it *is* labelled; it is occluded, which is
  exactly COCO's "labelled but not visible" (``hidden_visibility=2`` labels them as visible);
* ``v = 0`` with ``x = y = 0``: no label — the joint has no 3D position in that frame (NaN,
  e.g. the IK failed), lies behind the camera, or projects outside the image (COCO never
  labels keypoints outside the image).

Self-occlusion lowers a flag: a joint that would be ``v = 2`` but lies behind the actor's own
body from the camera (``occluded``, from :func:`wasou_ik.camera.self_occlusion.self_occluded`,
a depth test against a capsule proxy of the actor) is ``v = 1``, labelled but not visible.

``bbox = [x, y, w, h]`` is the box of the labelled keypoints enlarged by ``bbox_margin`` (10 %)
of its width and height on every side, clipped to the image; ``area = w · h`` (there is no
segmentation); ``num_keypoints`` counts ``v > 0``; ``iscrowd = 0``.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..atomic import atomic_file
from ..jsonable import jsonable
from .projection import Projection



def frame_file_name(video_frame: int) -> str:
    """The one image-naming rule for frames the project writes or expects: ``frame_<video frame:06d>.png``
    (read back by the last number in the name, :func:`wasou_ik.camera.export.image_files`)."""
    return f"frame_{int(video_frame):06d}.png"

@dataclass(frozen=True)
class KeypointLabels:
    """Per-frame 2D labels.

    Attributes
    ----------
    video_frames, mocap_frames:
        ``(F,)`` int frame numbers.
    joints:
        ``J`` names.
    xy:
        ``(F, J, 2)`` pixels, NaN where ``v == 0``.
    v:
        ``(F, J)`` int COCO visibility flags.
    """

    video_frames: np.ndarray
    mocap_frames: np.ndarray
    joints: tuple[str, ...]
    xy: np.ndarray
    v: np.ndarray


def keypoint_labels(projection: Projection, joints: Sequence[str], visible_joints: Sequence[str],
                    video_frames: np.ndarray, mocap_frames: np.ndarray, hidden_visibility: int = 1,
                    occluded: np.ndarray | None = None) -> KeypointLabels:
    """COCO flags from an ``(F, J)`` :class:`Projection` (see the module docstring);
    ``occluded`` ``(F, J)`` marks self-occluded joints (``v = 2`` becomes ``v = 1``)."""
    if hidden_visibility not in (1, 2):
        raise ValueError("hidden_visibility must be 1 or 2")
    shown = np.array([j in set(visible_joints) for j in joints])
    v = np.where(shown[None, :], 2, hidden_visibility).astype(np.int64)
    if occluded is not None:
        v = np.where(np.asarray(occluded, bool), np.minimum(v, 1), v)
    v = np.where(projection.visible, v, 0)
    xy = np.where(v[..., None] > 0, projection.xy, np.nan)
    return KeypointLabels(video_frames=np.asarray(video_frames, np.int64), mocap_frames=np.asarray(mocap_frames, np.int64),
                          joints=tuple(joints), xy=xy, v=v)


def _bbox(xy: np.ndarray, size: tuple[int, int], margin: float) -> list[float]:
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    pad = (hi - lo) * margin
    lo = np.maximum(lo - pad, 0.0)
    hi = np.minimum(hi + pad, np.array([size[0] - 1, size[1] - 1], float))
    return [float(lo[0]), float(lo[1]), float(hi[0] - lo[0]), float(hi[1] - lo[1])]


#: σ (mm) at which a keypoint's score is ``exp(−1/2)``: ``score = exp(−σ² / (2 SCORE_SIGMA_MM²))``.
SCORE_SIGMA_MM = 100.0


def keypoint_scores(sigma_mm: np.ndarray) -> np.ndarray:
    """Confidence in [0, 1] of keypoints with 3-D uncertainty ``σ`` (mm): 1 for a measured joint
    (σ = 0), ``exp(−σ² / (2 · 100²))`` otherwise (0.88 at 50 mm, 0.61 at 100 mm); 0 where σ is NaN."""
    s = np.asarray(sigma_mm, float)
    return np.where(np.isfinite(s), np.exp(-0.5 * (np.where(np.isfinite(s), s, 0.0) / SCORE_SIGMA_MM) ** 2), 0.0)


def coco_dataset(labels: KeypointLabels, edges: Sequence[tuple[int, int]], image_size: tuple[int, int],
                 file_names: Sequence[str] | None = None, bbox_margin: float = 0.1,
                 description: str = "wasou-ik labels", sigma_mm: np.ndarray | None = None) -> dict:
    """The COCO keypoints dict (``info``, ``images``, ``annotations``, ``categories``).

    ``edges`` are 0-based ``(parent, child)`` joint indices (:attr:`wasou_ik.rig.Rig.edges`);
    they are written 1-based. ``file_names`` defaults to ``frame_<video_frame:06d>.png``.
    ``sigma_mm`` ``(F, J)`` (the reconstruction's per-joint uncertainty, rows as ``labels``) adds
    ``keypoint_scores`` (:func:`keypoint_scores`) and ``keypoint_sigma_mm`` to every annotation.
    """
    w, h = int(image_size[0]), int(image_size[1])
    if file_names is None:
        file_names = [frame_file_name(f) for f in labels.video_frames]
    images, anns = [], []
    for i, (vf, mf, name) in enumerate(zip(labels.video_frames, labels.mocap_frames, file_names)):
        image_id = i + 1
        images.append({"id": image_id, "file_name": str(name), "width": w, "height": h,
                       "video_frame": int(vf), "mocap_frame": int(mf)})
        v = labels.v[i]
        if not np.any(v > 0):
            continue
        kp = []
        for (x, y), flag in zip(labels.xy[i], v):
            kp += [float(x), float(y), int(flag)] if flag > 0 else [0.0, 0.0, 0]
        bbox = _bbox(labels.xy[i][v > 0], (w, h), bbox_margin)
        ann = {"id": len(anns) + 1, "image_id": image_id, "category_id": 1, "iscrowd": 0,
               "keypoints": kp, "num_keypoints": int(np.sum(v > 0)), "bbox": bbox,
               "area": float(bbox[2] * bbox[3]), "segmentation": []}
        if sigma_mm is not None:
            sig = np.asarray(sigma_mm, float)[i]
            ann["keypoint_scores"] = [float(c) if f > 0 else 0.0 for c, f in zip(keypoint_scores(sig), v)]
            ann["keypoint_sigma_mm"] = jsonable(np.where(v > 0, sig, np.nan))
        anns.append(ann)
    category = {"id": 1, "name": "person", "supercategory": "person", "keypoints": list(labels.joints),
                "skeleton": [[int(a) + 1, int(b) + 1] for a, b in edges]}
    return {"info": {"description": description, "version": "1.0"}, "licenses": [],
            "images": images, "annotations": anns, "categories": [category]}


def save_coco(dataset: dict, path: str | Path) -> Path:
    """Write a COCO dict as JSON atomically."""
    p = Path(path)
    with atomic_file(p) as tmp:
        tmp.write_text(json.dumps(dataset), encoding="utf-8")
    return p


def save_labels_csv(labels: KeypointLabels, path: str | Path) -> Path:
    """One row per frame: ``video_frame, mocap_frame, <joint>_x, <joint>_y, <joint>_v, ...``;
    unlabelled coordinates are empty cells."""
    p = Path(path)
    with atomic_file(p) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            wr = csv.writer(fh)
            wr.writerow(["video_frame", "mocap_frame"] + [f"{j}_{c}" for j in labels.joints for c in ("x", "y", "v")])
            for i in range(len(labels.video_frames)):
                row: list = [int(labels.video_frames[i]), int(labels.mocap_frames[i])]
                for (x, y), flag in zip(labels.xy[i], labels.v[i]):
                    row += ([f"{x:.3f}", f"{y:.3f}"] if flag > 0 else ["", ""]) + [int(flag)]
                wr.writerow(row)
    return p
