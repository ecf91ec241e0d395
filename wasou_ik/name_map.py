"""Name maps: how a source's joint or marker names become the joints of a rig.

A name map is a TOML file. Each entry of ``[joints]`` defines one rig joint, either as the name
of a source point (a BVH joint, a C3D marker) or as a formula over source points (see
:mod:`wasou_ik.markers`)::

    name = "cmu"
    description = "CMU / cgspeed BVH naming"
    rig = "paper25"          # the rig the map targets
    unit = "cmu"             # length unit of sources with this naming (optional)
    up_axis = "y"            # up axis of sources with this naming (optional)
    [joints]
    hip = "Hips"
    head_top = "Head_End"
    [parameters]             # default subject parameters (mm) for formulas (optional)
    [helpers]                # named points that formulas reference as "@name" (optional)

Shipped maps (``wasou_ik/data/maps``): ``cmu`` (CMU / cgspeed BVH), ``iclone`` (Reallusion
iClone ``CC_Base_*`` BVH), ``mixamo`` (Adobe Mixamo), ``vrm`` (VRM / VRoid ``J_Bip_*``),
``second-life`` (Second Life / DAZ: ``hip``, ``abdomen``, ``lShldr``, ...), ``plug-in-gait``
(Vicon Plug-in-Gait full-body markers, C3D).

Recognition (:func:`recognise_map`): a map fits a file when every one of its joints is
computable from the file's names; among fitting maps the one whose definitions use the most of
the file's names wins. The choice and the reason are returned, so that callers can state it.
A namespace every name shares (``mixamorig:Hips``, ``Character1:Hips``) is stripped first
(:func:`strip_namespace`). When no shipped map fits a file with a skeleton, the caller may infer
one (:mod:`wasou_ik.auto_map`); :func:`name_map_toml` writes any map back as TOML.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from .data_files import TableKind, read_table, shipped
from .errors import InputError, RigMismatchError
from .markers import missing_names, referenced_names
from .units import mm_per_unit



@dataclass(frozen=True)
class NameMap:
    """Rig joint → source expression, with the source's unit and up axis when the naming fixes them."""

    name: str
    rig: str
    joints: dict[str, Any]
    unit: str | None = None
    up_axis: str | None = None
    parameters: dict[str, float] = field(default_factory=dict)
    description: str = ""
    source: str = ""
    helpers: dict[str, Any] = field(default_factory=dict)

    @property
    def definitions(self) -> dict[str, Any]:
        """Helper points and rig joints together: what ``"@name"`` references resolve to."""
        return {**self.helpers, **self.joints}

    def referenced(self) -> set[str]:
        """Every source name the map mentions (alternatives included)."""
        out: set[str] = set()
        for expr in self.definitions.values():
            out |= referenced_names(expr)
        return out

    def missing(self, names: Iterable[str]) -> dict[str, set[str]]:
        """Rig joint → the source names it lacks, for the joints not computable from ``names``."""
        have = set(names)
        out = {}
        for joint, expr in self.joints.items():
            miss = missing_names(expr, have, self.definitions)
            if miss:
                out[joint] = miss
        return out

    def check(self, names: Iterable[str], source: str) -> None:
        """Raise :class:`RigMismatchError` listing what is missing and what the file has."""
        names = list(names)
        miss = self.missing(names)
        if miss:
            lacking = sorted(set().union(*miss.values()))
            raise RigMismatchError(
                source, "joints",
                f"map {self.name!r} needs {', '.join(lacking)} (for {', '.join(miss)}), which the file lacks; "
                f"the file has: {', '.join(names)}")


@dataclass(frozen=True)
class MapChoice:
    """Which map was chosen for a file, and why."""

    map: NameMap | None  # None: the file already has the rig's joint names
    reason: str

    @property
    def name(self) -> str:
        """Name of the chosen map (``identity`` when the file already uses the rig's names)."""
        return self.map.name if self.map is not None else "identity"


def parse_name_map(data: dict, source: str) -> NameMap:
    """Validate a parsed TOML table and build a :class:`NameMap`."""
    if "joints" not in data or not isinstance(data["joints"], dict) or not data["joints"]:
        raise InputError(source, "joints", "a name map needs a non-empty [joints] table")
    unit = data.get("unit")
    if unit is not None:
        mm_per_unit(str(unit), source)  # raises UnitError on an unknown unit
    up = data.get("up_axis")
    if up is not None and str(up).lower() not in ("x", "y", "z"):
        raise InputError(source, "up_axis", f"must be x, y or z, got {up!r}")
    params = data.get("parameters", {})
    for k, v in params.items():
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            raise InputError(source, f"parameters.{k}", f"must be a number (mm), got {v!r}")
    helpers = data.get("helpers", {})
    for table, entries in (("joints", data["joints"]), ("helpers", helpers)):
        for joint, expr in entries.items():
            if not isinstance(expr, (str, dict)):
                raise InputError(source, f"{table}.{joint}", f"must be a name or a formula table, got {expr!r}")
    name = str(data.get("name") or Path(source).stem)
    return NameMap(name=name, rig=str(data.get("rig", "paper25")), joints=dict(data["joints"]),
                   unit=None if unit is None else str(unit), up_axis=None if up is None else str(up).lower(),
                   parameters={k: float(v) for k, v in params.items()},
                   description=str(data.get("description", "")), source=source, helpers=dict(helpers))


