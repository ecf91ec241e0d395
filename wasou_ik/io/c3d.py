"""C3D files (marker trajectories) read with ezc3d.

Points are the ``POINT`` group's labelled trajectories (``LABELS``, ``LABELS2``, ...). A sample
whose residual is negative is missing (``NaN``), and so is a sample at exactly ``(0, 0, 0)``
whatever its residual: several systems (Qualisys among them) store a gap that way, and no marker
sits exactly on the origin in all three coordinates (the counts per point are kept in
``take.meta.c3d_zero_samples``). Points that are not positions (those listed in
``POINT:ANGLES``, ``FORCES``, ``MOMENTS``, ``POWERS``, ``SCALARS``) are left out. The length
unit is ``POINT:UNITS``, the rate ``POINT:RATE`` (header rate as fallback), the up axis the
axis named by ``POINT:Y_SCREEN`` (Vicon writes ``+Z``; default ``z``). Row 0 is the header's
first frame (ezc3d's 0-based number, also kept in ``take.meta.c3d_first_frame``), so a file cut
from a longer trial keeps its frame numbers. Subject
measurements in ``PROCESSING`` (Plug-in-Gait: ``LKneeWidth``, ``InterAsisDistance``, ...)
become :attr:`SourcePoints.parameters`; the marker diameter (``PROCESSING:Marker Diameter`` or
``SEG:MARKER_DIAMETER``) also gives ``MarkerRadius``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from .c3d_layout import check_c3d_layout
from .points import SourcePoints, unique_name

_NON_POSITION_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def _value(group: dict, key: str):
    entry = group.get(key)
    if not isinstance(entry, dict):
        return None
    return entry.get("value")


def read_c3d(path: str | Path) -> SourcePoints:
    """Marker trajectories of a C3D file (see the module docstring)."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise InputError(source, "file", "not found" if not path.exists() else "is not a file")
    try:
        import ezc3d
    except ImportError:  # pragma: no cover
        raise InputError(source, "file", "reading C3D needs the ezc3d package (pip install ezc3d)") from None
    check_c3d_layout(path)  # the one check of what the header promises (io.c3d_layout)
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises RuntimeError / IOError with its own text
        raise InputError(source, "c3d", f"ezc3d cannot read it ({str(exc).strip() or type(exc).__name__})") from None
    params = c3d["parameters"]
    point = params.get("POINT", {})
    labels: list[str] = []
    for key in ["LABELS"] + [f"LABELS{k}" for k in range(2, 10)]:
        val = _value(point, key)
        if val:
            labels.extend(str(v).strip() for v in val)
    data = np.asarray(c3d["data"]["points"], dtype=np.float64)
    n_points = data.shape[1]
    labels = labels[:n_points] + [f"point{k}" for k in range(len(labels), n_points)]
    skip: set[str] = set()
    for group in _NON_POSITION_GROUPS:
        val = _value(point, group)
        if val:
            skip.update(str(v).strip() for v in val)
    xyz = data[:3].transpose(2, 1, 0).copy()  # (F, N, 3)
    resid = c3d["data"]["meta_points"]["residuals"]
    if resid is not None and np.size(resid):
        xyz[np.asarray(resid)[0].T < 0] = np.nan
    zero = np.all(xyz == 0.0, axis=2)  # (F, N): a gap stored at the origin
    xyz[zero] = np.nan
    keep, names, seen = [], [], set()
    for i, lab in enumerate(labels):
        if not lab or lab in skip:
            continue
        name = unique_name(lab, seen, "#")
        seen.add(name)
        keep.append(i)
        names.append(name)
    units = _value(point, "UNITS")
    unit = str(units[0]).strip() if units else None
    rate = _value(point, "RATE")
    fps = float(np.ravel(rate)[0]) if rate is not None and np.size(rate) else float(c3d["header"]["points"]["frame_rate"])
    if not (fps > 0):
        raise InputError(source, "POINT:RATE", f"frame rate must be positive, got {fps}")
    yscreen = _value(point, "Y_SCREEN")
    up = "z"
    if yscreen:
        ax = str(yscreen[0]).strip().lower().lstrip("+")
        if ax in ("x", "y", "z"):
            up = ax
    subject: dict[str, float] = {}
    for key, entry in params.get("PROCESSING", {}).items():
        if key == "__METADATA__" or not isinstance(entry, dict):
            continue
        val = entry.get("value")
        try:
            subject[key.replace(" ", "")] = float(np.ravel(val)[0])
        except (TypeError, ValueError, IndexError):
            continue
    if "MarkerDiameter" not in subject:
        dia = _value(params.get("SEG", {}), "MARKER_DIAMETER")
        if dia is not None and np.size(dia):
            subject["MarkerDiameter"] = float(np.ravel(dia)[0])
    if "MarkerDiameter" in subject:
        subject["MarkerRadius"] = subject["MarkerDiameter"] / 2.0
    first = int(c3d["header"]["points"]["first_frame"])
    zeros = zero[:, keep].sum(axis=0)
    meta = {"c3d_first_frame": first, "c3d_units": unit,
            "c3d_zero_samples": {n: int(z) for n, z in zip(names, zeros) if z}}
    return SourcePoints(names=tuple(names), positions=xyz[:, keep], source=source, fmt="c3d", unit=unit,
                        fps=fps, up_axis=up, first_frame=max(first, 0), parameters=subject, meta=meta)
