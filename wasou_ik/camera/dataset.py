"""One camera's training labels, every file of them: the single home of the per-camera layout.

For a posed camera and the world positions of the rig's joints at every labelled video frame,
:func:`write_camera_dataset` writes into ``folder``::

    keypoints.json        COCO keypoints, the rig's joints (one image per existing frame image,
                          one annotation per image with a labelled joint)
    labels.csv            every labelled video frame: x, y, v per joint
    labels_3d.json/.npz   camera-frame 3D of every annotated image, with K, dist, R, t
                          (:mod:`wasou_ik.camera.labels_3d`)
    coco17/, h36m17/      the same three files for each standard joint set
                          (:mod:`wasou_ik.camera.joint_sets`)
    keypoint_meta.json    OKS sigmas, flip pairs, links, MMPose dataset_info, Detectron2 metadata
                          of every set (:mod:`wasou_ik.camera.keypoint_meta`)

Visibility (:func:`wasou_ik.camera.coco.keypoint_labels`): ``2`` kimono-visible and in view,
``1`` hidden under the kimono or behind the body (self-occlusion against the actor's capsule
proxy, :mod:`wasou_ik.camera.self_occlusion`), ``0`` not labelled. A joint of a standard set
takes the lowest flag of the rig joints it is made from, and ``0`` where its own projection
leaves the image or the set cannot give it (masked).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..rig import Rig
from .camera_file import Camera
from .coco import KeypointLabels, coco_dataset, frame_file_name, keypoint_labels, save_coco, save_labels_csv
from .joint_sets import STANDARD_SETS, JointSet, load_joint_set, rig_joint_set
from .keypoint_meta import save_keypoint_meta
from .labels_3d import labels_3d, save_labels_3d
from .projection import Projection, project_points
from .self_occlusion import CapsuleProxy, self_occluded

log = logging.getLogger(__name__)

#: The COCO keypoint file's name, for every command that writes one.
COCO_FILE = "keypoints.json"


@dataclass(frozen=True)
class CameraDataset:
    """What :func:`write_camera_dataset` computed and wrote.

    Attributes
    ----------
    labels:
        The rig joints' labels of every paired video frame (what ``labels.csv`` holds).
    projection:
        Their projection.
    coco:
        The rig joints' COCO dict (``keypoints.json``).
    images:
        ``(N,)`` indices into ``labels`` of the frames listed as COCO images.
    self_occluded:
        ``(F, J)`` joints found behind the body (``None`` without a proxy).
    """

    labels: KeypointLabels
    projection: Projection
    coco: dict
    images: np.ndarray
    self_occluded: np.ndarray | None


def _subset(labels: KeypointLabels, rows: np.ndarray) -> KeypointLabels:
    return KeypointLabels(labels.video_frames[rows], labels.mocap_frames[rows], labels.joints, labels.xy[rows],
                          labels.v[rows])


def _write_set(folder: Path, camera: Camera, labels: KeypointLabels, world: np.ndarray, mask: np.ndarray,
               edges: Sequence[tuple[int, int]], names: list[str], rows: np.ndarray, sigma: np.ndarray | None,
               description: str) -> dict:
    sub = _subset(labels, rows)
    coco = coco_dataset(sub, edges, camera.image_size, [names[i] for i in rows], description=description,
                        sigma_mm=None if sigma is None else np.asarray(sigma)[rows])
    coco["categories"][0]["keypoint_mask"] = [bool(m) for m in mask]
    folder.mkdir(parents=True, exist_ok=True)
    save_coco(coco, folder / COCO_FILE)
    save_labels_csv(labels, folder / "labels.csv")
    ann_img = np.array([a["image_id"] for a in coco["annotations"]], np.int64)
    k = rows[ann_img - 1] if ann_img.size else np.zeros(0, np.int64)  # image id i+1 is rows[i]
    lab = labels_3d(camera, labels.joints, mask, ann_img, labels.video_frames[k], labels.mocap_frames[k],
                    tuple(names[i] for i in k), labels.xy[k], labels.v[k], world[k],
                    None if sigma is None else sigma[k])
    save_labels_3d(lab, camera, folder / "labels_3d.json", folder / "labels_3d.npz")
    return coco


def set_labels(js: JointSet, rig: Rig, rig_labels: KeypointLabels, world_rig: np.ndarray,
               camera: Camera) -> tuple[KeypointLabels, np.ndarray]:
    """A standard set's labels from the rig's (flags: see the module docstring) and its world positions."""
    world = js.positions(rig.joints, world_rig)
    proj = project_points(world, camera)
    contrib = js.contributors(rig.joints)
    v = np.zeros(world.shape[:2], np.int64)
    for k, cols in enumerate(contrib):
        if cols:
            v[:, k] = np.min(rig_labels.v[:, cols], axis=1)
    v = np.where(proj.visible, v, 0)
    xy = np.where(v[..., None] > 0, proj.xy, np.nan)
    return KeypointLabels(rig_labels.video_frames, rig_labels.mocap_frames, js.names, xy, v), world


def camera_labels(camera: Camera, rig: Rig, world_mm: np.ndarray, video_frames: np.ndarray, mocap_frames: np.ndarray,
                  proxy: CapsuleProxy | None = None,
                  hidden_visibility: int = 1) -> tuple[KeypointLabels, Projection, np.ndarray | None]:
    """The rig joints' labels (with the self-occlusion test when ``proxy`` is given), their
    projection, and the ``(F, J)`` self-occluded mask (``None`` without a proxy)."""
    world = np.asarray(world_mm, float)
    proj = project_points(world, camera)
    occ = self_occluded(world, camera.centre_mm, proxy) if proxy is not None and len(world) else None
    labels = keypoint_labels(proj, rig.joints, rig.visible, video_frames, mocap_frames, hidden_visibility, occ)
    return labels, proj, occ


def write_camera_dataset(folder: str | Path, camera: Camera, rig: Rig, world_mm: np.ndarray,
                         video_frames: np.ndarray, mocap_frames: np.ndarray, *,
                         file_names: Sequence[str] | None = None, image_rows: np.ndarray | None = None,
                         proxy: CapsuleProxy | None = None, hidden_visibility: int = 1,
                         sigma_mm: np.ndarray | None = None, description: str = "wasou-ik labels") -> CameraDataset:
    """Project, flag and write every label file of one camera (layout in the module docstring).

    Parameters
    ----------
    world_mm:
        ``(F, J, 3)`` rig joint positions (world, mm) of the ``F`` paired video frames.
    video_frames, mocap_frames:
        ``(F,)`` the video frame and the reconstruction frame of every row.
    file_names:
        Image file name of every row (default ``frame_<video frame:06d>.png``).
    image_rows:
        Rows that have an image: the only ones listed as COCO images (default: all).
    proxy:
        The actor's capsule proxy for the self-occlusion test (``None``: no test).
    sigma_mm:
        ``(F, J)`` per-joint 3D uncertainty, when the reconstruction has it.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    world = np.asarray(world_mm, float)
    labels, proj, occ = camera_labels(camera, rig, world, video_frames, mocap_frames, proxy, hidden_visibility)
    names = list(file_names) if file_names is not None else [frame_file_name(v) for v in labels.video_frames]
    rows = np.arange(len(names), dtype=np.int64) if image_rows is None else np.asarray(image_rows, np.int64)
    own = rig_joint_set(rig)
    coco = _write_set(out, camera, labels, world, own.mask(rig.joints), rig.edges, names, rows, sigma_mm,
                      description)
    sets = [own]
    for name in STANDARD_SETS:
        js = load_joint_set(name).on_rig(rig)
        if not js.mask(rig.joints).any():
            log.warning("joint set %s not written: rig %s gives none of its joints (%s)", name, rig.name,
                        js.mapped or "no body role found")
            continue
        if js.mapped:
            log.warning("%s", js.mapped)
        lab, w = set_labels(js, rig, labels, world, camera)
        sig = None
        if sigma_mm is not None:  # a set joint's sigma: the largest of the rig joints it is made from
            sig = np.full(lab.v.shape, np.nan)
            for k, cols in enumerate(js.contributors(rig.joints)):
                if cols:
                    sig[:, k] = np.max(np.asarray(sigma_mm)[:, cols], axis=1)
        _write_set(out / name, camera, lab, w, js.mask(rig.joints), js.links_for(rig), names, rows, sig,
                   f"{description} ({js.title})")
        sets.append(js)
    save_keypoint_meta(sets, rig, out / "keypoint_meta.json")
    return CameraDataset(labels=labels, projection=proj, coco=coco, images=rows, self_occluded=occ)
