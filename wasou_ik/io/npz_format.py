"""NPZ takes: the joint-position layout every wasou-ik output uses.

Keys (``numpy.savez_compressed``, no pickles):

=============  ==============================================================
``joints``     ``(J,)`` str, joint names (the rig's order)
``positions``  ``(F, J, 3)`` float64 millimetres, ``NaN`` where missing
``fps``        scalar float, frames per second
``valid``      ``(F, J)`` bool, ``True`` where the sample was measured
``first_frame`` scalar int, source frame number of row 0 (extra)
``up_axis``    scalar str (extra)
``rig``        scalar str, rig name or ``""`` (extra)
``source``     scalar str, where the take came from (extra)
``meta_json``  scalar str, JSON of ``Take.meta`` (extra)
=============  ==============================================================

A file written by :func:`write_npz` loads back identical (NaNs included).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..take import Take
from .npz_limits import check_npz_limits
from .points import SourcePoints


def _jsonable(obj: object) -> object:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def write_npz(take: Take, path: str | Path) -> Path:
    """Write ``take`` to ``path`` (atomically) in the layout above."""
    path = Path(path)
    with atomic_file(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(
                fh,
                joints=np.array(take.joints, dtype=str),
                positions=np.asarray(take.positions, dtype=np.float64),
                fps=np.float64(take.fps),
                valid=take.valid,
                first_frame=np.int64(take.first_frame),
                up_axis=np.array(take.up_axis),
                rig=np.array(take.rig),
                source=np.array(take.source),
                meta_json=np.array(json.dumps(_jsonable(take.meta))),
            )
    return path


def read_npz(path: str | Path) -> SourcePoints:
    """Read an NPZ take; the positions are millimetres."""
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
                    raise InputError(source, key, f"missing; an NPZ take needs joints, positions, fps (has: {', '.join(sorted(files))})")
            joints = tuple(str(j) for j in data["joints"])
            pos = np.array(data["positions"], dtype=np.float64)
            fps = float(data["fps"])
            if pos.ndim != 3 or pos.shape[1:] != (len(joints), 3):
                raise InputError(source, "positions", f"shape {pos.shape} does not fit {len(joints)} joints")
            if "valid" in files:
                valid = np.asarray(data["valid"], dtype=bool)
                if valid.shape != pos.shape[:2]:
                    raise InputError(source, "valid", f"shape {valid.shape}, expected {pos.shape[:2]}")
                pos[~valid] = np.nan
            first = int(data["first_frame"]) if "first_frame" in files else (
                int(data["frames"][0]) if "frames" in files and data["frames"].size else 0)  # reconstruction.npz
            up = str(data["up_axis"]) if "up_axis" in files else None
            rig = str(data["rig"]) if "rig" in files else ""
            src = str(data["source"]) if "source" in files else ""
            meta = json.loads(str(data["meta_json"])) if "meta_json" in files else {}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        raise InputError(source, "npz", f"cannot be read as an NPZ archive ({exc})") from None
    meta = dict(meta)
    meta["npz_source"] = src
    return SourcePoints(names=joints, positions=pos, source=source, fmt="npz", unit="mm", fps=fps,
                        up_axis=up, first_frame=first, rig=rig, meta=meta)
