"""Joint positions from a take or a reconstruction file, as plain arrays.

The camera commands need, per frame number, the 3D position (mm) of named joints. Two NPZ
layouts are read directly:

* take NPZ: ``joints`` (J,) names, ``positions`` (F, J, 3) mm, ``fps``, ``valid`` (F, J) and
  optionally ``first_frame`` (frames are ``first_frame + arange(F)``, default 0);
* reconstruction NPZ (written by the IK stage): ``joints``, ``positions`` (F, J, 3) mm,
  ``frames`` (F,) int frame numbers, ``fps``, ``status``, ``visible_error_mm``; optionally
  ``suit_positions`` and ``measured_positions`` (F, J, 3) for the overlay layers.

Samples marked invalid (``valid`` False) are set to NaN. Any other file type (BVH, C3D, CSV)
is read with :func:`wasou_ik.io.load_take` onto the given rig (default ``paper25``).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class Motion:
    """Named joint trajectories keyed by frame number.

    Attributes
    ----------
    joints:
        ``J`` names.
    positions:
        ``(F, J, 3)`` mm, NaN where missing.
    frames:
        ``(F,)`` int frame numbers at ``fps``.
    fps:
        Frame rate.
    source:
        File read.
    extra:
        Other ``(F, J, 3)`` arrays by key (``suit_positions``, ``measured_positions``).
    """

    joints: tuple[str, ...]
    positions: np.ndarray
    frames: np.ndarray
    fps: float
    source: str = ""
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def _need(data: np.lib.npyio.NpzFile, key: str, src: str) -> np.ndarray:
    if key not in data.files:
        raise InputError(src, key, f"missing (the file has: {', '.join(data.files)})")
    return data[key]


def load_motion(path: str | Path, rig: str | Path | None = None) -> Motion:
    """Read a take or reconstruction (see the module docstring); bad files are :class:`InputError`.

    ``rig`` is passed to :func:`wasou_ik.io.load_take` for non-NPZ files.
    """
    p = Path(path)
    src = str(p)
    if not p.is_file():
        raise InputError(p, "file", "not found")
    if p.suffix.lower() != ".npz":
        from ..io import load_take

        take = load_take(p, rig=rig)
        return Motion(joints=tuple(take.joints), positions=np.asarray(take.positions, float),
                      frames=np.asarray(take.frames, np.int64), fps=float(take.fps), source=src)
    from ..io.npz_limits import check_npz_limits

    check_npz_limits(p)
    try:
        data = np.load(p, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(p, "npz", f"does not parse: {exc}") from None
    with data:
        joints = tuple(str(j) for j in _need(data, "joints", src).tolist())
        pos = np.array(_need(data, "positions", src), dtype=np.float64)
        if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[1] != len(joints):
            raise InputError(p, "positions", f"must be (frames, {len(joints)} joints, 3), got {pos.shape}")
        fps = float(np.asarray(_need(data, "fps", src)).reshape(()))
        if not (fps > 0 and np.isfinite(fps)):
            raise InputError(p, "fps", f"must be positive, got {fps}")
        if "frames" in data.files:
            frames = np.asarray(data["frames"]).astype(np.int64).ravel()
            if frames.shape[0] != pos.shape[0]:
                raise InputError(p, "frames", f"{frames.shape[0]} frame numbers for {pos.shape[0]} frames")
            if np.any(np.diff(frames) <= 0):
                raise InputError(p, "frames", "frame numbers must increase")
        else:
            first = int(np.asarray(data["first_frame"]).reshape(())) if "first_frame" in data.files else 0
            frames = np.arange(first, first + pos.shape[0], dtype=np.int64)
        if "valid" in data.files:
            valid = np.asarray(data["valid"], dtype=bool)
            if valid.shape != pos.shape[:2]:
                raise InputError(p, "valid", f"must be {pos.shape[:2]}, got {valid.shape}")
            pos[~valid] = np.nan
        pos[np.isnan(pos).any(axis=2)] = np.nan
        extra = {}
        for key in ("suit_positions", "measured_positions"):
            if key in data.files:
                arr = np.array(data[key], dtype=np.float64)
                if arr.shape != pos.shape:
                    raise InputError(p, key, f"must have the shape of positions {pos.shape}, got {arr.shape}")
                extra[key] = arr
    return Motion(joints=joints, positions=pos, frames=frames, fps=fps, source=src, extra=extra)


def save_motion_npz(path: str | Path, joints: Sequence[str], positions_mm: np.ndarray, fps: float, frames: np.ndarray | None = None,
                    **extra: np.ndarray) -> Path:
    """Write the take/reconstruction NPZ layout atomically (used by tests and the demo)."""
    from ..atomic import atomic_file

    p = Path(path)
    pos = np.asarray(positions_mm, float)
    arrays = {"joints": np.array(list(joints)), "positions": pos, "fps": np.float64(fps),
              "valid": ~np.isnan(pos[..., 0])}
    if frames is not None:
        arrays["frames"] = np.asarray(frames, np.int64)
    arrays.update(extra)
    with atomic_file(p) as tmp:
        np.savez(tmp, **arrays)
    return p
