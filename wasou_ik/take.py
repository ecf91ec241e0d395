"""The take: joint trajectories of one performance, the one data type every stage works on.

A :class:`Take` holds, for ``F`` frames and ``J`` named joints, positions in millimetres as an
array of shape ``(F, J, 3)``. A sample that was not measured is ``NaN`` in all three coordinates
and ``False`` in :attr:`Take.valid`; it is never zero and never invented.

Frames are 0-based integers. Row ``i`` of :attr:`Take.positions` is frame ``first_frame + i`` of
the source file at rate :attr:`Take.fps` (so a cropped take still speaks in the file's own frame
numbers), and resampling changes both the rate and the numbering (see :meth:`Take.resample`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from fractions import Fraction
from typing import Mapping

import numpy as np

from matching.rate import resampling  # numpy only: the resampling rule's one home

from .errors import InputError
from .units import mm_per_unit

#: Known NTSC-style rates, stored as exact fractions (119.88 fps is 120000/1001).
NTSC_RATES: tuple[Fraction, ...] = tuple(
    Fraction(n * 1000, 1001) for n in (24, 30, 48, 60, 120, 240)
)


#: Plausible frame rates (fps) of a take, a video or a processing rate, inclusive.
RATE_RANGE_FPS: tuple[float, float] = (1.0, 2000.0)

#: Largest plausible coordinate magnitude (mm): 100 km. Beyond it a sample is corrupt, and its
#: square (or a sum of squares) would overflow or swamp every distance downstream.
POSITION_LIMIT_MM = 1e8


def check_rate(fps: float, source: str = "fps", field: str = "fps") -> float:
    """``fps`` as a float, or :class:`InputError` unless it is finite and within :data:`RATE_RANGE_FPS`."""
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise InputError(source, field, f"frame rate must be a number, got {fps!r}") from None
    lo, hi = RATE_RANGE_FPS
    if not (np.isfinite(value) and lo <= value <= hi):
        raise InputError(source, field, f"frame rate must be positive and within {lo:g}-{hi:g} fps, got {fps!r}")
    return value


def _frame_number(value: object, name: str) -> int:
    """``value`` as a frame number, or :class:`InputError` naming the argument ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(name, name, f"a frame number must be an integer, got {value!r}")
    return int(value)


def _iterable(value: object, name: str) -> list:
    try:
        return list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InputError(name, name, f"must be a list, got {value!r}") from None


def exact_rate(fps: float) -> Fraction:
    """The exact rational frame rate meant by ``fps``.

    ``119.88`` and ``59.94`` (as printed by studio software) are ``120000/1001`` and
    ``60000/1001``; integer rates stay integers; anything else is taken as given.
    """
    fps = check_rate(fps)
    for rate in NTSC_RATES:
        if abs(float(rate) - fps) < 0.006:
            return rate
    if abs(round(fps) - fps) < 1e-9:
        return Fraction(int(round(fps)))
    return Fraction(fps).limit_denominator(100000)


_UP_ROTATIONS: dict[tuple[str, str], np.ndarray] = {
    # Proper rotations (det = +1) taking the first axis to +Z etc.
    ("y", "z"): np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),  # +90 deg about X
    ("z", "y"): np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]),  # -90 deg about X
    ("x", "z"): np.array([[0, 0, -1.0], [0, 1.0, 0], [1.0, 0, 0]]),  # -90 deg about Y
    ("z", "x"): np.array([[0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]]),  # +90 deg about Y
    ("x", "y"): np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 1.0]]),  # +90 deg about Z
    ("y", "x"): np.array([[0, 1.0, 0], [-1.0, 0, 0], [0, 0, 1.0]]),  # -90 deg about Z
}


def up_axis_rotation(src: str, dst: str) -> np.ndarray:
    """The proper rotation ``R`` (``x_new = R @ x_old``) taking up axis ``src`` to ``dst``."""
    src, dst = src.lower(), dst.lower()
    for axis in (src, dst):
        if axis not in ("x", "y", "z"):
            raise InputError("up_axis", "up_axis", f"must be one of x, y, z, got {axis!r}")
    if src == dst:
        return np.eye(3)
    return _UP_ROTATIONS[(src, dst)].copy()


