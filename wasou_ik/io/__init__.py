"""Reading and writing takes: BVH, C3D, CSV and NPZ onto a rig.

:func:`load_take` turns a file into a :class:`~wasou_ik.take.Take` on a rig (the paper's 25
joints by default), in millimetres, with **Z up**:

1. read the file's named points (:mod:`.bvh` forward kinematics, :mod:`.c3d` markers,
   :mod:`.csv_format`, :mod:`.npz_format`);
2. choose the name map: the one given, else the shipped naming recognised from the file's names
   (:func:`wasou_ik.name_map.recognise_map`, a shared namespace such as ``mixamorig:`` stripped
   if need be), else none when the file already has the rig's joints, else (a BVH skeleton on
   the paper25 rig) a map **guessed** from the skeleton's chains (:mod:`wasou_ik.auto_map`:
   logged with every choice's reason, ``take.meta.map == "auto"``, ``take.meta.map_guessed``);
   ``name_map="none"`` keeps the source's own names;
3. length unit: the ``unit`` argument, else the file's (C3D ``POINT:UNITS``, CSV/NPZ header),
   else the map's (``cmu`` for CMU BVH, ``cm`` for iClone), else an error asking for one;
4. evaluate the map (names or marker formulas, :mod:`wasou_ik.markers`) in rig joint order;
5. rotate to Z up from the source's up axis (argument, file, map, BVH convention Y) and record
   ``take.meta.source_up_axis`` (the take's :class:`~wasou_ik.take.TakeMeta`);
6. reject implausible units (femur outside 250–650 mm) and record a leading T-pose in
   ``take.meta.tpose_frames``.

An NPZ or CSV written by :func:`save_take` and loaded without ``rig``/``name_map`` comes back as
it was stored (exactly, NaNs included).
"""

from __future__ import annotations

import logging
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import InputError, RigMismatchError, UnitError
from ..auto_map import PLACED, InferredMap, infer_map
from ..name_map import MapChoice, NameMap, load_name_map, name_map_toml, recognise_map, strip_namespace
from ..markers import joints_from_points
from ..rig import Rig, load_rig
from ..take import Take, TakeMeta, check_rate
from ..units import mm_per_unit
from .bvh import read_bvh_hierarchy, read_bvh_points
from .sandbox import read_c3d_sandboxed
from .csv_format import read_csv, write_csv
from .npz_format import NpzMotion, read_motion_npz, read_npz, write_npz
from .plausibility import check_bones, check_points, check_unit, tpose_frames
from .points import SourcePoints

__all__ = ["load_take", "load_motion", "NpzMotion", "save_take", "read_points", "read_bvh_hierarchy", "SourcePoints", "READERS"]

log = logging.getLogger(__name__)

#: File suffix → reader returning :class:`SourcePoints`.
#: C3D goes through ezc3d (C++) in a sandboxed child process (:mod:`.sandbox`).
READERS = {".bvh": read_bvh_points, ".c3d": read_c3d_sandboxed, ".csv": read_csv, ".npz": read_npz}
WRITERS = {".npz": write_npz, ".csv": write_csv}
#: Up axis by format convention when neither the file, the map nor the user says.
_DEFAULT_UP = {"bvh": "y", "c3d": "z", "csv": "z", "npz": "z"}


