"""NPZ files: the one layout of every NPZ wasou-ik writes or reads (takes and reconstructions).

Keys (``numpy.savez_compressed``, no pickles); lengths are millimetres, always:

=====================  ===================================================================
``joints``             ``(J,)`` str, joint names (the rig's order)
``positions``          ``(F, J, 3)`` float64 mm, ``NaN`` where missing
``unit``               scalar str, ``"mm"`` (files without it are read as mm)
``fps``                scalar float, frames per second of ``frames``
``frames``             ``(F,)`` int64 frame numbers at ``fps``, increasing (files without it:
                       ``first_frame + arange(F)``, ``first_frame`` default 0)
``valid``              ``(F, J)`` bool, ``True`` where a sample is present (positions are
                       NaN where it is ``False``)
``filled``             ``(F, J)`` bool, ``True`` where a present sample was gap-filled, not
                       measured (:mod:`wasou_ik.gap_filling`); absent: nothing was filled
``sigma_mm``           ``(F, J)`` float, uncertainty of each sample in mm (NaN: unknown)
``up_axis``            scalar str (a take's up axis; absent: the reader's convention)
``rig``, ``source``    scalar str, rig name (``""``: source names) and where the data came from
``meta_json``          scalar str, JSON of ``Take.meta`` (:meth:`wasou_ik.take.TakeMeta.as_dict`)
layers                 ``suit_positions``, ``measured_positions``, ``truth_positions``
                       ``(F, J, 3)`` mm: review layers on the same frames and joints
anything else          kept as stored (a reconstruction adds ``status``, ``status_legend``,
                       ``visible_joints``, ``visible_error_mm``, ``q``, ``d_mm``, ``mode``:
                       :mod:`wasou_ik.ik.export`)
=====================  ===================================================================

:func:`write_motion_npz` is the one writer and :func:`read_motion_npz` the one reader; every
other NPZ function (:func:`write_npz`/:func:`read_npz` for takes, the reconstruction's
:func:`wasou_ik.ik.export.write_npz`/:func:`~wasou_ik.ik.export.read_npz`,
:func:`wasou_ik.io.load_motion`, ``wasou-ik view``) goes through them. A bad file raises
:class:`InputError` ``(file, field, problem)``. A take written by :func:`write_npz` loads back
identical (NaNs, frame numbers and filled samples included).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..jsonable import jsonable
from ..take import Take, TakeMeta
from .npz_limits import check_npz_limits
from .points import SourcePoints

#: The one length unit of the layout.
UNIT = "mm"
#: ``(F, J, 3)`` review layers stored beside ``positions``.
LAYERS = ("suit_positions", "measured_positions", "truth_positions")
_OWN = {"joints", "positions", "unit", "fps", "frames", "first_frame", "valid", "filled", "sigma_mm",
        "up_axis", "rig", "source", "meta_json", *LAYERS}


@dataclass(frozen=True)
class NpzMotion:
    """What :func:`read_motion_npz` read: named trajectories keyed by frame number.

    Attributes
    ----------
    joints:
        ``J`` names.
    positions:
        ``(F, J, 3)`` mm, NaN where missing (``valid`` False or any coordinate NaN).
    fps:
        Frame rate of ``frames``.
    frames:
        ``(F,)`` int64 frame numbers, increasing.
    source:
        The file read (or what the motion came from, for :meth:`from_take`).
    filled:
        ``(F, J)`` bool where a sample was gap-filled, or ``None`` (none was).
    sigma_mm:
        ``(F, J)`` uncertainty in mm, or ``None``.
    up_axis, rig, origin, meta:
        The take's up axis (``None``: not stored), rig name, recorded source and metadata.
    layers:
        ``(F, J, 3)`` review layers by key (:data:`LAYERS`).
    arrays:
        Every other stored array by key (a reconstruction's ``status``, ``q``, ...).
    """

    joints: tuple[str, ...]
    positions: np.ndarray
    fps: float
    frames: np.ndarray
    source: str = ""
    filled: np.ndarray | None = None
    sigma_mm: np.ndarray | None = None
    up_axis: str | None = None
    rig: str = ""
    origin: str = ""
    meta: TakeMeta = field(default_factory=TakeMeta)
    layers: Mapping[str, np.ndarray] = field(default_factory=dict)
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """Number of frames ``F``."""
        return int(self.positions.shape[0])

    def require(self, key: str, what: str = "file") -> np.ndarray:
        """The stored array ``key``, or :class:`InputError` ``(file, key, "missing ...")``."""
        if key not in self.arrays:
            raise InputError(self.source, key, f"missing from the {what} (has: {', '.join(sorted(self.arrays))})")
        return self.arrays[key]

    @classmethod
    def from_take(cls, take: Take) -> "NpzMotion":
        """A take's trajectories in this record (for readers of other formats)."""
        return cls(joints=tuple(take.joints), positions=np.asarray(take.positions, float), fps=float(take.fps),
                   frames=np.asarray(take.frames, np.int64), source=take.source, filled=take.filled,
                   up_axis=take.up_axis, rig=take.rig, meta=take.meta)


def write_motion_npz(path: str | Path, joints: Sequence[str], positions_mm: np.ndarray, fps: float,
                     frames: np.ndarray | None = None, *, first_frame: int = 0, filled: np.ndarray | None = None,
                     sigma_mm: np.ndarray | None = None, up_axis: str | None = None, rig: str = "",
                     source: str = "", meta: TakeMeta | None = None, **arrays: np.ndarray | None) -> Path:
    """Write the layout above to ``path`` atomically.

    ``frames`` default ``first_frame + arange(F)``; ``arrays`` are the review layers
    (:data:`LAYERS`, checked against the shape of ``positions``) and any other keys (stored as
    given; ``None`` values are left out).
    """
    joints = [str(j) for j in joints]
    pos = np.asarray(positions_mm, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[1:] != (len(joints), 3):
        raise ValueError(f"positions must be (frames, {len(joints)} joints, 3), got {pos.shape}")
    n = pos.shape[0]
    frames = np.arange(first_frame, first_frame + n, dtype=np.int64) if frames is None else \
        np.asarray(frames, np.int64).ravel()
    if frames.shape != (n,):
        raise ValueError(f"frames must have {n} frame numbers, got {frames.shape}")
    out: dict[str, np.ndarray] = {"joints": np.array(joints, dtype=str), "positions": pos, "unit": np.array(UNIT),
                                  "fps": np.float64(fps), "frames": frames, "valid": ~np.isnan(pos).any(axis=2)}
    for key, mask in (("filled", filled), ("sigma_mm", sigma_mm)):
        if mask is not None:
            arr = np.asarray(mask, bool if key == "filled" else np.float64)
            if arr.shape != pos.shape[:2]:
                raise ValueError(f"{key} must have shape {pos.shape[:2]}, got {arr.shape}")
            out[key] = arr
    if up_axis is not None:
        out["up_axis"] = np.array(up_axis)
    out.update(rig=np.array(rig), source=np.array(source))
    if meta is not None:
        out["meta_json"] = np.array(json.dumps(jsonable(meta.as_dict())))
    for key, value in arrays.items():
        if value is None:
            continue
        if key in _OWN and key not in LAYERS:
            raise ValueError(f"{key!r} is a key of the layout; pass it by its own argument")
        arr = np.asarray(value, np.float64) if key in LAYERS else np.asarray(value)
        if key in LAYERS and arr.shape != pos.shape:
            raise ValueError(f"{key} must have the shape of positions {pos.shape}, got {arr.shape}")
        out[key] = arr
    path = Path(path)
    with atomic_file(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **out)
    return path


def _scalar(data: np.lib.npyio.NpzFile, key: str, source: str) -> np.ndarray:
    arr = np.asarray(data[key])
    if arr.size != 1:
        raise InputError(source, key, f"must be a single value, got shape {arr.shape}")
    return arr.reshape(())


def _mask(data: np.lib.npyio.NpzFile, key: str, shape: tuple[int, ...], dtype: type, source: str) -> np.ndarray | None:
    if key not in data.files:
        return None
    arr = np.asarray(data[key])
    if arr.shape != shape:
        raise InputError(source, key, f"shape {arr.shape}, expected {shape}")
    try:
        return arr.astype(dtype)
    except (TypeError, ValueError):
        raise InputError(source, key, f"must be {dtype.__name__}, got {arr.dtype}") from None


def read_motion_npz(path: str | Path) -> NpzMotion:
    """Read the layout above; a bad file is :class:`InputError` ``(file, field, problem)``."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise InputError(source, "file", "not found" if not path.exists() else "is not a file")
    check_npz_limits(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            files = set(data.files)
            for key in ("joints", "positions", "fps"):
                if key not in files:
                    raise InputError(source, key, f"missing; an NPZ needs joints, positions, fps (has: "
                                                  f"{', '.join(sorted(files))})")
            joints = tuple(str(j) for j in np.asarray(data["joints"]).ravel())
            pos = np.array(data["positions"], dtype=np.float64)
            if pos.ndim != 3 or pos.shape[1:] != (len(joints), 3):
                raise InputError(source, "positions", f"shape {pos.shape} does not fit (frames, {len(joints)} joints, 3)")
            unit = str(_scalar(data, "unit", source)) if "unit" in files else UNIT
            if unit != UNIT:
                raise InputError(source, "unit", f"{unit!r}; NPZ positions are millimetres ({UNIT!r})")
            fps = float(_scalar(data, "fps", source))
            if not (np.isfinite(fps) and fps > 0):
                raise InputError(source, "fps", f"must be a positive frame rate, got {fps}")
            n = pos.shape[0]
            if "frames" in files:
                frames = np.asarray(data["frames"]).ravel()
                if frames.shape[0] != n:
                    raise InputError(source, "frames", f"{frames.shape[0]} frame numbers for {n} frames")
                if frames.size and not np.issubdtype(frames.dtype, np.integer):
                    raise InputError(source, "frames", f"must be integers, got {frames.dtype}")
                frames = frames.astype(np.int64)
                if np.any(np.diff(frames) <= 0):
                    raise InputError(source, "frames", "frame numbers must increase")
            else:
                first = int(_scalar(data, "first_frame", source)) if "first_frame" in files else 0
                frames = np.arange(first, first + n, dtype=np.int64)
            valid = _mask(data, "valid", pos.shape[:2], bool, source)
            if valid is not None:
                pos[~valid] = np.nan
            pos[np.isnan(pos).any(axis=2)] = np.nan
            filled = _mask(data, "filled", pos.shape[:2], bool, source)
            sigma = _mask(data, "sigma_mm", pos.shape[:2], np.float64, source)
            layers = {k: _mask(data, k, pos.shape, np.float64, source) for k in LAYERS if k in files}
            up = str(_scalar(data, "up_axis", source)) if "up_axis" in files else None
            rig = str(_scalar(data, "rig", source)) if "rig" in files else ""
            origin = str(_scalar(data, "source", source)) if "source" in files else ""
            meta = json.loads(str(_scalar(data, "meta_json", source))) if "meta_json" in files else {}
            arrays = {k: np.asarray(data[k]) for k in data.files if k not in _OWN}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        raise InputError(source, "npz", f"cannot be read as an NPZ archive ({exc})") from None
    if not isinstance(meta, dict):
        raise InputError(source, "meta_json", f"must be a JSON object, got {type(meta).__name__}")
    meta = TakeMeta.from_dict(meta, source)
    return NpzMotion(joints=joints, positions=pos, fps=fps, frames=frames, source=source,
                     filled=filled if filled is not None and filled.any() else None, sigma_mm=sigma,
                     up_axis=up, rig=rig, origin=origin, meta=meta, layers=layers, arrays=arrays)


# ---------------------------------------------------------------------------------------- takes
def write_npz(take: Take, path: str | Path) -> Path:
    """Write ``take`` to ``path`` (atomically) in the layout above."""
    return write_motion_npz(path, take.joints, take.positions, take.fps, take.frames, filled=take.filled,
                            up_axis=take.up_axis, rig=take.rig, source=take.source, meta=take.meta)


def read_npz(path: str | Path) -> SourcePoints:
    """Read an NPZ take (any file of the layout above) as source points; positions in mm.

    The frame numbers must be consecutive (a take's rows are ``first_frame + arange(F)``).
    """
    m = read_motion_npz(path)
    if m.n_frames > 1 and np.any(np.diff(m.frames) != 1):
        raise InputError(m.source, "frames", "not consecutive; a take needs one row per frame")
    meta = {**m.meta.as_dict(), "npz_source": m.origin}
    return SourcePoints(names=m.joints, positions=m.positions, source=m.source, fmt="npz", unit=UNIT, fps=m.fps,
                        up_axis=m.up_axis, first_frame=int(m.frames[0]) if m.n_frames else 0, rig=m.rig, meta=meta,
                        filled=m.filled)