#: How name-map tables are found and named in errors (:mod:`wasou_ik.data_files`).
MAP_TABLES = TableKind(folder="maps", prefix="map", field="map", what="name map", unknown_source="name map",
                       unknown_field="map")


def shipped_maps() -> tuple[str, ...]:
    """Names of the name maps shipped with wasou-ik."""
    return shipped(MAP_TABLES)


def load_name_map(name_or_path: str | Path) -> NameMap:
    """A shipped map by name (``cmu``, ``iclone``, ``plug-in-gait``) or a map TOML file by path."""
    data, source = read_table(name_or_path, MAP_TABLES)
    return parse_name_map(data, source)


def recognise_map(names: Iterable[str], rig_joints: Iterable[str], rig_name: str, source: str) -> MapChoice:
    """The map that turns a file with point ``names`` into the rig's joints.

    ``identity`` when the file already carries every rig joint; otherwise the shipped map for
    ``rig_name`` that is fully computable from ``names`` and uses most of them. Raises
    :class:`RigMismatchError` naming the closest map and what it lacks when none fits.
    """
    names = list(names)
    have = set(names)
    rig_joints = list(rig_joints)
    if set(rig_joints) <= have:
        return MapChoice(None, f"the file already has all {len(rig_joints)} joints of rig {rig_name}")
    fits: list[tuple[int, NameMap]] = []
    near: list[tuple[int, NameMap, dict[str, set[str]]]] = []
    for name in shipped_maps():
        nmap = load_name_map(name)
        if nmap.rig != rig_name:
            continue
        miss = nmap.missing(have)
        used = len(nmap.referenced() & have)
        if not miss:
            fits.append((used, nmap))
        else:
            near.append((used, nmap, miss))
    if fits:
        fits.sort(key=lambda t: -t[0])
        used, nmap = fits[0]
        return MapChoice(nmap, f"recognised the {nmap.name} naming: all {len(nmap.joints)} joints computable, "
                               f"{used} of the file's {len(names)} names used")
    if near:
        near.sort(key=lambda t: -t[0])
        used, nmap, miss = near[0]
        lacking = sorted(set().union(*miss.values()))
        raise RigMismatchError(source, "joints",
                               f"no shipped name map fits; closest is {nmap.name!r}, which needs "
                               f"{', '.join(lacking)}; the file has: {', '.join(names)} (give name_map=FILE.toml)")
    raise RigMismatchError(source, "joints", f"no shipped name map targets rig {rig_name!r}; give name_map=FILE.toml")


def strip_namespace(names: Iterable[str]) -> tuple[str, tuple[str, ...]]:
    """``(namespace, names without it)`` when every name starts with the same ``"prefix:"``
    (Maya / MotionBuilder / Mixamo namespaces such as ``mixamorig:``); else ``("", names)``."""
    names = tuple(names)
    if not names or any(":" not in n for n in names):
        return "", names
    prefix = names[0].rsplit(":", 1)[0] + ":"
    if not all(n.startswith(prefix) and len(n) > len(prefix) for n in names):
        return "", names
    stripped = tuple(n[len(prefix):] for n in names)
    if len(set(stripped)) != len(stripped):
        return "", names
    return prefix, stripped


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def name_map_toml(nmap: NameMap, notes: dict[str, str] | None = None, header: str = "") -> str:
    """``nmap`` as a name-map TOML file (:func:`load_name_map` reads it back to the same map);
    ``notes`` become a comment after each joint, ``header`` comment lines at the top."""
    notes = notes or {}
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    lines += [f"name = {_toml_value(nmap.name)}", f"description = {_toml_value(nmap.description)}",
              f"rig = {_toml_value(nmap.rig)}"]
    if nmap.unit is not None:
        lines.append(f"unit = {_toml_value(nmap.unit)}")
    if nmap.up_axis is not None:
        lines.append(f"up_axis = {_toml_value(nmap.up_axis)}")
    lines += ["", "[joints]"]
    for joint, expr in nmap.joints.items():
        note = f"  # {notes[joint]}" if joint in notes else ""
        lines.append(f"{joint} = {_toml_value(expr)}{note}")
    for table in ("parameters", "helpers"):
        entries = getattr(nmap, table)
        if entries:
            lines += ["", f"[{table}]"] + [f"{k} = {_toml_value(v)}" for k, v in entries.items()]
    return "\n".join(lines) + "\n"