def read_points(path: str | Path) -> SourcePoints:
    """The named points of a file, dispatching on its suffix."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in READERS:
        raise InputError(path, "format", f"unknown file type {suffix or '(no suffix)'!r}; readable: "
                         f"{', '.join(sorted(READERS))}")
    if not path.exists():
        raise InputError(path, "file", "not found")
    if not path.is_file():
        raise InputError(path, "file", "is not a file")
    return READERS[suffix](path)


def _resolve_map(points: SourcePoints, rig: Rig,
                 name_map: str | Path | NameMap | None) -> tuple[MapChoice, SourcePoints, InferredMap | None]:
    """The map for ``points`` (given, recognised, recognised after stripping a namespace, or
    inferred from the skeleton: :mod:`wasou_ik.auto_map`), the points it applies to, and the
    inference when the map is a guess."""
    if isinstance(name_map, NameMap):
        return MapChoice(name_map, f"map {name_map.name} given"), points, None
    if name_map is not None:
        nmap = load_name_map(name_map)
        return MapChoice(nmap, f"map {nmap.name} given"), points, None
    try:
        return recognise_map(points.names, rig.joints, rig.name, points.source), points, None
    except RigMismatchError as exc:
        first = exc
    prefix, stripped = strip_namespace(points.names)
    if prefix:
        try:
            choice = recognise_map(stripped, rig.joints, rig.name, points.source)
            return (MapChoice(choice.map, f"{choice.reason} (namespace {prefix!r} stripped)"),
                    replace(points, names=stripped), None)
        except RigMismatchError:
            pass
    if points.skeleton is None or set(rig.joints) != set(PLACED):
        raise first
    inferred = infer_map(points.skeleton, rig.name)
    sides = "; ".join(f"{k.replace('_', ' ')} {inferred.reasons[k]}" for k in ("left_leg", "left_arm"))
    reason = (f"GUESSED: no shipped name map fits, so the map was inferred from the skeleton's chains (pelvis "
              f"{inferred.map.joints['hip']}, chest {inferred.map.joints['upper_spine']}; {sides}); review it "
              "(the inspect command's write-map option saves it) and give it back as the take's name map")
    log.warning("%s: %s\n%s", points.source, reason, inferred.describe())
    return MapChoice(inferred.map, reason), points, inferred


def _check_arguments(path: object, unit: object, fps: object, up_axis: object) -> None:
    """:class:`InputError` naming the argument of :func:`load_take` that has the wrong type or value."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError("path", "path", f"must be a file path, got {path!r}")
    if unit is not None and not isinstance(unit, str):
        raise InputError("unit", "unit", f"must be a unit name (mm, cm, m, in, cmu), got {unit!r}")
    if fps is not None:
        check_rate(fps, "fps", "fps")
    if up_axis is not None and (not isinstance(up_axis, str) or up_axis.lower() not in ("x", "y", "z")):
        raise InputError("up_axis", "up_axis", f"must be x, y or z, got {up_axis!r}")