@dataclass(frozen=True)
class TakeMeta:
    """How a take was read (:func:`wasou_ik.io.load_take` fills it; a take made in code has the defaults).

    Attributes
    ----------
    file, format:
        The file read and its format (``"bvh"``, ``"c3d"``, ``"csv"``, ``"npz"``).
    unit:
        The length unit the file was read in (positions are mm whatever it was).
    source_up_axis:
        The file's up axis before the take was turned Z-up.
    map, map_reason:
        The name map used (``"cmu"``, ..., ``"auto"`` when guessed, ``"stored"``, ``"none"``) and why.
    map_toml:
        That map as a TOML file (``""`` without a map): what the inspect command's write-map saves.
    map_guessed:
        The map was inferred from the skeleton (:mod:`wasou_ik.auto_map`), not recognised.
    map_notes, map_inferred:
        The guess's reason per limb group (``(group, reason)`` pairs) and its joint-by-joint lines.
    parameters:
        Subject parameters (C3D ``PROCESSING``, mm) as ``(name, value)`` pairs.
    rig_file:
        The rig TOML the take was read onto (``""``: a shipped rig).
    recorded_source:
        The source recorded inside an NPZ/CSV take (where it came from before it was saved).
    tpose_frames:
        Frame numbers of a leading T-pose (:func:`wasou_ik.io.plausibility.tpose_frames`).
    bvh_frame_time, bvh_rotation_orders, bvh_end_sites:
        BVH details: the stated frame time (s), the rotation orders used, the End Site joints.
    c3d_first_frame, c3d_units, c3d_zero_samples:
        C3D details: ezc3d's first frame, the POINT unit, and ``(point, count)`` samples at exactly
        ``(0, 0, 0)`` read as missing.
    """

    file: str = ""
    format: str = ""
    unit: str = ""
    source_up_axis: str = ""
    map: str = ""
    map_reason: str = ""
    map_toml: str = ""
    map_guessed: bool = False
    map_notes: tuple[tuple[str, str], ...] = ()
    map_inferred: tuple[str, ...] = ()
    parameters: tuple[tuple[str, float], ...] = ()
    rig_file: str = ""
    recorded_source: str = ""
    tpose_frames: tuple[int, ...] = ()
    bvh_frame_time: float | None = None
    bvh_rotation_orders: tuple[str, ...] = ()
    bvh_end_sites: tuple[str, ...] = ()
    c3d_first_frame: int | None = None
    c3d_units: str = ""
    c3d_zero_samples: tuple[tuple[str, int], ...] = ()

    def map_note(self, group: str) -> str:
        """The guessed map's reason for limb group ``group`` (``""`` when there is none)."""
        return next((why for g, why in self.map_notes if g == group), "")

    def as_dict(self) -> dict[str, object]:
        """The fields that differ from the defaults, JSON-ready (pairs as objects): NPZ ``meta_json``."""
        out: dict[str, object] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v == f.default:
                continue
            out[f.name] = dict(v) if f.name in _PAIR_FIELDS else list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, object], source: str = "meta") -> "TakeMeta":
        """The metadata in ``data`` (an NPZ's ``meta_json``, a reader's details); keys that are no
        field are not metadata of a take (a CSV's per-frame status) and are left out, and so are
        JSON nulls (a NaN parameter saved as JSON). A value of the wrong kind is an
        :class:`InputError` naming the key."""
        kw: dict[str, object] = {}
        for f in fields(cls):
            if f.name not in data or data[f.name] is None:
                continue
            v = data[f.name]
            try:
                if f.name in _PAIR_FIELDS:
                    kind = {"map_notes": str, "parameters": float, "c3d_zero_samples": int}[f.name]
                    kw[f.name] = tuple((str(k), kind(x)) for k, x in dict(v).items() if x is not None)
                elif f.name in ("map_inferred", "bvh_rotation_orders", "bvh_end_sites"):
                    if isinstance(v, str):
                        raise TypeError
                    kw[f.name] = tuple(str(x) for x in v)
                elif f.name == "tpose_frames":
                    kw[f.name] = tuple(int(x) for x in v)
                elif f.name == "map_guessed":
                    kw[f.name] = bool(v)
                elif f.name == "bvh_frame_time":
                    kw[f.name] = float(v)
                elif f.name == "c3d_first_frame":
                    kw[f.name] = int(v)
                else:
                    if not isinstance(v, str):
                        raise TypeError
                    kw[f.name] = v
            except (TypeError, ValueError):
                raise InputError(source, f"meta {f.name}", f"{v!r} is not a valid value") from None
        return cls(**kw)


_PAIR_FIELDS = ("map_notes", "parameters", "c3d_zero_samples")


