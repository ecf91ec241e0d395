"""From a reconstruction to training labels: pair frames, project, flag, write (paper §8.4, Fig. 8–9).

Steps, for a posed camera and a reconstruction on the rig's joints:

1. pair mocap frames with video frames (:class:`~wasou_ik.camera.timesync.TimeSync`; exact
   pairs when every video frame coincides with a mocap frame, i.e. ``r_v / r_m = 1 / n``;
   otherwise the nearest mocap frame for every video frame);
2. project the joints of every paired frame (:func:`~wasou_ik.camera.projection.project_points`);
3. set COCO visibility flags, with the self-occlusion test against a capsule proxy of the actor
   whose bones are the reconstruction's own (median) bone lengths;
4. write every label file of the camera (:func:`~wasou_ik.camera.dataset.write_camera_dataset`:
   ``keypoints.json``, ``labels.csv``, ``labels_3d.json/.npz``, ``coco17/``, ``h36m17/``,
   ``keypoint_meta.json``) and, when frames are given, one overlay PNG per frame in ``overlays/``.

With ``images``, the COCO file lists only the video frames that have an image file (one image
each, one annotation per image with a labelled joint); with a video or without frames every
labelled video frame is listed, named by the frame rule ``frame_<video frame:06d>.png``.

Video frames come from a folder of images, where the last integer in a file's name is its
video frame number (``frame_000123.png`` → 123), or from a video file read in order.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from ..errors import InputError, RigMismatchError
from ..rig import Rig
from .camera_file import Camera
from .coco import KeypointLabels, frame_file_name
from .dataset import write_camera_dataset
from ..io.npz_format import NpzMotion
from .overlay import BLUE, GREEN, RED, Layer, render_overlay, save_png
from .projection import project_points
from .self_occlusion import bone_lengths_from_positions, capsule_proxy
from .timesync import TimeSync

log = logging.getLogger(__name__)

_NUMBER = re.compile(r"(\d+)(?!.*\d)")
#: File name endings read as images (frame folders here, chessboard folders in ``wasou-ik calibrate``).
IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp", ".pgm", ".ppm"}


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_labels` wrote and found.

    Attributes
    ----------
    labels:
        The per-frame keypoint labels.
    coco:
        The COCO dict written to ``keypoints.json``.
    overlays:
        Names of the overlay PNGs written.
    frames_without_image:
        Video frames that had labels but no image to draw on.
    """

    labels: KeypointLabels
    coco: dict
    overlays: tuple[str, ...]
    frames_without_image: tuple[int, ...]


def rig_columns(joints: tuple[str, ...], rig: Rig, source: str) -> list[int]:
    """Column of every rig joint in ``joints`` (rig order); a missing one is a :class:`RigMismatchError`."""
    missing = [j for j in rig.joints if j not in joints]
    if missing:
        raise RigMismatchError(source, "joints", f"missing rig {rig.name} joint(s): {', '.join(missing)}")
    return [joints.index(j) for j in rig.joints]


def pair_frames(frames: np.ndarray, sync: TimeSync) -> list[tuple[int, int]]:
    """``(mocap_frame, video_frame)`` pairs (see step 1 of the module docstring)."""
    return sync.pairs(frames, nearest=sync.ratio.numerator != 1)


def image_files(folder: Path) -> dict[int, Path]:
    """Video frame number → image file in ``folder`` (last integer of the name)."""
    if not folder.is_dir():
        raise InputError(folder, "images", "folder not found")
    out: dict[int, Path] = {}
    for p in sorted(folder.iterdir()):
        if p.suffix.lower() not in IMAGE_SUFFIXES:
            continue
        m = _NUMBER.search(p.stem)
        if m is None:
            continue
        n = int(m.group(1))
        if n in out:
            raise InputError(folder, "images", f"{out[n].name} and {p.name} both claim video frame {n}")
        out[n] = p
    if not out:
        raise InputError(folder, "images", "no image file names with a frame number (like frame_000123.png)")
    return out


def video_frames(path: Path, wanted: set[int]) -> Iterator[tuple[int, np.ndarray]]:
    """``(frame, image)`` for the wanted frame numbers of a video, read in order."""
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InputError(path, "video", "not a video OpenCV can read")
    try:
        last = max(wanted) if wanted else -1
        n = -1
        while n < last:
            if not cap.grab():
                break
            n += 1
            if n in wanted:
                ok, img = cap.retrieve()
                if ok:
                    yield n, img
    finally:
        cap.release()


