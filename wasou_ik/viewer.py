"""3D review of a run's output folder as a rerun recording (``wasou-ik view OUT_DIR``).

One timeline, ``kimono_frame`` (the reconstruction's frame numbers at its rate), carries:

* ``world/suit``: the matched suit pose (the suit take at each kimono frame's matched time,
  aligned: the copy baseline of §7.1), green;
* ``world/reconstruction``: every rig joint of the reconstruction, red, or coloured by the
  per-joint σ (blue 0 mm → red at the 95th percentile of the take's non-zero σ) when the reconstruction has
  ``sigma_mm``;
* ``world/targets``: the measured visible joints of the kimono take (the IK's targets), blue;
* ``world/truth``: the ground truth when the run has it (hidden joints kept by the pipeline),
  white;
* ``world/cameras/<name>``: each camera as a pinhole (``K``, size) posed by ``R, t`` (world →
  camera), its images (the frames the COCO file lists, where the files exist) and the 2D labels
  of those images (``image/keypoints``: green ``v = 2``, orange ``v = 1``);
* ``flags/ik`` and ``flags/match/<kind>``: 1 on the frames the IK or the matching flagged, and
  ``flags/log`` a text line for each flagged frame; ``metrics/hidden_sigma_mm`` when σ exists.

Bones are line strips between a joint and its parent (the rig's edges). World units are mm,
Z up (``world`` is logged as a right-handed Z-up view). The recording is written with
``RecordingStream.save`` and read back with :func:`recording_entities`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .io.npz_format import NpzMotion, read_motion_npz
from .rig import Rig, load_rig

TIMELINE = "kimono_frame"


@dataclass(frozen=True)
class ViewResult:
    """What :func:`write_recording` logged: the file and the entity paths."""

    path: Path
    entities: tuple[str, ...]
    frames: int


def _colour_scale(values: np.ndarray, top: float) -> np.ndarray:
    """``(..., 3)`` uint8 colours from blue (0) through to red (``top`` and above); grey for NaN."""
    t = np.clip(np.asarray(values, float) / max(top, 1e-9), 0.0, 1.0)
    rgb = np.stack([255 * t, 80 + 60 * (1 - np.abs(2 * t - 1)), 255 * (1 - t)], axis=-1)
    rgb = np.where(np.isfinite(values)[..., None], rgb, 128)
    return rgb.astype(np.uint8)


def _strips(pos: np.ndarray, edges: tuple[tuple[int, int], ...]) -> list[np.ndarray]:
    return [pos[[a, b]] for a, b in edges if np.all(np.isfinite(pos[[a, b]]))]


def _load_npz(path: Path) -> NpzMotion:
    if not path.is_file():
        raise InputError(path, "reconstruction", "not found: is this a `wasou-ik run` output folder?")
    return read_motion_npz(path)


def write_recording(out_dir: str | Path, rrd_path: str | Path | None = None, rig: Rig | None = None) -> ViewResult:
    """Log the run in ``out_dir`` (see the module docstring) into ``rrd_path`` (default
    ``out_dir/review.rrd``)."""
    import rerun as rr

    out = Path(out_dir)
    if not out.is_dir():
        raise InputError(out, "OUT_DIR", "folder not found")
    z = _load_npz(out / "reconstruction.npz")
    joints = z.joints
    rig = rig or load_rig()
    if tuple(rig.joints) != joints:
        raise InputError(out / "reconstruction.npz", "joints", f"are not rig {rig.name}'s joints")
    edges = rig.edges
    frames, pos = z.frames, z.positions
    status = np.asarray(z.require("status", "reconstruction file"), np.int64)
    visible = np.array([j in rig.visible for j in joints])
    name = out.name
    if (out / "summary.json").is_file():
        name = json.loads((out / "summary.json").read_text(encoding="utf-8")).get("name", name)

    rec = rr.RecordingStream("wasou-ik review", recording_id=str(name))
    path = Path(rrd_path) if rrd_path is not None else out / "review.rrd"
    rec.save(path)
    entities: set[str] = set()

    def log(entity: str, archetype, static: bool = False) -> None:
        rec.log(entity, archetype, static=static)
        entities.add(entity)

    log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    sigma = z.sigma_mm
    pos_sigma = sigma[np.isfinite(sigma) & (sigma > 0)] if sigma is not None else np.zeros(0)
    top = float(np.percentile(pos_sigma, 95)) if pos_sigma.size else 1.0  # measured joints (σ = 0) left out
    layers = [("suit", z.layers.get("suit_positions"), (40, 180, 40)), ("truth", z.layers.get("truth_positions"), (235, 235, 235))]
    match_flags = _match_flags(out, frames)
    cams = _cameras(out, rig)
    images_at: dict[int, list[tuple[str, Path | None, np.ndarray, np.ndarray]]] = {}
    for cam_name, camera, items in cams:
        log(f"world/cameras/{cam_name}", rr.Transform3D(translation=camera.tvec, mat3x3=camera.rotation,
                                                        relation=rr.TransformRelation.ChildFromParent), static=True)
        w, h = camera.image_size
        log(f"world/cameras/{cam_name}/image", rr.Pinhole(image_from_camera=camera.camera_matrix, width=w, height=h),
            static=True)
        for mocap, file, xy, v in items:
            images_at.setdefault(mocap, []).append((cam_name, file, xy, v))
    for i, f in enumerate(frames):
        rec.set_time(TIMELINE, sequence=int(f))
        colours = _colour_scale(sigma[i], top) if sigma is not None else np.array([[220, 40, 40]] * len(joints), np.uint8)
        log("world/reconstruction/joints", rr.Points3D(pos[i], colors=colours, radii=18.0))
        log("world/reconstruction/bones", rr.LineStrips3D(_strips(pos[i], edges), colors=[220, 40, 40], radii=6.0))
        for layer, arr, colour in layers:
            if arr is not None:
                log(f"world/{layer}/joints", rr.Points3D(arr[i], colors=[colour], radii=12.0))
                log(f"world/{layer}/bones", rr.LineStrips3D(_strips(arr[i], edges), colors=[colour], radii=4.0))
        meas = z.layers.get("measured_positions")
        if meas is not None:
            log("world/targets", rr.Points3D(meas[i][visible], colors=[[40, 90, 255]], radii=24.0,
                                             labels=[j for j, m in zip(joints, visible) if m]))
        log("flags/ik", rr.Scalars(float(status[i] != 0)))
        for kind, mask in match_flags.items():
            log(f"flags/match/{kind}", rr.Scalars(float(mask[i])))
        flagged = (["ik"] if status[i] != 0 else []) + [k for k, m in match_flags.items() if m[i]]
        if flagged:
            log("flags/log", rr.TextLog(f"frame {int(f)} flagged: {', '.join(flagged)}", level="WARN"))
        if sigma is not None:
            log("metrics/hidden_sigma_mm", rr.Scalars(float(np.nanmean(sigma[i][~visible]))))
        for cam_name, file, xy, v in images_at.get(int(f), []):
            if file is not None:
                log(f"world/cameras/{cam_name}/image", rr.EncodedImage(path=file))
            ok = v > 0
            log(f"world/cameras/{cam_name}/image/keypoints",
                rr.Points2D(xy[ok], colors=np.where((v[ok] == 2)[:, None], [[40, 200, 40]], [[255, 150, 0]]),
                            radii=4.0))
    rec.flush()
    rec.disconnect()
    return ViewResult(path=path, entities=tuple(sorted(entities)), frames=int(len(frames)))


def _match_flags(out: Path, frames: np.ndarray) -> dict[str, np.ndarray]:
    """Per-frame match flags of ``correspondence.npz`` (:func:`wasou_ik.report.match_flag_masks`)."""
    p = out / "correspondence.npz"
    if not p.is_file():
        return {}
    from matching.correspondence import Correspondence

    from .report import match_flag_masks

    return match_flag_masks(Correspondence.load(p), frames)


def _cameras(out: Path, rig: Rig) -> list[tuple[str, object, list[tuple[int, Path | None, np.ndarray, np.ndarray]]]]:
    """Every camera folder: its camera and, per COCO image, (mocap frame, file or None, xy, v)."""
    from .camera.camera_file import load_camera
    from .camera.dataset import COCO_FILE

    found = []
    root = out / "cameras"
    for cdir in sorted(root.iterdir()) if root.is_dir() else []:
        if not (cdir / "camera.json").is_file():
            continue
        camera = load_camera(cdir / "camera.json")
        if not camera.is_posed:
            continue
        items = []
        if (cdir / COCO_FILE).is_file():
            coco = json.loads((cdir / COCO_FILE).read_text(encoding="utf-8"))
            anns = {a["image_id"]: np.array(a["keypoints"], float).reshape(-1, 3) for a in coco["annotations"]}
            for im in coco["images"]:
                kp = anns.get(im["id"])
                if kp is None:
                    continue
                file = next((p for p in (cdir / "frames" / im["file_name"], cdir / im["file_name"]) if p.is_file()), None)
                items.append((int(im["mocap_frame"]), file, kp[:, :2], kp[:, 2].astype(int)))
        found.append((cdir.name, camera, items))
    return found


def recording_entities(rrd_path: str | Path) -> dict[str, int]:
    """Entity path → number of logged rows, read back from an ``.rrd`` file (rerun's reader)."""
    from rerun.chunk import RrdReader

    counts: dict[str, int] = {}
    for chunk in RrdReader(str(rrd_path)).stream():
        counts[str(chunk.entity_path)] = counts.get(str(chunk.entity_path), 0) + int(chunk.num_rows)
    return counts
