"""Writing (and reading back) reconstructions: NPZ, CSV, C3D and BVH.

Every writer goes through :mod:`wasou_ik.atomic`, so a file appears whole or not at all.

* **NPZ** keys: ``joints`` (J,) str, ``positions`` (F, J, 3) mm (NaN = not reconstructed), ``frames``
  (F,) int, ``fps`` float, ``status`` (F,) int, ``status_legend`` (JSON ``{code: name}``),
  ``visible_joints``, ``visible_error_mm`` (F, |J'|), ``q`` (F, nq), ``d_mm``, ``mode``; ``sigma_mm``
  (F, J) when the IK ran with the pose model; for review, the run adds ``suit_positions``,
  ``measured_positions`` and ``truth_positions`` (F, J, 3).
* **CSV**: the take layout of :mod:`wasou_ik.io.csv_format` (``# fps:``, ``# unit: mm``,
  ``# up_axis: z`` comment lines) with a ``status`` column: one row per frame,
  ``frame, status, <joint>_x, <joint>_y, <joint>_z, …`` in mm, then (with the pose model) one
  ``<joint>_sigma_mm`` column per joint; missing values are empty cells.
* **C3D** (ezc3d): one point per joint, labels = joint names, ``POINT:RATE`` = fps,
  ``POINT:UNITS`` = ``mm``, first frame = the first reconstructed frame number; NaN points are
  stored as invalid (residual −1), which ezc3d reads back as NaN. C3D stores float32: reloaded
  positions agree to ~1e-4 mm.
* **BVH**: the joint angles on the actor's skeleton, via the actor's
  :func:`wasou_ik.actor.bvh_export.write_bvh`.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from .result import STATUS_LEGEND, Reconstruction


def write_npz(rec: Reconstruction, path: str | Path, **extra: np.ndarray) -> Path:
    """Write ``rec`` as NPZ (keys in the module docstring); ``extra`` ``(F, J, 3)`` arrays on the
    same frames and joints are stored beside (``suit_positions``, ``measured_positions``,
    ``truth_positions``: the review layers :mod:`wasou_ik.camera.motion_file` and ``wasou-ik
    view`` read)."""
    arrays = {k: np.asarray(v, float) for k, v in extra.items() if v is not None}
    for k, v in arrays.items():
        if v.shape != np.asarray(rec.positions).shape:
            raise ValueError(f"{k} must have the shape of positions {np.asarray(rec.positions).shape}, got {v.shape}")
    if rec.sigma_mm is not None:  # (F, J) per-joint uncertainty from the pose model
        arrays["sigma_mm"] = np.asarray(rec.sigma_mm, float)
    with atomic_file(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, joints=np.array(rec.joints), positions=rec.positions, frames=rec.frames,
                     fps=np.float64(rec.fps), status=rec.status, status_legend=json.dumps(STATUS_LEGEND),
                     visible_joints=np.array(rec.visible_joints), visible_error_mm=rec.visible_error_mm,
                     q=rec.q, d_mm=np.float64(rec.d_mm), mode=rec.mode, **arrays)
    return Path(path)


def read_npz(path: str | Path) -> Reconstruction:
    """Reload what :func:`write_npz` wrote."""
    path = Path(path)
    from ..io.npz_limits import check_npz_limits

    check_npz_limits(path)
    try:
        z = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(path, "npz", f"cannot read: {exc}") from None
    with z:
        for key in ("joints", "positions", "frames", "fps", "status", "visible_error_mm"):
            if key not in z:
                raise InputError(path, key, "missing from the reconstruction file")
        return Reconstruction(joints=tuple(str(j) for j in z["joints"]), positions=z["positions"],
                              frames=z["frames"], fps=float(z["fps"]), q=z["q"] if "q" in z else np.zeros((0, 0)),
                              status=z["status"], visible_joints=tuple(str(j) for j in z["visible_joints"]),
                              visible_error_mm=z["visible_error_mm"], d_mm=float(z["d_mm"]),
                              mode=str(z["mode"]) if "mode" in z else "frame",
                              sigma_mm=z["sigma_mm"] if "sigma_mm" in z else None)


def write_csv(rec: Reconstruction, path: str | Path) -> Path:
    """Write positions as CSV: ``# fps/unit/up_axis`` lines, then ``frame, status, <joint>_x, _y, _z …``
    (mm; empty = missing); ``load_take`` and ``inspect`` read it with no options."""
    from ..io.csv_format import SIGMA_SUFFIX

    header = ["frame", "status"] + [f"{j}_{a}" for j in rec.joints for a in "xyz"]
    if rec.sigma_mm is not None:
        header += [f"{j}{SIGMA_SUFFIX}" for j in rec.joints]
    with atomic_file(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            fh.write(f"# wasou-ik reconstruction\n# fps: {float(rec.fps)!r}\n# unit: mm\n# up_axis: z\n")
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(header)
            for i in range(rec.n_frames):
                vals = rec.positions[i].ravel()
                if rec.sigma_mm is not None:
                    vals = np.concatenate([vals, rec.sigma_mm[i]])
                w.writerow([int(rec.frames[i]), STATUS_LEGEND[int(rec.status[i])]]
                           + ["" if not np.isfinite(v) else repr(float(v)) for v in vals])
    return Path(path)


def read_csv(path: str | Path) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, list[str]]:
    """``(joints, frames, positions (F, J, 3) mm, status names)`` from :func:`write_csv`'s file
    (parsed by :func:`wasou_ik.io.csv_format.read_csv`, the one CSV reader)."""
    from ..io.csv_format import read_csv as read_take_csv

    pts = read_take_csv(path)
    if "csv_status" not in pts.meta:
        raise InputError(path, "header", "expected 'frame,status,<joint>_x,<joint>_y,<joint>_z,...'")
    frames = np.arange(pts.first_frame, pts.first_frame + pts.n_frames, dtype=np.int64)
    return pts.names, frames, pts.positions, list(pts.meta["csv_status"])


def write_c3d(rec: Reconstruction, path: str | Path) -> Path:
    """Write the joints as a C3D point file (ezc3d; labels, rate, mm)."""
    import ezc3d

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(rec.fps)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(rec.joints)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    pts = np.ones((4, len(rec.joints), rec.n_frames))
    pts[:3] = np.transpose(rec.positions, (2, 1, 0))
    c3d["data"]["points"] = pts
    if rec.n_frames:
        c3d["header"]["points"]["first_frame"] = int(rec.frames[0])
    with atomic_file(path) as tmp:
        c3d.write(str(tmp))
    return Path(path)


def read_c3d(path: str | Path) -> tuple[tuple[str, ...], float, np.ndarray, str]:
    """``(labels, rate, positions (F, J, 3), units)`` of a C3D point file (ezc3d)."""
    import ezc3d

    c = ezc3d.c3d(str(path))
    labels = tuple(str(s) for s in c["parameters"]["POINT"]["LABELS"]["value"])
    rate = float(c["parameters"]["POINT"]["RATE"]["value"][0])
    units = str(c["parameters"]["POINT"]["UNITS"]["value"][0])
    pts = np.transpose(np.array(c["data"]["points"][:3]), (2, 1, 0))
    return labels, rate, pts, units


def write_bvh(rec: Reconstruction, actor, path: str | Path, up_axis: str = "y", unit: str | None = None) -> Path:
    """The reconstruction's joint angles as BVH on ``actor``'s skeleton, lengths in ``unit``
    (default :data:`wasou_ik.actor.bvh_export.DEFAULT_BVH_UNIT`, metres; stated in the file).

    Frames that were not reconstructed (``no_targets``) hold the previous pose (BVH cannot store
    missing frames); the NPZ/CSV/C3D outputs keep them NaN.
    """
    from ..actor.bvh_export import write_bvh as _write
    from ..actor.suit_fit import SuitFit

    nj = len(rec.joints)
    fit = SuitFit(joints=rec.joints, q=rec.q, residual_mm=np.full((rec.n_frames, nj), np.nan),
                  status=np.array(["ok" if np.isfinite(r).all() else "no_joints" for r in rec.q], dtype=object),
                  iterations=np.zeros(rec.n_frames, dtype=np.int64), frames=rec.frames, fps=rec.fps,
                  source="ik reconstruction")
    from ..actor.bvh_export import DEFAULT_BVH_UNIT

    return _write(path, actor, fit, up_axis=up_axis, hold_missing=True, unit=unit or DEFAULT_BVH_UNIT)
