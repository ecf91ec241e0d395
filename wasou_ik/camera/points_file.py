"""Clicked image points: which joint, in which frame, at which pixel.

To pose a camera (§8.4, K_p performance images) the user clicks joints in video frames and
writes them as CSV with the header ``frame,joint,x,y``::

    frame,joint,x,y
    120,head,322.5,88.0
    120,right_wrist,410.0,260.5

or as JSON, a list of ``{"frame": 120, "joint": "head", "x": 322.5, "y": 88.0}`` objects (or an
object ``{"points": [...]}``). ``frame`` is the take's frame number (0-based, at the take's
rate, in the file's own numbering: :attr:`wasou_ik.take.Take.frames`); ``x, y`` are pixels in
OpenCV's convention (origin at the centre of the top-left pixel, y down).

:func:`load_points` checks the file; :func:`validate_points` checks it against a take: every
joint must be one of the take's, every frame one of its frames, and the joint must have been
measured there (not NaN). Errors name the file, the row and the problem.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError

COLUMNS = ("frame", "joint", "x", "y")


@dataclass(frozen=True)
class ClickedPoints:
    """``N`` clicked image points.

    Attributes
    ----------
    frames:
        ``(N,)`` int take frame numbers.
    joints:
        ``N`` joint names.
    xy:
        ``(N, 2)`` float pixels.
    source:
        File they were read from.
    """

    frames: np.ndarray
    joints: tuple[str, ...]
    xy: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return len(self.joints)

    def labels(self) -> list[str]:
        """``"frame:joint"`` per point, for reports."""
        return [f"{int(f)}:{j}" for f, j in zip(self.frames, self.joints)]


def _row(src: str, where: str, frame: object, joint: object, x: object, y: object) -> tuple[int, str, float, float]:
    try:
        fval = float(frame)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(src, f"{where} frame", f"must be an integer frame number, got {frame!r}") from None
    if not math.isfinite(fval) or fval != int(fval) or fval < 0:
        raise InputError(src, f"{where} frame", f"must be a non-negative integer frame number, got {frame!r}")
    if not isinstance(joint, str) or not joint.strip():
        raise InputError(src, f"{where} joint", f"must be a joint name, got {joint!r}")
    out = []
    for name, val in (("x", x), ("y", y)):
        try:
            v = float(val)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise InputError(src, f"{where} {name}", f"must be a number of pixels, got {val!r}") from None
        if not math.isfinite(v):
            raise InputError(src, f"{where} {name}", f"must be finite, got {val!r}")
        out.append(v)
    return int(fval), joint.strip(), out[0], out[1]


def load_points(path: str | Path) -> ClickedPoints:
    """Read a CSV (``.csv``) or JSON (``.json``) point file; an empty or malformed file is an :class:`InputError`."""
    p = Path(path)
    src = str(p)
    if not p.is_file():
        raise InputError(p, "points", "file not found")
    rows: list[tuple[int, str, float, float]] = []
    text = p.read_text(encoding="utf-8-sig")
    if p.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(src, "json", f"does not parse: {exc}") from None
        if isinstance(data, dict):
            if "points" not in data:
                raise InputError(src, "points", "missing (expected a list of {frame, joint, x, y})")
            data = data["points"]
        if not isinstance(data, list):
            raise InputError(src, "points", "must be a list of {frame, joint, x, y} objects")
        for i, item in enumerate(data):
            if not isinstance(item, dict):
                raise InputError(src, f"point {i}", "must be an object with frame, joint, x, y")
            for key in COLUMNS:
                if key not in item:
                    raise InputError(src, f"point {i} {key}", "missing")
            rows.append(_row(src, f"point {i}", item["frame"], item["joint"], item["x"], item["y"]))
    else:
        reader = csv.DictReader(text.splitlines())
        header = [h.strip() for h in (reader.fieldnames or [])]
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise InputError(src, "header", f"missing column(s) {', '.join(missing)}; need {','.join(COLUMNS)}")
        reader.fieldnames = header
        for lineno, rec in enumerate(reader, start=2):
            rows.append(_row(src, f"line {lineno}", rec["frame"], rec["joint"], rec["x"], rec["y"]))
    if not rows:
        raise InputError(src, "points", "no points in the file")
    seen: dict[tuple[int, str], int] = {}
    for i, (f, j, _, _) in enumerate(rows):
        if (f, j) in seen:
            raise InputError(src, "points", f"joint {j!r} in frame {f} is given twice (points {seen[(f, j)]} and {i})")
        seen[(f, j)] = i
    return ClickedPoints(frames=np.array([r[0] for r in rows], dtype=np.int64), joints=tuple(r[1] for r in rows),
                         xy=np.array([[r[2], r[3]] for r in rows], dtype=np.float64), source=src)


def validate_points(points: ClickedPoints, joints: tuple[str, ...] | list[str], frames: np.ndarray,
                    positions_mm: np.ndarray, take_source: str = "take") -> np.ndarray:
    """The ``(N, 3)`` world points (mm) of ``points`` in a take, after checking every point.

    ``joints``, ``frames`` (``(F,)`` frame numbers) and ``positions_mm`` (``(F, J, 3)``) describe the
    take. An unknown joint, a frame outside the take or a joint missing in that frame is an
    :class:`InputError` naming the point file.
    """
    src = points.source or "points"
    col = {j: i for i, j in enumerate(joints)}
    frames = np.asarray(frames, dtype=np.int64)
    row = {int(f): i for i, f in enumerate(frames)}
    unknown = sorted({j for j in points.joints if j not in col})
    if unknown:
        raise InputError(src, "joint", f"unknown joint(s) {', '.join(map(repr, unknown))}; {take_source} has: {', '.join(joints)}")
    bad_frames = sorted({int(f) for f in points.frames if int(f) not in row})
    if bad_frames:
        lo, hi = (int(frames[0]), int(frames[-1])) if frames.size else (0, -1)
        raise InputError(src, "frame", f"frame(s) {', '.join(map(str, bad_frames[:10]))} not in {take_source} (frames {lo}..{hi})")
    out = np.empty((len(points), 3))
    for i, (f, j) in enumerate(zip(points.frames, points.joints)):
        out[i] = positions_mm[row[int(f)], col[j]]
        if not np.all(np.isfinite(out[i])):
            raise InputError(src, f"point {i}", f"joint {j!r} is not measured in frame {int(f)} of {take_source}")
    return out


def save_points(points: ClickedPoints, path: str | Path) -> Path:
    """Write ``points`` as CSV (``frame,joint,x,y``) atomically."""
    p = Path(path)
    with atomic_file(p) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for f, j, (x, y) in zip(points.frames, points.joints, points.xy):
                w.writerow([int(f), j, repr(float(x)), repr(float(y))])
    return p