def export_labels(motion: NpzMotion, camera: Camera, rig: Rig, sync: TimeSync, out_dir: Path,
                  images: Path | None = None, video: Path | None = None,
                  suit: NpzMotion | None = None, measured: NpzMotion | None = None,
                  hidden_visibility: int = 1) -> ExportResult:
    """Write COCO JSON, CSV and overlays for ``motion`` into the existing folder ``out_dir``.

    ``suit`` / ``measured`` (or the reconstruction's own ``suit_positions`` /
    ``measured_positions``) give the green and blue overlay layers, matched by frame number.
    """
    cols = rig_columns(motion.joints, rig, motion.source)
    pairs = pair_frames(motion.frames, sync)
    if not pairs:
        raise InputError(motion.source, "frames", f"no frame of the reconstruction falls on a video frame "
                         f"(rates {float(sync.mocap_rate):g} -> {float(sync.video_rate):g} fps, offset {sync.offset})")
    row_of = {int(f): i for i, f in enumerate(motion.frames)}
    mocap = np.array([p[0] for p in pairs], np.int64)
    vid = np.array([p[1] for p in pairs], np.int64)
    rows = [row_of[int(m)] for m in mocap]
    world = motion.positions[np.ix_(rows, cols)]
    files: dict[int, Path] = image_files(images) if images is not None else {}
    for p in list(files.values())[:1]:  # the first image's size must be the camera's
        img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise InputError(p, "image", "not an image OpenCV can read")
        if (img.shape[1], img.shape[0]) != camera.image_size:
            raise InputError(p, "image_size", f"{img.shape[1]}x{img.shape[0]} but the camera is "
                             f"{camera.image_size[0]}x{camera.image_size[1]}")
    names = [files[int(v)].name if int(v) in files else frame_file_name(v) for v in vid]
    image_rows = np.array([i for i, v in enumerate(vid) if int(v) in files], np.int64) if images is not None else None
    proxy = capsule_proxy(rig, bone_lengths_from_positions(rig, rig.joints, motion.positions[:, cols]))
    ds = write_camera_dataset(out_dir, camera, rig, world, vid, mocap, file_names=names, image_rows=image_rows,
                              proxy=proxy, hidden_visibility=hidden_visibility,
                              description=f"wasou-ik labels from {motion.source}")
    labels, proj, coco = ds.labels, ds.projection, ds.coco

    overlays: list[str] = []
    missing: list[int] = []
    if images is not None or video is not None:
        extra_layers = []
        for other, key, color, label in ((suit, "suit_positions", GREEN, "suit"),
                                         (None, None, RED, "reconstruction"),
                                         (measured, "measured_positions", BLUE, "measured (visible)")):
            if key is None:
                extra_layers.append((proj, color, label, None))
                continue
            arr = _aligned(other, motion, key, rig)
            if arr is not None:
                only = np.array([j in rig.visible for j in rig.joints]) if key == "measured_positions" else None
                extra_layers.append((project_points(arr[rows], camera), color, label, only))
        (out_dir / "overlays").mkdir(exist_ok=True)
        index = {int(v): i for i, v in enumerate(vid)}
        if images is not None:
            source = ((v, cv2.imread(str(files[v]), cv2.IMREAD_COLOR)) for v in sorted(index) if v in files)
        else:
            source = video_frames(video, set(index))
        drawn: set[int] = set()
        for v, img in source:
            if img is None:
                continue
            i = index[v]
            layers = []
            for pr, color, label, only in extra_layers:
                vis = pr.visible[i] if only is None else pr.visible[i] & only
                layers.append(Layer(pr.xy[i], vis, color, label))
            name = Path(names[i]).stem + ".png"
            save_png(render_overlay(img, layers, rig.edges), out_dir / "overlays" / name)
            overlays.append(name)
            drawn.add(v)
        missing = [int(v) for v in vid if int(v) not in drawn]
        if missing:
            log.info("%d labelled video frames had no image to draw on (first: %d)", len(missing), missing[0])
    return ExportResult(labels=labels, coco=coco, overlays=tuple(overlays), frames_without_image=tuple(missing))


def _aligned(other: NpzMotion | None, motion: NpzMotion, key: str, rig: Rig) -> np.ndarray | None:
    """``(F, J_rig, 3)`` positions of another motion (or of ``motion.layers[key]``) on motion's frames."""
    if other is None:
        if key not in motion.layers:
            return None
        return motion.layers[key][:, rig_columns(motion.joints, rig, motion.source)]
    cols = np.array([other.joints.index(j) if j in other.joints else -1 for j in rig.joints], np.int64)
    row = {int(f): i for i, f in enumerate(other.frames)}
    rows = np.array([row.get(int(f), -1) for f in motion.frames], np.int64)
    out = np.full((len(motion.frames), len(rig.joints), 3), np.nan)
    hr, hc = rows >= 0, cols >= 0  # frames and joints the other motion has
    out[np.ix_(hr, hc)] = other.positions[np.ix_(rows[hr], cols[hc])]
    return out
