"""The take file: one TOML file that says everything ``wasou-ik run`` does for one take pair.

A take file names the suit take and the kimono take (STEP 1), the rig and name maps, the actor
URDF (or "measure it from the suit take"), crop ranges, the matching weights (STEP 2, eq. 1-14),
the IK settings (STEP 3: the bound d of §7.2, the posture weight, the mode), the cameras with
their video rates and image folders (STEP 4), and the output folder. A minimal file::

    output = "out/cmu_131"

    [suit]
    path = "../shared/data/cmu_131/131_01.bvh"

    [kimono]
    path = "../shared/data/cmu_131/131_02.bvh"
    hide = "occluded"

Every section is a dataclass below; every setting has the paper's value as its default where the
paper gives one, and a ``doc`` in its field metadata. ``docs/take_file.md`` is generated from
these dataclasses by :func:`render_docs` (a test checks the two agree, so the doc cannot drift).

The whole file is validated by :func:`load_config` *before any work*: an unknown key, a value of
the wrong type, a value out of range or a file that does not exist raises
:class:`~wasou_ik.errors.InputError` ``(take file, "section.key", reason)``. Relative paths are
relative to the folder of the take file.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
import re
import sys
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from matching.params import MIRROR_SETTINGS

from .data_files import read_toml_file
from .errors import InputError

if TYPE_CHECKING:
    from matching import MatchParams


def _f(default: Any = dataclasses.MISSING, doc: str = "", paper: str = "", factory: Any = None,
       choices: tuple[str, ...] = (), minimum: float | None = None, exclusive: bool = False,
       kind: str = "", maximum: float | None = None) -> Any:
    """A dataclass field carrying its documentation and validation rules in ``metadata``.

    ``kind`` is ``"file"``/``"dir"`` for paths that must exist (``""`` = not a path),
    ``"out"`` for the output folder, ``"urdf"`` for the actor URDF (a path or a keyword).
    ``maximum`` bounds a number from above (inclusive); every number must also be finite and
    at most :data:`NUMBER_LIMIT` in magnitude, and rates (``fps`` keys) 0 or within
    :data:`wasou_ik.take.RATE_RANGE_FPS`.
    """
    meta = {"doc": doc, "paper": paper, "choices": choices, "minimum": minimum,
            "exclusive": exclusive, "kind": kind, "maximum": maximum}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


# ---------------------------------------------------------------------------------------- sections
@dataclass(frozen=True)
class TakeSource:
    """``[suit]``: the take recorded in the motion-capture suit (all joints measured; STEP 1)."""

    path: str = _f("", "Take file (BVH, C3D, CSV or NPZ). Required unless `[synthetic]` is given.", kind="file")
    frames: list[int] | None = _f(None, "Crop `[start, stop)` in the file's own 0-based frame numbers at the file's "
                                  "rate; unset = the whole take.",
                                  paper="suit 230-620 of 829, kimono 260-700 of 881 (§8.2.1)")
    name_map: str = _f("", "Name map (shipped name or TOML path) from the file's joint/marker names to the rig; "
                       "empty = recognise a shipped naming from the file.")
    unit: str = _f("", "Length unit of the file (`mm`, `cm`, `m`, `in`, `cmu`); empty = from the file or its map.")
    up_axis: str = _f("", "Up axis of the file; empty = from the file (BVH: Y).", choices=("", "x", "y", "z"))
    fps: float = _f(0.0, "Frame rate of the file; 0 = from the file.", minimum=0.0)
    drop_tpose: bool = _f(True, "When no `frames` crop is given, drop leading frames the file's reader marked as a "
                          "prepended T-pose (`take.meta.tpose_frames`: both arms straight out to the side in "
                          "frame 0); an explicit crop is used as given.")


@dataclass(frozen=True)
class KimonoSource(TakeSource):
    """``[kimono]``: the second performance, in kimono (only the visible joints J' are measured)."""

    hide: str = _f("occluded", "`occluded`: hide (set missing) every joint of the rig that is not visible under the "
                   "kimono, keeping the hidden samples as ground truth for the report (use it when the second take "
                   "has every joint, as the shared pairs do); `none`: use the take as it is.",
                   choices=("occluded", "none"))


@dataclass(frozen=True)
class SyntheticSection:
    """``[synthetic]``: generate the take pair instead of reading files (the built-in demo data).

    A procedural performance of the default actor; the kimono take is the same act retimed by a
    known smooth warp, in another style (stride, knee bend, lean, arm carriage, ...), turned and
    shifted by a known rigid motion and with the occluded joints hidden (see
    :mod:`wasou_ik.synthetic`).
    """

    seed: int = _f(0, "Random seed: the same seed gives the same takes, bit for bit.", minimum=0, maximum=2**32 - 1)
    seconds: float = _f(4.0, "Length of the suit performance in seconds.", minimum=0.0, exclusive=True,
                        maximum=600.0)
    mocap_fps: float = _f(119.88, "Mocap rate of both generated takes.", paper="119.88 fps (§8.1)",
                          minimum=0.0, exclusive=True)
    warp: float = _f(0.15, "Peak relative speed change of the kimono performance (0.15 = ±15 %).",
                     minimum=0.0)
    offset_mm: list[float] = _f(None, "Rigid offset `[x, y, z]` of the kimono take in mm.",
                                factory=lambda: [420.0, -180.0, 0.0])
    turn_deg: float = _f(30.0, "Turn of the kimono performance about the vertical, degrees (kimono = R_z(turn) "
                               "pose + offset).", minimum=-360.0, maximum=360.0)
    style: float = _f(1.0, "Size of the kimono performance's style difference (stride, knee bend, lean, arm "
                           "carriage, ...) as a multiple of the usual range; 0 repeats the first take's style.",
                      minimum=0.0, maximum=3.0)
    noise_mm: float = _f(1.0, "Gaussian noise (standard deviation, mm) on the kimono's visible joints.",
                         minimum=0.0)


@dataclass(frozen=True)
class RigSection:
    """``[rig]``: the joint model both takes are mapped onto."""

    name: str = _f("paper25", "Shipped rig name or a rig TOML path.", paper="the 25 joints of Table 1")


@dataclass(frozen=True)
class ActorSection:
    """``[actor]``: the actor's skeleton for the IK (bone lengths fixed, §7.2)."""

    urdf: str = _f("measure", "`measure`: a URDF measured from the suit take (median bone lengths); `default`: the "
                   "shipped `skeleton_urdf/actor25.urdf`; otherwise a URDF path.", kind="urdf")


@dataclass(frozen=True)
class TimingSection:
    """``[timing]``: the common rate both takes are resampled to before the IK."""

    fps: float = _f(59.94, "Rate (fps) at which the IK runs and labels are made; 0 = the lower of the two takes' "
                    "rates. Takes are resampled with `Take.resample` (exact at 2:1). The matching runs at the "
                    "matcher's own rate (`MatchParams.rate`, 59.94 fps) and speaks these frames.",
                    paper="59.94 fps: joint data brought to the video rate (§8.1)", minimum=0.0)


#: Bounds checked when a take file is read, for the :class:`matching.MatchParams` fields that
#: have one (a test checks every key is a field); :meth:`MatchParams.validate` checks the rest.
MATCH_LIMITS: dict[str, dict[str, Any]] = {
    **{w: {"minimum": 0.0} for w in ("w_d", "w_f", "w_v", "w_chi", "w_c1", "w_c2", "w_o",
                                     "first_pass_w_c1", "first_pass_w_c2")},
    "k": {"minimum": 1, "maximum": 5000}, "first_pass_k": {"minimum": 1, "maximum": 5000},
    "iterations": {"minimum": 0, "maximum": 1000}, "bound_every": {"minimum": 0, "maximum": 1000},
    "smooth_frames": {"minimum": 1, "maximum": 1000}, "max_distance": {"minimum": 0.0, "exclusive": True},
    "tolerance": {"minimum": 0.0}, "realign_mm": {"minimum": 0.0}, "time_map": {"choices": ("none", "dp")},
    "mirror": {"choices": MIRROR_SETTINGS},
    "rate": {"minimum": 1.0, "maximum": 2000.0},
}


def _attribute_docs(cls: type) -> dict[str, str]:
    """``name -> text`` from the numpydoc ``Attributes`` section of ``cls``'s docstring (one entry
    may name several attributes: ``w_d, w_f:``); reST roles and double backticks become Markdown."""
    doc = inspect.cleandoc(cls.__doc__ or "")
    body = doc.split("Attributes\n----------\n", 1)[-1]
    out: dict[str, str] = {}
    names: list[str] = []
    for line in body.splitlines():
        if line and not line.startswith(" ") and line.rstrip().endswith(":"):
            names = [n.strip() for n in line.rstrip()[:-1].split(",")]
            out.update({n: "" for n in names})
        elif line.startswith(" ") and names:
            for n in names:
                out[n] = (out[n] + " " + line.strip()).strip()
    return {k: re.sub(r":\w+:`~?([^`]+)`", r"`\1`", v).replace("``", "`").replace("|", "\\|") for k, v in out.items()}


def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer():
        return f"{value:g}"
    return f"{value:.10g}" if isinstance(value, float) else str(value)


def _matching_params(self: Any) -> "MatchParams":
    """The :class:`matching.MatchParams` of this section: the preset with the keys that are set.
    Raises :class:`matching.MatchingInputError` for a value the matcher refuses."""
    from matching import MatchParams

    changes = {f.name: getattr(self, f.name) for f in dataclasses.fields(MatchParams)}
    return MatchParams.preset(self.preset).with_(**changes)


def _matching_section() -> type:
    """``[matching]``, generated from :class:`matching.MatchParams`: one optional key per field, of
    the field's type (unset = the preset's value), plus ``preset``, ``solver`` and ``anchors``."""
    from matching import MatchParams

    hints = typing.get_type_hints(MatchParams)
    docs = _attribute_docs(MatchParams)
    default, paper = MatchParams.default(), MatchParams.paper()
    fields: list[tuple[str, Any, Any]] = [
        ("preset", str, _f("default", "`default`: the paper's weights with a first-pass time map in eq. 1 and eq. 11 "
                           "and global alignment (passes a ±20 % time-warp test); `paper`: raw frame numbers, no "
                           "alignment: §8.2.1 exactly (pulls towards equal speed; fails when the takes differ in "
                           "speed, §9).", choices=("default", "paper"))),
        ("solver", str, _f("trws", "`trws`: TRW-S then ICM (§8.2.1); `dp`: exact dynamic programming for one shared "
                           "time warp.", paper="TRW-S ≤ 10 iterations, then ICM (§8.2.1)", choices=("trws", "dp"))),
    ]
    for f in dataclasses.fields(MatchParams):
        d, p = getattr(default, f.name), getattr(paper, f.name)
        unset = (f"Unset: the preset's (`default` {_value_text(d)}, `paper` {_value_text(p)})." if d != p
                 else f"Unset: {_value_text(d)} (both presets).")
        doc = f"{docs.get(f.name, '')} {unset}".strip()
        fields.append((f.name, hints[f.name] | None, _f(None, doc, paper=_value_text(p), **MATCH_LIMITS.get(f.name, {}))))
    fields.append(("anchors", list[dict], _f(None, "Pinned correspondences, each `{joint = \"head\", suit_frame = N, "
                                               "kimono_frame = M}` in the files' frame numbers at the common rate.",
                                               paper="a few manually given pairs (§8.2.1)", factory=list)))
    doc = ("``[matching]``: the MRF correspondence of STEP 2 (§5-6, §8.2): a preset of :class:`matching.MatchParams` "
           "and overrides of its fields (every field is a key; unset = the preset's value; both presets keep the "
           "paper's weights, §8.2.1; column *paper*: the `paper` preset's value).")
    return dataclasses.make_dataclass("MatchingSection", fields, frozen=True,
                                      namespace={"__doc__": doc, "__module__": __name__, "params": _matching_params})


MatchingSection = _matching_section()


@dataclass(frozen=True)
class IKSection:
    """``[ik]``: the constrained inverse kinematics of STEP 3 (§7.2, §8.3)."""

    d_mm: float = _f(5.0, "Bound d: every visible joint within d of its kimono measurement (hard constraint).",
                     paper="5 (§8.3)", minimum=0.0, exclusive=True)
    posture_weight: float = _f(1.0, "Scale of the posture term (keeps the joint angles and hidden joints near the "
                               "matched suit pose) relative to the visible-joint objective; 1 = the IK's tuned weights. "
                               "The paper has no explicit term (COBYLA stops near its start).",
                               minimum=0.0, exclusive=True)
    mode: str = _f("frame", "`frame`: one NLP per kimono frame (the paper); `trajectory`: windows of frames with a "
                   "smoothness term.", paper="per frame, COBYLA (§8.3)", choices=("frame", "trajectory"))


@dataclass(frozen=True)
class GapsSection:
    """``[gaps]``: gap filling of the kimono take's visible joints before the IK
    (:mod:`wasou_ik.gap_filling`; not in the paper). Lengths are frames at the rate the IK runs at."""

    spline_max_frames: int = _f(60, "Interior gaps up to this many frames are filled by whichever "
                                "fill has the smallest cross-validated error on gaps of that length of that joint: "
                                "an interpolant through the measured samples on both sides (cubic spline, Akima, "
                                "PCHIP, line) or the window fill (the joint's motion in the moments of the suit take "
                                "and the take itself whose other visible joints moved most alike) and, once matched, "
                                "the matched suit motion; a gap at either end of the take, with measured samples on "
                                "one side only, by the window fill or, once matched, the matched suit motion "
                                "(cross-validated as such a gap); 0 = none. Every "
                                "filled sample gets a σ cross-validated on the take's measured stretches and is a soft "
                                "target in the IK, not a measurement.", minimum=0)
    pattern_max_frames: int = _f(0, "Longer gaps (and gaps at either end of the take) up to this many frames are "
                                 "filled from the matched suit motion of the joint, blended to the gap's edges "
                                 "(after matching); 0 = none (the default: on 21-60-frame gaps its mean error was "
                                 "25 mm on the walk but 141 mm on the slow walk and 340 mm on the dribble, "
                                 "scripts/bench_gaps.py). Longer gaps stay missing.", minimum=0)


@dataclass(frozen=True)
class CameraSection:
    """``[[camera]]`` (repeatable): one camera that films the kimono take (STEP 4, §8.4)."""

    name: str = _f("", "Camera name, used for output file names; empty = `cam<index>`.")
    file: str = _f("", "Camera JSON written by `wasou-ik calibrate` / `pnp` (intrinsics, distortion, extrinsics).",
                   kind="file")
    synthetic: bool = _f(False, "Instead of `file`, a synthetic camera looking at the performance "
                         "(for takes without video).")
    distance_mm: float = _f(4500.0, "Synthetic camera: distance from the centre of the performance.",
                            minimum=0.0, exclusive=True)
    azimuth_deg: float = _f(30.0, "Synthetic camera: direction about the vertical axis, from +X.")
    height_mm: float = _f(1300.0, "Synthetic camera: height of the camera above the floor.")
    fov_deg: float = _f(50.0, "Synthetic camera: horizontal field of view.", minimum=0.0, exclusive=True)
    image_size: list[int] = _f(None, "Synthetic camera: `[width, height]` in pixels.", factory=lambda: [1280, 720])
    video_fps: float = _f(59.94, "Rate of the camera's video.", paper="59.94 fps (§8.1)", minimum=0.0, exclusive=True)
    offset_frames: int = _f(0, "Time sync: the video frame shown at kimono mocap time 0 is this frame number "
                            "(video frame v ↔ time (v − offset) / video_fps).")
    images: str = _f("", "Folder of the video's frames as images (`<frame number>.png`/`.jpg`) for overlays; "
                     "empty = overlays on a blank canvas.", kind="dir")


@dataclass(frozen=True)
class OutputsSection:
    """``[outputs]``: which files to write (all on by default)."""

    npz: bool = _f(True, "`reconstruction.npz` (keys joints, positions (F, J, 3) mm, frames, fps, status, visible_error_mm).")
    csv: bool = _f(True, "`reconstruction.csv`: one row per frame, `<joint>_x/_y/_z` in mm.")
    bvh: bool = _f(True, "`reconstruction.bvh`: the joint angles on the actor's skeleton.")
    c3d: bool = _f(True, "`reconstruction.c3d`: the joints as C3D points (mm).")
    coco: bool = _f(True, "`<camera>/keypoints.json`: COCO keypoint labels per camera, with the 3D labels, the "
                    "standard joint sets and the keypoint metadata.")
    overlays: int = _f(4, "Overlay images (Fig. 9 style) per camera, evenly spread over the take.", minimum=0,
                   maximum=1000)


@dataclass(frozen=True)
class TakeConfig:
    """The settings outside any section.

    ``source`` (the take file) and ``base`` (its folder) are filled in by :func:`load_config`.
    """

    name: str = _f("", "Name of the take pair in reports and batch tables; empty = the take file's stem.")
    output: str = _f("", "Output folder; empty = `<take file stem>_out` next to the take file.", kind="out")
    suit: TakeSource = _f(None, "The suit take.", factory=TakeSource)
    kimono: KimonoSource = _f(None, "The kimono take.", factory=KimonoSource)
    synthetic: SyntheticSection | None = _f(None, "Generated takes instead of files.")
    rig: RigSection = _f(None, "Rig.", factory=RigSection)
    actor: ActorSection = _f(None, "Actor.", factory=ActorSection)
    timing: TimingSection = _f(None, "Timing.", factory=TimingSection)
    matching: MatchingSection = _f(None, "Matching.", factory=MatchingSection)
    ik: IKSection = _f(None, "IK.", factory=IKSection)
    gaps: GapsSection = _f(None, "Gap filling.", factory=GapsSection)
    camera: list[CameraSection] = _f(None, "Cameras.", factory=list)
    outputs: OutputsSection = _f(None, "Outputs.", factory=OutputsSection)
    source: str = field(default="<memory>", metadata={"internal": True})
    base: str = field(default=".", metadata={"internal": True})

    # ------------------------------------------------------------------ resolved paths
    def resolve(self, path: str) -> Path:
        """``path`` relative to the take file's folder (absolute paths unchanged)."""
        p = Path(path).expanduser()
        return Path(os.path.normpath(p if p.is_absolute() else Path(self.base) / p))

    @property
    def output_dir(self) -> Path:
        """The output folder (see ``output``)."""
        if self.output:
            return self.resolve(self.output).resolve()
        stem = Path(self.source).stem if self.source != "<memory>" else "take"
        return (Path(self.base) / f"{stem}_out").resolve()

    @property
    def title(self) -> str:
        """``name``, or the take file's stem."""
        if self.name:
            return self.name
        return Path(self.source).stem if self.source != "<memory>" else "take"

    def camera_name(self, index: int) -> str:
        """Name of camera ``index`` (``cam<index>`` when unnamed)."""
        return self.camera[index].name or f"cam{index}"

    def input_paths(self) -> list[Path]:
        """Every file and folder the run reads: the take file, the takes, a rig or map TOML, a URDF, cameras.

        The output folder may contain none of them (:func:`wasou_ik.atomic.check_output`).
        """
        names: list[str] = []
        if self.synthetic is None:
            names += [self.suit.path, self.kimono.path, self.suit.name_map, self.kimono.name_map]
        names += [self.rig.name, self.actor.urdf]
        for cam in self.camera:
            names += [cam.file, cam.images]
        paths = [Path(self.source)] if self.source != "<memory>" else []
        paths += [self.resolve(n) for n in names if n and n not in ("measure", "default")]
        return [p for p in paths if os.path.lexists(p)]

    def to_dict(self) -> dict:
        """The settings as plain data (for ``summary.json``), without the internal fields."""
        out = dataclasses.asdict(self)
        out.pop("base", None)
        return out


# ---------------------------------------------------------------------------------------- parsing
def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return " or ".join(_type_name(a) for a in args) + " (optional)"
    if origin is list:
        (arg,) = typing.get_args(tp) or (Any,)
        return f"list of {_type_name(arg)}"
    if _is_dataclass_type(tp):
        return "table"
    return {float: "number", int: "integer", str: "string", bool: "true/false", dict: "table"}.get(tp, str(tp))


def _coerce(value: Any, tp: Any, src: str, key: str) -> Any:
    """``value`` checked against the annotation ``tp``; raises ``InputError(src, key, ...)``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _coerce(value, args[0], src, key)
    if origin is list:
        (arg,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise InputError(src, key, f"must be a list of {_type_name(arg)}, got {type(value).__name__} {value!r}")
        return [_coerce(v, arg, src, f"{key}[{i}]") for i, v in enumerate(value)]
    if _is_dataclass_type(tp):
        if not isinstance(value, dict):
            raise InputError(src, key, f"must be a table, got {type(value).__name__}")
        return _parse_section(tp, value, src, key)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(src, key, f"must be a number, got {type(value).__name__} {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(src, key, f"must be an integer, got {type(value).__name__} {value!r}")
        return int(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(src, key, f"must be true or false, got {type(value).__name__} {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise InputError(src, key, f"must be a string, got {type(value).__name__} {value!r}")
        return value
    if tp is dict:
        if not isinstance(value, dict):
            raise InputError(src, key, f"must be a table, got {type(value).__name__}")
        return dict(value)
    raise TypeError(f"unsupported annotation {tp!r}")  # pragma: no cover


#: Largest magnitude of any number in a take file (beyond it a value is a typo or an attack).
NUMBER_LIMIT = 1e7


def _check_rules(value: Any, meta: dict, src: str, key: str) -> None:
    if value is None:
        return
    if isinstance(value, list):
        for i, v in enumerate(value):
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                _check_number(v, {}, src, f"{key}[{i}]")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        _check_number(value, meta, src, key)
    if meta.get("choices") and value not in meta["choices"]:
        raise InputError(src, key, f"must be one of {', '.join(map(repr, meta['choices']))}, got {value!r}")
    lo = meta.get("minimum")
    if lo is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
        if meta.get("exclusive") and not value > lo:
            raise InputError(src, key, f"must be > {lo:g}, got {value!r}")
        if not meta.get("exclusive") and not value >= lo:
            raise InputError(src, key, f"must be ≥ {lo:g}, got {value!r}")
    hi = meta.get("maximum")
    if hi is not None and isinstance(value, (int, float)) and not isinstance(value, bool) and not value <= hi:
        raise InputError(src, key, f"must be ≤ {hi:g}, got {value!r}")


def _check_number(value: float, meta: dict, src: str, key: str) -> None:
    """Finite, within :data:`NUMBER_LIMIT`, and a rate (``*fps``) 0 or within the plausible range."""
    from .take import RATE_RANGE_FPS

    if not math.isfinite(value):
        raise InputError(src, key, f"must be a finite number, got {value!r}")
    if abs(value) > NUMBER_LIMIT and meta.get("maximum") is None:
        raise InputError(src, key, f"must be within ±{NUMBER_LIMIT:g}, got {value!r}")
    if key.rsplit(".", 1)[-1].endswith("fps") and value != 0:
        lo, hi = RATE_RANGE_FPS
        if not lo <= value <= hi:
            raise InputError(src, key, f"must be 0 or a rate within {lo:g}-{hi:g} fps, got {value!r}")


def _parse_section(cls: type, data: dict, src: str, prefix: str) -> Any:
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        where = f"{prefix}.{unknown[0]}" if prefix else unknown[0]
        raise InputError(src, where, f"unknown key; [{prefix or 'top level'}] has: {', '.join(fields)}")
    kwargs = {}
    for name, value in data.items():
        key = f"{prefix}.{name}" if prefix else name
        value = _coerce(value, hints[name], src, key)
        _check_rules(value, dict(fields[name].metadata), src, key)
        kwargs[name] = value
    return cls(**kwargs)


def parse_config(data: dict, source: str = "<memory>", base: str | Path = ".", check_files: bool = True) -> TakeConfig:
    """A validated :class:`TakeConfig` from parsed TOML ``data``.

    Checks, in order: unknown keys and types (every section), ranges and choices, the semantic
    rules (crop ranges, anchors, camera fields, suit/kimono vs ``[synthetic]``), the rig, and
    (with ``check_files``) that every named file and folder exists. Raises
    :class:`InputError` ``(source, "section.key", reason)`` at the first problem.
    """
    cfg = _parse_section(TakeConfig, data, source, "")
    cfg = dataclasses.replace(cfg, source=str(source), base=str(base))
    _validate(cfg, data, check_files)
    return cfg


def load_config(path: str | Path, check_files: bool = True) -> TakeConfig:
    """Read and validate a take file (see :func:`parse_config`)."""
    path = Path(path)
    data = read_toml_file(path, "take file")
    return parse_config(data, str(path), path.resolve().parent, check_files)


def _validate(cfg: TakeConfig, data: dict, check_files: bool) -> None:
    src = cfg.source
    if cfg.synthetic is not None:
        for sec in ("suit", "kimono"):
            if sec in data:
                raise InputError(src, sec, "not allowed together with [synthetic] (the takes are generated)")
    else:
        for sec in ("suit", "kimono"):
            if not getattr(cfg, sec).path:
                raise InputError(src, f"{sec}.path", "missing (or give a [synthetic] section)")
    for sec in ("suit", "kimono"):
        frames = getattr(cfg, sec).frames
        if frames is not None:
            if len(frames) != 2 or frames[0] < 0 or frames[1] <= frames[0]:
                raise InputError(src, f"{sec}.frames", f"must be [start, stop) with 0 ≤ start < stop, got {frames}")
    if cfg.synthetic is not None and len(cfg.synthetic.offset_mm) != 3:
        raise InputError(src, "synthetic.offset_mm", f"must be [x, y, z], got {cfg.synthetic.offset_mm}")
    from matching import MatchingInputError

    try:
        cfg.matching.params()
    except MatchingInputError as exc:
        raise InputError(src, f"matching.{exc.field}", exc.problem) from None
    for i, a in enumerate(cfg.matching.anchors):
        key = f"matching.anchors[{i}]"
        need = {"joint": str, "suit_frame": int, "kimono_frame": int}
        extra = sorted(set(a) - set(need))
        if extra:
            raise InputError(src, f"{key}.{extra[0]}", "unknown key; an anchor has joint, suit_frame, kimono_frame")
        for k, tp in need.items():
            if k not in a:
                raise InputError(src, f"{key}.{k}", "missing")
            _coerce(a[k], tp, src, f"{key}.{k}")
    names: set[str] = set()
    for i, cam in enumerate(cfg.camera):
        key = f"camera[{i}]"
        if bool(cam.file) == bool(cam.synthetic):
            raise InputError(src, f"{key}.file", "give exactly one of file = \"camera.json\" or synthetic = true")
        if len(cam.image_size) != 2 or min(cam.image_size) <= 0:
            raise InputError(src, f"{key}.image_size", f"must be [width, height] > 0, got {cam.image_size}")
        name = cfg.camera_name(i)
        if name in names or "/" in name or name in ("", ".", ".."):
            raise InputError(src, f"{key}.name", f"camera names must be unique folder names, got {name!r}")
        names.add(name)
    from .rig import load_rig

    try:
        rig_ref = cfg.rig.name
        rig_path = cfg.resolve(rig_ref)
        load_rig(rig_path if (rig_ref.endswith(".toml") or rig_path.exists()) else rig_ref)
    except InputError as exc:
        raise InputError(src, "rig.name", str(exc)) from None
    if check_files:
        _check_paths(cfg)


def _check_paths(cfg: TakeConfig) -> None:
    src = cfg.source
    checks: list[tuple[str, str, str]] = []
    if cfg.synthetic is None:
        checks += [("suit.path", cfg.suit.path, "file"), ("kimono.path", cfg.kimono.path, "file")]
    if cfg.actor.urdf not in ("measure", "default"):
        checks.append(("actor.urdf", cfg.actor.urdf, "file"))
    for i, cam in enumerate(cfg.camera):
        if cam.file:
            checks.append((f"camera[{i}].file", cam.file, "file"))
        if cam.images:
            checks.append((f"camera[{i}].images", cam.images, "dir"))
    for key, value, kind in checks:
        p = cfg.resolve(value)
        if kind == "file" and not p.is_file():
            raise InputError(src, key, f"file not found: {p}")
        if kind == "dir" and not p.is_dir():
            raise InputError(src, key, f"folder not found: {p}")


# ---------------------------------------------------------------------------------------- docs
_SECTIONS: tuple[tuple[str, type, str], ...] = (
    ("top level", TakeConfig, ""),
    ("[suit]", TakeSource, "suit"),
    ("[kimono]", KimonoSource, "kimono"),
    ("[synthetic]", SyntheticSection, "synthetic"),
    ("[rig]", RigSection, "rig"),
    ("[actor]", ActorSection, "actor"),
    ("[timing]", TimingSection, "timing"),
    ("[matching]", MatchingSection, "matching"),
    ("[ik]", IKSection, "ik"),
    ("[gaps]", GapsSection, "gaps"),
    ("[[camera]]", CameraSection, "camera"),
    ("[outputs]", OutputsSection, "outputs"),
)


def _default_text(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        value = f.default_factory()  # type: ignore[misc]
    else:  # pragma: no cover
        return "required"
    if value is None:
        return "unset"
    if dataclasses.is_dataclass(value):
        return "(section)"
    if isinstance(value, bool):
        return "`true`" if value else "`false`"
    if isinstance(value, str):
        return f'`"{value}"`'
    return f"`{value}`"


def render_docs() -> str:
    """The Markdown reference of every take-file setting (the content of ``docs/take_file.md``)."""
    lines = [
        "# The take file (`wasou-ik run TAKE.toml`)",
        "",
        "<!-- Generated by `python -m wasou_ik.config > docs/take_file.md` from the dataclasses in",
        "     wasou_ik/config.py; tests/test_config.py fails when this file and the code disagree. -->",
        "",
        "One TOML file per take pair. Relative paths are relative to the take file's folder. The whole",
        "file is checked before any work starts: an unknown key, a wrong type, a value out of range or a",
        "missing file is rejected with one line naming the file, the key and the reason (exit status 2).",
        "Defaults are the paper's values where the paper gives one (column *paper*).",
        "",
        "```toml",
        'output = "out/cmu_131"',
        "",
        "[suit]",
        'path = "../shared/data/cmu_131/131_01.bvh"',
        "",
        "[kimono]",
        'path = "../shared/data/cmu_131/131_02.bvh"',
        'hide = "occluded"     # the second take has every joint: hide the occluded ones, keep them as truth',
        "",
        "[[camera]]",
        "synthetic = true",
        "```",
        "",
    ]
    for title, cls, _ in _SECTIONS:
        hints = typing.get_type_hints(cls)
        first = (cls.__doc__ or "").strip().splitlines()[0]
        if first.startswith("``") and "``: " in first:
            first = first.split("``: ", 1)[1]
            first = first[0].upper() + first[1:]
        lines += [f"## {title}", "", first.replace("``", "`"), "",
                  "| key | type | default | paper | meaning |", "|---|---|---|---|---|"]
        for f in dataclasses.fields(cls):
            if f.metadata.get("internal") or _is_dataclass_type(_strip_optional(hints[f.name])):
                continue
            if cls is TakeConfig and f.name == "camera":
                continue
            tp = _type_name(hints[f.name])
            meta = f.metadata
            doc = meta.get("doc", "")
            if meta.get("choices"):
                doc += " One of " + ", ".join(f"`{c}`" for c in meta["choices"]) + "."
            lines.append(f"| `{f.name}` | {tp} | {_default_text(f)} | {meta.get('paper', '')} | {doc} |")
        lines.append("")
    lines += [
        "## What `wasou-ik run` writes",
        "",
        "Into the output folder, which appears only when the run is complete (a crash or Ctrl-C leaves",
        "nothing; an existing folder is replaced only when the run is forced):",
        "",
        "| file | content |",
        "|---|---|",
        "| `report.html` | one self-contained page: summary (each figure with what counts as good), where the take "
        "is bad (per-frame hidden-joint error or σ, worst frames as a table and stick figures, flags shaded), Fig. "
        "6/7 correspondence, time map, visible error against d, flagged frames, per-joint error against ground "
        "truth, overlays |",
        "| `summary.json` | the numbers of the report (deterministic: same input, same file) |",
        "| `timings.json` | wall time per stage, seconds |",
        "| `actor.urdf` | the actor used by the IK |",
        "| `correspondence.npz` | the matching result (`kimono_to_suit`: fractional suit frame per kimono frame) |",
        "| `reconstruction.npz` / `.csv` / `.bvh` / `.c3d` | every rig joint of every kimono frame, mm (the NPZ in the "
        "one layout of `wasou_ik.io.npz_format`: also `frames`, `filled` where a visible joint was gap-filled, "
        "`suit_positions`, `measured_positions`, `truth_positions` and `sigma_mm` when known, for `wasou-ik view`) |",
        "| `figures/*.png` | the correspondence figure per visible joint and the time map |",
        "| `cameras/<name>/camera.json` | the camera used (a synthetic one is written out too) |",
        "| `cameras/<name>/keypoints.json`, `labels.csv` | COCO keypoint labels (one image per existing frame "
        "image) and every labelled video frame as CSV |",
        "| `cameras/<name>/labels_3d.json`, `.npz` | camera-frame 3D of every annotated image with K, dist, R, t |",
        "| `cameras/<name>/coco17/`, `h36m17/` | the same files for the COCO-17 and Human3.6M-17 joint sets |",
        "| `cameras/<name>/keypoint_meta.json` | OKS sigmas, flip pairs, links, MMPose and Detectron2 metadata |",
        "| `cameras/<name>/frames/frame_<video frame>.png` | a synthetic camera's frames (the actor's capsule "
        "proxy, up to 100) |",
        "| `cameras/<name>/overlays/frame_<video frame>.png` | Fig. 9 style overlays |",
        "",
    ]
    return "\n".join(lines)


def _strip_optional(tp: Any) -> Any:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0]
    if typing.get_origin(tp) is list:
        (arg,) = typing.get_args(tp)
        return arg if _is_dataclass_type(arg) else tp
    return tp


if __name__ == "__main__":  # pragma: no cover
    sys.stdout.write(render_docs())