def load_take(path: str | Path, rig: str | Path | Rig | None = None, name_map: str | Path | NameMap | None = None,
              unit: str | None = None, fps: float | None = None, up_axis: str | None = None) -> Take:
    """Read ``path`` into a take on ``rig`` (default ``paper25``), millimetres, Z up.

    Parameters
    ----------
    path:
        A ``.bvh``, ``.c3d``, ``.csv`` or ``.npz`` file.
    rig:
        Rig name or TOML path (or a :class:`Rig`); ``None``: ``paper25`` (for NPZ/CSV written by
        :func:`save_take`: the take as stored).
    name_map:
        Map name or TOML path (or a :class:`NameMap`); ``None``: recognised from the names;
        ``"none"``: keep the source's names (no rig).
    unit:
        Length unit of the file's numbers when the file does not state it (overrides the map).
    fps:
        Frame rate when the file does not state it (a differing file rate is overridden, logged).
    up_axis:
        The source's up axis, overriding the file, the map and the format convention.
    """
    _check_arguments(path, unit, fps, up_axis)
    points = read_points(path)
    source = points.source
    raw = isinstance(name_map, str) and name_map.lower() in ("none", "raw")
    stored = rig is None and name_map is None and points.fmt in ("npz", "csv")
    rig_obj = None if (raw or stored) else (rig if isinstance(rig, Rig) else load_rig(rig))
    choice, inferred = None, None
    if rig_obj is not None:
        choice, points, inferred = _resolve_map(points, rig_obj, name_map)
    nmap = choice.map if choice is not None else None

    if unit is not None:
        unit_name = unit
    elif points.unit is not None:
        unit_name = points.unit
    elif nmap is not None and nmap.unit is not None:
        unit_name = nmap.unit
    else:
        how = f"the {nmap.name} map sets none" if nmap is not None else "no name map sets one"
        raise UnitError(source, "unit", f"the file does not state its length unit and {how}; pass unit=U "
                        "(mm, cm, m, in, cmu)")
    scale = mm_per_unit(unit_name, source)
    check_points(points, scale)

    if fps is not None:
        if points.fps is not None and abs(points.fps - fps) > 1e-9:
            log.warning("%s: the file says %g fps; using %g fps as given", source, points.fps, fps)
        rate = float(fps)
    elif points.fps is not None:
        rate = float(points.fps)
    else:
        raise InputError(source, "fps", "the file does not state its frame rate; pass fps=F")

    src_up = (up_axis or points.up_axis or (nmap.up_axis if nmap is not None else None)
              or _DEFAULT_UP[points.fmt]).lower()

    filled = points.filled
    if rig_obj is None:
        joints, pos = points.names, points.positions * scale if scale != 1.0 else points.positions
        rig_name = points.rig if stored else ""
    elif nmap is None:  # the file already has the rig's joints
        cols = [points.names.index(j) for j in rig_obj.joints]
        joints, pos = rig_obj.joints, points.positions[:, cols] * scale
        filled = None if filled is None else filled[:, cols]
        rig_name = rig_obj.name
    else:
        undefined = [j for j in rig_obj.joints if j not in nmap.joints]
        if undefined:
            raise RigMismatchError(nmap.source, "joints", f"map {nmap.name!r} does not define rig joints "
                                   f"{', '.join(undefined)} of rig {rig_obj.name}")
        nmap.check(points.names, source)
        params = {**nmap.parameters, **points.parameters}
        values = joints_from_points(nmap.definitions, points.as_dict(scale), params, source=nmap.source)
        joints = rig_obj.joints
        pos = np.stack([values[j] for j in joints], axis=1) if points.n_frames else np.zeros((0, len(joints), 3))
        if filled is not None:  # a joint is filled where it needs a filled sample: NaN without them
            measured = np.where(filled[..., None], np.nan, points.positions)
            only = joints_from_points(nmap.definitions, replace(points, positions=measured).as_dict(scale), params,
                                      source=nmap.source)
            filled = ~np.isnan(pos[..., 0]) & np.isnan(np.stack([only[j] for j in joints], axis=1)[..., 0])
        rig_name = rig_obj.name

    meta = dict(points.meta)
    meta.update({"file": source, "format": points.fmt, "unit": unit_name, "source_up_axis": src_up,
                 "map": choice.name if choice is not None else ("stored" if stored else "none"),
                 "map_reason": choice.reason if choice is not None else
                 ("the take as stored in the file" if stored else "source names kept (no map)")})
    if nmap is not None:
        header = (f"Name map GUESSED for {source} by wasou_ik.auto_map: review every joint, then use this "
                  "file as the take's name map." if inferred is not None else f"Name map {nmap.name} as used for {source}.")
        meta["map_toml"] = name_map_toml(nmap, inferred.reasons if inferred is not None else None, header)
    if inferred is not None:
        meta["map_guessed"] = True
        meta["map_notes"] = dict(inferred.reasons)
        meta["map_inferred"] = inferred.describe().splitlines()
    if points.parameters:
        meta["parameters"] = dict(points.parameters)
    if rig_obj is not None and rig_obj.source and not rig_obj.source.startswith("rig:"):
        meta["rig_file"] = rig_obj.source
    recorded = meta.pop("npz_source", "") or meta.pop("csv_source", "")
    meta.pop("csv_source", None)
    if recorded:
        meta["recorded_source"] = recorded
    info = TakeMeta.from_dict(meta, source)
    try:
        take = Take(joints=tuple(joints), positions=pos, fps=rate, source=(recorded if stored and recorded else source),
                    first_frame=points.first_frame, up_axis=src_up, rig=rig_name, meta=info, filled=filled)
    except InputError as exc:  # name the file read, not a source recorded inside it
        raise InputError(source, exc.field, exc.problem) from None
    if src_up != "z" and not stored:
        take = take.with_up_axis("z")
    if rig_obj is not None:
        check_unit(take, unit_name, rig_obj)
        check_bones(take, rig_obj)
        take = replace(take, meta=replace(take.meta, tpose_frames=tuple(tpose_frames(take, rig_obj))))
    return take


def load_motion(path: str | Path, rig: str | Path | Rig | None = None) -> NpzMotion:
    """Joint positions keyed by frame number: an NPZ of the one layout (take or reconstruction,
    :func:`.npz_format.read_motion_npz`, review layers included), or any other take read by
    :func:`load_take` onto ``rig`` (default ``paper25``)."""
    p = Path(path)
    if p.suffix.lower() == ".npz" or not p.is_file():
        return read_motion_npz(p)
    return replace(NpzMotion.from_take(load_take(p, rig=rig)), source=str(p))


def save_take(take: Take, path: str | Path) -> Path:
    """Write ``take`` as ``.npz`` or ``.csv`` (chosen by suffix), atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in WRITERS:
        raise InputError(path, "format", f"cannot write {suffix or '(no suffix)'!r}; writable: {', '.join(sorted(WRITERS))}")
    return WRITERS[suffix](take, path)