@dataclass(frozen=True)
class Take:
    """Joint trajectories of one performance.

    Attributes
    ----------
    joints:
        Joint names, one per column of ``positions``.
    positions:
        ``(F, J, 3)`` float64 millimetres; ``NaN`` where a sample is missing.
    fps:
        Frame rate in frames per second (see :func:`exact_rate` for NTSC rates).
    source:
        Where the take came from (a path, or a description of how it was generated).
    first_frame:
        Frame number, in the source's numbering at ``fps``, of row 0.
    up_axis:
        The world axis that points up (``"x"``, ``"y"`` or ``"z"``).
    rig:
        Name of the rig the joints are on, or ``""`` for raw source names.
    meta:
        How the take was read (:class:`TakeMeta`; not compared).
    filled:
        ``(F, J)`` bool, True where a sample was not measured but filled in
        (:mod:`wasou_ik.gap_filling`); ``None`` when nothing was filled. A filled sample is
        never silent: it is kept apart from the measured ones through every operation.
    """

    joints: tuple[str, ...]
    positions: np.ndarray
    fps: float
    source: str = ""
    first_frame: int = 0
    up_axis: str = "z"
    rig: str = ""
    meta: TakeMeta = field(default_factory=TakeMeta, compare=False)
    filled: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=np.float64)
        if pos.ndim != 3 or pos.shape[2] != 3:
            raise InputError(self.source or "take", "positions", f"must have shape (frames, joints, 3), got {pos.shape}")
        if pos.shape[1] != len(self.joints):
            raise InputError(self.source or "take", "joints",
                             f"{len(self.joints)} names for {pos.shape[1]} position columns")
        if len(set(self.joints)) != len(self.joints):
            dup = sorted({j for j in self.joints if list(self.joints).count(j) > 1})
            raise InputError(self.source or "take", "joints", f"duplicate joint names: {', '.join(dup)}")
        check_rate(self.fps, self.source or "take", "fps")
        if int(self.first_frame) < 0:
            raise InputError(self.source or "take", "first_frame", f"frame numbers are 0-based, got {self.first_frame}")
        if self.up_axis not in ("x", "y", "z"):
            raise InputError(self.source or "take", "up_axis", f"must be x, y or z, got {self.up_axis!r}")
        if not isinstance(self.meta, TakeMeta):
            raise InputError(self.source or "take", "meta", f"must be a TakeMeta, got {type(self.meta).__name__}")
        pos = pos.copy()
        bad = np.isinf(pos) | (np.abs(np.nan_to_num(pos)) > POSITION_LIMIT_MM)
        if bad.any():
            f, j, _ = np.argwhere(bad)[0]
            n = int(bad.any(axis=2).sum())
            raise InputError(self.source or "take", "positions",
                             f"{n} sample(s) infinite or beyond ±{POSITION_LIMIT_MM:g} mm (first: row {f}, joint "
                             f"{self.joints[j]!r}, value {pos[f, j].tolist()}); fix or remove them")
        # A sample is all-or-nothing: any NaN coordinate makes the whole point missing.
        pos[np.isnan(pos).any(axis=2)] = np.nan
        pos.setflags(write=False)
        if self.filled is not None:
            fill = np.array(self.filled, dtype=bool)
            if fill.shape != pos.shape[:2]:
                raise InputError(self.source or "take", "filled",
                                 f"mask shape {fill.shape} does not match the positions' {pos.shape[:2]}")
            fill &= ~np.isnan(pos[..., 0])
            fill.setflags(write=False)
            object.__setattr__(self, "filled", fill if fill.any() else None)
        object.__setattr__(self, "joints", tuple(str(j) for j in self.joints))
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "fps", float(self.fps))
        object.__setattr__(self, "first_frame", int(self.first_frame))

    # ------------------------------------------------------------------ basic facts
    @property
    def n_frames(self) -> int:
        """Number of frames ``F``."""
        return int(self.positions.shape[0])

    @property
    def n_joints(self) -> int:
        """Number of joints ``J``."""
        return int(self.positions.shape[1])

    @property
    def valid(self) -> np.ndarray:
        """``(F, J)`` bool: True where the sample was measured (not NaN)."""
        return ~np.isnan(self.positions[..., 0])

    @property
    def filled_mask(self) -> np.ndarray:
        """``(F, J)`` bool: True where the sample was filled in, not measured (all False if none)."""
        if self.filled is None:
            return np.zeros(self.positions.shape[:2], dtype=bool)
        return self.filled

    @property
    def measured(self) -> np.ndarray:
        """``(F, J)`` bool: present and measured (:attr:`valid` and not :attr:`filled_mask`)."""
        return self.valid & ~self.filled_mask

    @property
    def frames(self) -> np.ndarray:
        """``(F,)`` int: the frame number of every row, in the source's numbering."""
        return np.arange(self.first_frame, self.first_frame + self.n_frames, dtype=np.int64)

    @property
    def duration(self) -> float:
        """Duration in seconds, ``F / fps``."""
        return self.n_frames / self.fps

    def index(self, joint: str) -> int:
        """Column of ``joint``; raises :class:`InputError` listing the joints present."""
        try:
            return self.joints.index(joint)
        except ValueError:
            raise InputError(self.source or "take", "joints",
                             f"no joint {joint!r}; the take has: {', '.join(self.joints)}") from None

    def joint(self, joint: str) -> np.ndarray:
        """``(F, 3)`` trajectory of one joint (read-only view)."""
        return self.positions[:, self.index(joint)]

    def missing_fraction(self) -> dict[str, float]:
        """Fraction of frames in which each joint is missing."""
        miss = 1.0 - self.valid.mean(axis=0) if self.n_frames else np.zeros(self.n_joints)
        return {j: float(m) for j, m in zip(self.joints, miss)}

    # ------------------------------------------------------------------ operations
    def select(self, joints: list[str] | tuple[str, ...]) -> "Take":
        """The take restricted to ``joints``, in that order."""
        cols = [self.index(j) for j in joints]
        fill = None if self.filled is None else self.filled[:, cols]
        return replace(self, joints=tuple(joints), positions=self.positions[:, cols], filled=fill)

    def crop(self, start: int | None = None, stop: int | None = None) -> "Take":
        """Frames ``start <= frame < stop`` in the source's own numbering (``None``: open end).

        Raises :class:`InputError` when the range lies outside the take or is empty.
        """
        lo = self.first_frame if start is None else _frame_number(start, "start")
        hi = self.first_frame + self.n_frames if stop is None else _frame_number(stop, "stop")
        if lo < self.first_frame or hi > self.first_frame + self.n_frames or hi <= lo:
            raise InputError(self.source or "take", "frames",
                             f"range {lo}:{hi} is outside the take's frames "
                             f"{self.first_frame}:{self.first_frame + self.n_frames}")
        i0, i1 = lo - self.first_frame, hi - self.first_frame
        fill = None if self.filled is None else self.filled[i0:i1]
        return replace(self, positions=self.positions[i0:i1], first_frame=lo, filled=fill)

    def resample(self, fps: float) -> "Take":
        """The take at another rate, by the project's one resampling rule (:mod:`matching.rate`).

        New frame ``k`` is at time ``t_k = k / fps'``; the source time axis is
        ``t_i = (first_frame + i) / fps``; the new take holds the ``k`` with ``t_k`` inside the
        source's span (never extrapolated beyond it). At source row ``s = lo + f``: a sample it
        lands on (``f = 0``) is copied, so at an integer ratio (119.88 → 59.94) nothing is
        averaged; between two present neighbours it is ``(1 - f) x_lo + f x_(lo+1)``; where one
        neighbour is missing, the least-squares line through the present samples within 1.5
        source frames (:data:`matching.rate.WINDOW`) evaluated at ``s``, missing (NaN) with fewer
        than two of them; where both are missing, missing. A new sample is filled
        (:attr:`filled`) when a sample it draws on is.
        """
        new_rate = exact_rate(fps)
        plan = resampling(self.valid, float(exact_rate(self.fps)), self.first_frame, float(new_rate))
        if plan.n_frames == 0:
            raise InputError(self.source or "take", "fps", f"take too short to resample to {fps} fps")
        fill = None if self.filled is None else plan.spread(self.filled)
        return replace(self, positions=plan.apply(self.positions), fps=float(new_rate),
                       first_frame=plan.first_frame, filled=fill)

    def with_up_axis(self, axis: str) -> "Take":
        """The take rotated (a proper rotation about the origin) so that ``axis`` points up."""
        rot = up_axis_rotation(self.up_axis, axis)
        return replace(self, positions=self.positions @ rot.T, up_axis=axis.lower())

    def scaled(self, factor: float) -> "Take":
        """Positions multiplied by ``factor`` (a unit correction: ``factor`` mm per old mm)."""
        return replace(self, positions=self.positions * float(factor))

    def converted_from(self, unit: str) -> "Take":
        """Reinterpret the numbers as given in ``unit`` and convert them to millimetres."""
        return self.scaled(mm_per_unit(unit, self.source or "take"))

    def translated(self, offset_mm: np.ndarray) -> "Take":
        """Positions plus a constant offset ``(3,)`` in millimetres."""
        off = np.asarray(offset_mm, dtype=np.float64).reshape(1, 1, 3)
        return replace(self, positions=self.positions + off)

    def map_warning(self) -> str:
        """One line when the name map of this take was guessed from its skeleton
        (:mod:`wasou_ik.auto_map`, :attr:`TakeMeta.map_guessed`), else ``""``."""
        if not self.meta.map_guessed:
            return ""
        return (f"{self.source}: name map GUESSED from the skeleton (map auto), not recognised: check it "
                "(the inspect command's write-map option saves it for review)")

    def masked(self, hide: list[str] | tuple[str, ...]) -> "Take":
        """The take with every sample of the joints in ``hide`` set missing (NaN)."""
        if isinstance(hide, str) or not all(isinstance(j, str) for j in _iterable(hide, "hide")):
            raise InputError("hide", "hide", f"must be a list of joint names, got {hide!r}")
        pos = np.array(self.positions)
        for j in hide:
            pos[:, self.index(j)] = np.nan
        return replace(self, positions=pos)
