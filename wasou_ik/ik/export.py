"""Writing (and reading back) reconstructions: NPZ, CSV, C3D and BVH.

Every writer goes through :mod:`wasou_ik.atomic`, so a file appears whole or not at all.

* **NPZ**: the one layout of :mod:`wasou_ik.io.npz_format` (``joints``, ``positions`` (F, J, 3) mm,
  NaN = not reconstructed, ``unit``, ``fps``, ``frames`` (F,) int, ``valid``; ``filled`` (F, J) where a
  visible joint's target was gap-filled; ``sigma_mm`` (F, J) when the IK ran with the pose model;
  for review, the run adds ``suit_positions``, ``measured_positions`` and ``truth_positions``
  (F, J, 3)) plus the reconstruction's own keys ``status`` (F,) int, ``status_legend`` (JSON
  ``{code: name}``), ``visible_joints``, ``visible_error_mm`` (F, |J'|), ``q`` (F, nq), ``d_mm``,
  ``mode``, and ``filled_sigma_mm`` (F, |J'|; NaN where not filled) when targets were gap-filled.
* **CSV**: the take layout of :mod:`wasou_ik.io.csv_format` (``# fps:``, ``# unit: mm``,
  ``# up_axis: z`` comment lines) with a ``status`` column: one row per frame,
  ``frame, status, <joint>_x, <joint>_y, <joint>_z, …`` in mm, then (with the pose model) one
  ``<joint>_sigma_mm`` column per joint; missing values are empty cells.
* **C3D** (ezc3d): one point per joint, labels = joint names, ``POINT:RATE`` = fps,
  ``POINT:UNITS`` = ``mm``, first frame = the first reconstructed frame number; NaN points are
  stored as invalid (residual −1), which ezc3d reads back as NaN. C3D stores float32: reloaded
  positions agree to ~1e-4 mm. Read back by the one C3D reader, :func:`wasou_ik.io.c3d.read_c3d`
  (or ``load_take``).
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
from ..io.npz_format import read_motion_npz, write_motion_npz
from .result import STATUS_LEGEND, Reconstruction


def write_npz(rec: Reconstruction, path: str | Path, **layers: np.ndarray | None) -> Path:
    """Write ``rec`` in the one NPZ layout (:mod:`wasou_ik.io.npz_format`) with the keys of the
    module docstring; ``layers`` are ``(F, J, 3)`` review arrays on the same frames and joints
    (``suit_positions``, ``measured_positions``, ``truth_positions``: what
    :func:`wasou_ik.io.load_motion` and ``wasou-ik view`` read)."""
    filled = None
    if rec.filled is not None:  # (F, |J'|) over the visible joints -> the layout's (F, J) over joints
        filled = np.zeros(np.shape(rec.positions)[:2], bool)
        filled[:, [rec.joints.index(j) for j in rec.visible_joints]] = np.asarray(rec.filled, bool)
    return write_motion_npz(path, rec.joints, rec.positions, rec.fps, rec.frames, filled=filled,
                            sigma_mm=rec.sigma_mm, status=rec.status, status_legend=np.array(json.dumps(STATUS_LEGEND)),
                            visible_joints=np.array(rec.visible_joints, dtype=str),
                            visible_error_mm=rec.visible_error_mm, q=rec.q, d_mm=np.float64(rec.d_mm),
                            mode=np.array(rec.mode), filled_sigma_mm=rec.filled_sigma_mm, **layers)


def read_npz(path: str | Path) -> Reconstruction:
    """Reload what :func:`write_npz` wrote (read by :func:`wasou_ik.io.npz_format.read_motion_npz`)."""
    m = read_motion_npz(path)
    what = "reconstruction file"
    status = np.asarray(m.require("status", what)).ravel()
    visible = tuple(str(j) for j in np.asarray(m.require("visible_joints", what)).ravel())
    error = np.asarray(m.require("visible_error_mm", what), float)
    d_mm = np.asarray(m.require("d_mm", what), float)
    unknown = [j for j in visible if j not in m.joints]
    if unknown:
        raise InputError(m.source, "visible_joints", f"{', '.join(unknown)} not among the joints")
    if status.shape != (m.n_frames,):
        raise InputError(m.source, "status", f"shape {status.shape}, expected ({m.n_frames},)")
    if error.shape != (m.n_frames, len(visible)):
        raise InputError(m.source, "visible_error_mm", f"shape {error.shape}, expected {(m.n_frames, len(visible))}")
    if d_mm.size != 1:
        raise InputError(m.source, "d_mm", f"must be a single value, got shape {d_mm.shape}")
    q = np.asarray(m.arrays.get("q", np.zeros((0, 0))), float)
    filled = None
    if m.filled is not None:
        filled = m.filled[:, [m.joints.index(j) for j in visible]]
        filled = filled if filled.any() else None
    fsig = m.arrays.get("filled_sigma_mm")
    if fsig is not None and np.shape(fsig) != error.shape:
        raise InputError(m.source, "filled_sigma_mm", f"shape {np.shape(fsig)}, expected {error.shape}")
    return Reconstruction(joints=m.joints, positions=m.positions, frames=m.frames, fps=m.fps, q=q,
                          status=status.astype(np.int64), visible_joints=visible, visible_error_mm=error,
                          d_mm=float(d_mm.reshape(())), mode=str(m.arrays.get("mode", "frame")),
                          sigma_mm=m.sigma_mm, filled=filled,
                          filled_sigma_mm=None if fsig is None else np.asarray(fsig, float))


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
