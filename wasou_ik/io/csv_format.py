"""CSV takes: one row per frame.

Layout::

    # wasou-ik take
    # fps: 120
    # unit: mm
    # up_axis: z
    # rig: paper25
    # source: ../shared/data/cmu_131/131_01.bvh
    frame,hip_x,hip_y,hip_z,right_pelvis_x,...
    0,12.5,-3.25,901.0,...

Lines starting with ``#`` before the header are ``key: value`` comments (all optional when
reading: ``fps`` may come from the user instead, ``unit`` defaults to the user's or is asked
for). The ``frame`` column holds the source frame numbers (consecutive, 0-based); an optional
``status`` column after it (the IK's frame status in ``reconstruction.csv``) is kept in
``meta["csv_status"]``, and trailing ``<joint>_sigma_mm`` columns (its per-joint uncertainty)
in ``meta["csv_sigma_mm"]`` (joint → ``(F,)`` mm); joint columns come in ``<joint>_x, <joint>_y, <joint>_z`` triples. Missing samples are empty fields (``nan``
is accepted too). Numbers are written with 17 significant digits, so a file round-trips exactly.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..take import Take
from .points import SourcePoints

_AXES = ("x", "y", "z")


#: Suffix of the per-joint uncertainty columns of ``reconstruction.csv`` (mm).
SIGMA_SUFFIX = "_sigma_mm"

def write_csv(take: Take, path: str | Path) -> Path:
    """Write ``take`` to ``path`` (atomically) in the layout above (unit mm)."""
    path = Path(path)
    buf = io.StringIO()
    buf.write("# wasou-ik take\n")
    buf.write(f"# fps: {take.fps!r}\n# unit: mm\n# up_axis: {take.up_axis}\n")
    if take.rig:
        buf.write(f"# rig: {take.rig}\n")
    if take.source:
        buf.write(f"# source: {take.source}\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["frame"] + [f"{j}_{a}" for j in take.joints for a in _AXES])
    flat = take.positions.reshape(take.n_frames, -1)
    for frame, row in zip(take.frames, flat):
        writer.writerow([str(int(frame))] + ["" if np.isnan(v) else repr(float(v)) for v in row])
    with atomic_file(path) as tmp:
        tmp.write_text(buf.getvalue(), encoding="utf-8")
    return path


def read_csv(path: str | Path) -> SourcePoints:
    """Read a CSV take (see the module docstring); values are in the file's declared unit."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(source, "file", "not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(source, "file", f"cannot be read ({exc})") from None
    lines = text.splitlines()
    info: dict[str, str] = {}
    k = 0
    while k < len(lines) and (lines[k].startswith("#") or not lines[k].strip()):
        body = lines[k].lstrip("#").strip()
        if ":" in body:
            key, val = body.split(":", 1)
            info[key.strip().lower()] = val.strip()
        k += 1
    if k >= len(lines):
        raise InputError(source, "header", "no header row (expected frame,<joint>_x,<joint>_y,<joint>_z,...)")
    rows = list(csv.reader(lines[k:]))
    header = [h.strip() for h in rows[0]]
    if not header or header[0] != "frame":
        raise InputError(source, "header", f"first column must be 'frame', got {header[0] if header else ''!r}")
    has_status = len(header) > 1 and header[1] == "status"
    skip = 2 if has_status else 1
    n_sigma = 0
    while n_sigma < len(header) - skip and header[len(header) - 1 - n_sigma].endswith(SIGMA_SUFFIX):
        n_sigma += 1  # trailing <joint>_sigma_mm columns (reconstruction.csv): kept in meta
    cols = header[skip:len(header) - n_sigma]
    if len(cols) % 3:
        raise InputError(source, "header", f"{len(cols)} coordinate columns is not a multiple of 3")
    names = []
    for i in range(0, len(cols), 3):
        trio = cols[i:i + 3]
        base = trio[0][:-2]
        if [c[-2:] for c in trio] != ["_x", "_y", "_z"] or any(c[:-2] != base for c in trio):
            raise InputError(source, "header", f"columns {', '.join(trio)} are not <joint>_x, <joint>_y, <joint>_z")
        names.append(base)
    data = rows[1:]
    frames = np.empty(len(data), dtype=np.int64)
    values = np.full((len(data), len(cols)), np.nan)
    status: list[str] = []
    sigma: list[list[float]] = []
    for r, row in enumerate(data):
        line = k + 2 + r
        if len(row) != len(header):
            raise InputError(source, f"line {line}", f"{len(row)} fields, the header has {len(header)}")
        try:
            frames[r] = int(row[0])
            if has_status:
                status.append(row[1].strip())
            values[r] = [float(v) if v.strip() else np.nan for v in row[skip:len(row) - n_sigma]]
            if n_sigma:
                sigma.append([float(v) if v.strip() else np.nan for v in row[len(row) - n_sigma:]])
        except (ValueError, OverflowError) as exc:
            raise InputError(source, f"line {line}", f"not a number ({exc})") from None
    if len(frames) and np.any(np.diff(frames) != 1):
        bad = int(np.argmax(np.diff(frames) != 1))
        raise InputError(source, "frame", f"frame numbers must be consecutive; {frames[bad]} is followed by {frames[bad + 1]}")
    fps = None
    if "fps" in info:
        try:
            fps = float(info["fps"])
        except ValueError:
            raise InputError(source, "fps", f"{info['fps']!r} is not a number") from None
    up = info.get("up_axis")
    if up is not None and up.lower() not in _AXES:
        raise InputError(source, "up_axis", f"must be x, y or z, got {up!r}")
    return SourcePoints(names=tuple(names), positions=values.reshape(len(data), len(names), 3), source=source,
                        fmt="csv", unit=info.get("unit"), fps=fps, up_axis=None if up is None else up.lower(),
                        first_frame=int(frames[0]) if len(frames) else 0, rig=info.get("rig", ""),
                        meta={"csv_source": info.get("source", ""), **({"csv_status": status} if has_status else {}),
                              **({"csv_sigma_mm": dict(zip((h[:-len(SIGMA_SUFFIX)] for h in header[len(header) - n_sigma:]),
                                                           np.array(sigma, float).reshape(len(data), n_sigma).T))}
                                 if n_sigma else {})})
