"""BVH files: hierarchy parsing and forward kinematics.

A BVH file is a ``HIERARCHY`` of joints, each with an ``OFFSET`` (its position in the parent's
frame in the rest pose) and ``CHANNELS`` (the motion values of this joint, in the order they
appear in every data row), followed by ``MOTION``: ``Frames: F``, ``Frame Time: dt`` and ``F``
rows of numbers.

Forward kinematics (per frame, every joint ``j`` with parent ``p``)::

    R_j^local = Π_k R_{a_k}(θ_k)            (rotation channels in file order, k = 1..n)
    t_j^local = OFFSET_j                                  (a joint without position channels)
    t_j^local = (Xposition, Yposition, Zposition)_j       (a non-root joint with position channels)
    t_root^local = OFFSET_root + (Xposition, Yposition, Zposition)_root
    R_j = R_p · R_j^local,   X_j = X_p + R_p · t_j^local        (root: R_p = I, X_p = 0)

Position channels on a joint other than the root (MotionBuilder-style files give every joint six
channels, the position values repeating the OFFSET) are the joint's local position, as Blender's
importer reads them: it keys the pose-bone location ``channels − OFFSET`` on a bone whose rest head
is at ``OFFSET``, so the bone's head sits at the channel values; the OFFSET is not added again. A
position channel a joint lacks counts as 0 there, as in Blender. The root is the exception: its
channels are added to its OFFSET (the iClone files in the shared data carry the hip height,
105.2 cm, in the root OFFSET and channels near 0; Blender would put their hips at the floor).

``R_a(θ)`` is the right-handed rotation by ``θ`` degrees about axis ``a``. The product is taken in
the order the channels are listed, so ``Zrotation Xrotation Yrotation`` means
``R = R_z · R_x · R_y`` (intrinsic Z, then X, then Y), read per joint: CMU files use ``Z Y X``
for most joints and ``Z X Y`` for the arms.

BVH states no length unit and no frame numbers. Files written by wasou-ik state them as a comment
on the first line, ``HIERARCHY # unit: m; first_frame: 100`` (Blender's importer and bvhio read
only the first word of that line); the reader takes them from it (:attr:`BvhMotion.unit`,
:attr:`BvhMotion.first_frame`) and ignores anything else there.

``End Site`` blocks become extra joints named ``<Parent>_End`` (with ``_End2``, ... should a name
be taken), positioned at ``X_p + R_p · OFFSET`` and carrying no channels. Zero-length bones
(``OFFSET 0 0 0``, as CMU's ``LHipJoint``) are kept: the joint coincides with its parent.

The FK is vectorised over frames: one pass over the joints, each a batched ``(F, 3, 3)``
product.

Channel values are checked on reading (:func:`check_channels`), each problem one
:class:`~wasou_ik.errors.InputError` naming the file, the joint, the channel and the frame:

* every value must be finite (a BVH cannot express a missing sample);
* a rotation value must satisfy ``|θ| ≤`` :data:`MAX_ANGLE_DEG` ``= 2⁵² · 10⁻⁶ ≈ 4.5·10⁹°``:
  beyond it the spacing of float64 numbers exceeds ``10⁻⁶°`` (the last digit of the usual
  six-decimal print), so the angle modulo 360° is no longer what the file says. Exporters do write
  unwrapped angles beyond ±360° (the shared CMU dance reaches 784°); those are kept;
* between consecutive frames a rotation value may change by at most
  ``360° + 180° + ω_max / fps`` (:func:`max_rotation_step_deg`): one wrap of an exporter that
  writes angles in ±180°, one switch between the two Euler branches ``(a, b, c)`` and
  ``(a + 180°, 180° − b, c + 180°)`` near gimbal lock, and the motion itself at
  ω_max = :data:`MAX_JOINT_SPEED_DEG_S` (above the fastest measured human segment rotation, about
  7000°/s for the shoulder in a baseball pitch). A larger step cannot be a rotation of a real
  joint at the file's rate: it is a corrupt value (the shared files step by at most 339° at 120 fps).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..take import NTSC_RATES
from ..units import mm_per_unit
from .points import unique_name

if TYPE_CHECKING:
    from .points import SourcePoints

_ROT_CHANNELS = {"xrotation": 0, "yrotation": 1, "zrotation": 2}

#: Largest rotation channel magnitude (degrees): float64 spacing there is 1e-6° (module docstring).
MAX_ANGLE_DEG = 2.0 ** 52 * 1e-6
#: Angular speed (°/s) no human joint reaches; bounds a rotation channel's step between frames.
MAX_JOINT_SPEED_DEG_S = 10000.0
_POS_CHANNELS = {"xposition": 0, "yposition": 1, "zposition": 2}


@dataclass(frozen=True)
class BvhHierarchy:
    """The skeleton of a BVH file.

    Attributes
    ----------
    names:
        Joint names in file order (End Sites included as ``<Parent>_End``).
    parents:
        Parent index of each joint, ``-1`` for the root.
    offsets:
        ``(J, 3)`` rest offsets in the file's length unit.
    channels:
        Channel names of each joint in file order (empty for End Sites).
    channel_start:
        Column of each joint's first channel in a data row.
    end_site:
        True for joints that come from ``End Site`` blocks.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    channel_start: tuple[int, ...]
    end_site: tuple[bool, ...]

    @property
    def n_channels(self) -> int:
        """Number of values in one data row."""
        return sum(len(c) for c in self.channels)


@dataclass(frozen=True)
class BvhMotion:
    """A parsed BVH file: hierarchy, frame time and the raw channel values."""

    hierarchy: BvhHierarchy
    frame_time: float
    fps: float
    values: np.ndarray  # (F, C) in file order, degrees / file length unit
    source: str
    unit: str | None = None  # stated on the first line (``HIERARCHY # unit: m``), else None
    first_frame: int = 0  # stated on the first line (``first_frame: 100``), else 0

    def renamed(self, names: Mapping[str, str]) -> BvhMotion:
        """The same motion with joints renamed (``old → new``; unlisted joints keep their name).

        End Sites are not renamed: they take their (new) parent's name + ``_End`` as on reading.
        """
        h = self.hierarchy
        new = [names.get(n, n) if not e else "" for n, e in zip(h.names, h.end_site)]
        for j, e in enumerate(h.end_site):
            if e:
                base = f"{new[h.parents[j]]}_End"
                name, k = base, 1
                while name in new:
                    k += 1
                    name = f"{base}{k}"
                new[j] = name
        if len(set(new)) != len(new):
            raise InputError(self.source, "names", "renaming gives two joints the same name")
        return replace(self, hierarchy=replace(h, names=tuple(new)))

    def with_position_channels(self) -> BvhMotion:
        """The same motion with ``X/Y/Zposition`` channels on every joint, their values the OFFSET.

        This is how MotionBuilder-style exporters write every joint (six channels); read back,
        the positions are the same (module docstring).
        """
        h = self.hierarchy
        chans, cols = [], []
        for j in range(len(h.names)):
            own = h.channels[j]
            block = self.values[:, h.channel_start[j]: h.channel_start[j] + len(own)]
            if h.end_site[j] or any(c.lower() in _POS_CHANNELS for c in own):
                chans.append(own)
                cols.append(block)
                continue
            chans.append(("Xposition", "Yposition", "Zposition") + own)
            cols.append(np.hstack([np.broadcast_to(h.offsets[j], (len(self.values), 3)), block]))
        starts = tuple(int(x) for x in np.cumsum([0] + [len(c) for c in chans[:-1]]))
        hier = replace(h, channels=tuple(chans), channel_start=starts)
        values = np.hstack(cols) if cols else self.values
        return replace(self, hierarchy=hier, values=values)


def _tokens(text: str) -> list[tuple[str, int]]:
    out: list[tuple[str, int]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        for tok in line.split():
            out.append((tok, lineno))
    return out


def _split(path: Path) -> tuple[str, str, int]:
    """Text of the HIERARCHY part, of the MOTION part, and the MOTION line number."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, "file", "not found") from None
    except (IsADirectoryError, PermissionError, OSError) as exc:
        raise InputError(path, "file", f"cannot be read ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    m = re.search(r"^\s*MOTION\s*$", text, flags=re.MULTILINE)
    if not text.lstrip().startswith("HIERARCHY"):
        raise InputError(path, "HIERARCHY", "file does not start with HIERARCHY; not a BVH file")
    if m is None:
        raise InputError(path, "MOTION", "no MOTION section")
    head = re.sub(r"^(\s*HIERARCHY)[ \t]*#[^\n]*", r"\1", text[: m.start()], count=1)  # the comment: _stated_unit
    return head, text[m.end():], text.count("\n", 0, m.start()) + 1


_COMMENT = re.compile(r"^\s*HIERARCHY[ \t]*#([^\n]*)")


def _stated(path: Path) -> tuple[str | None, int]:
    """``(unit, first frame)`` that a ``HIERARCHY # unit: U; first_frame: N`` first line states
    (``None`` / 0 where it says nothing; an unknown unit is an error naming the file)."""
    with open(path, "rb") as fh:
        first = fh.readline(4096).decode("latin-1")
    m = _COMMENT.match(first)
    if m is None:
        return None, 0
    unit = re.search(r"\bunit:[ \t]*([A-Za-z]+)", m.group(1))
    frame = re.search(r"\bfirst_frame:[ \t]*(\d+)", m.group(1))
    if unit is not None:
        mm_per_unit(unit.group(1), str(path))
    return (unit.group(1) if unit else None), (int(frame.group(1)) if frame else 0)


def _parse_hierarchy(text: str, source: str) -> BvhHierarchy:
    toks = _tokens(text)
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    end_site: list[bool] = []
    stack: list[int] = []
    pending: int | None = None  # joint declared, waiting for "{"
    i = 1  # skip HIERARCHY

    def declare(name: str, parent: int, is_end: bool) -> int:
        """A new joint (or End Site) with zero offset and no channels yet; its index."""
        names.append(name)
        parents.append(parent)
        offsets.append([0.0, 0.0, 0.0])
        channels.append(())
        end_site.append(is_end)
        return len(names) - 1

    def need(k: int, what: str) -> None:
        if i + k > len(toks):
            line = toks[-1][1] if toks else 1
            raise InputError(source, f"HIERARCHY line {line}", f"file ends inside the hierarchy (expected {what})")

    while i < len(toks):
        tok, line = toks[i]
        word = tok.upper()
        if word in ("ROOT", "JOINT"):
            need(1, "a joint name")
            if word == "ROOT" and (stack or names):
                raise InputError(source, f"HIERARCHY line {line}", "only one ROOT is supported")
            name = toks[i + 1][0]
            if name in names:
                raise InputError(source, f"HIERARCHY line {line}", f"joint {name!r} declared twice")
            pending = declare(name, stack[-1] if stack else -1, False)
            i += 2
        elif word == "END":
            need(1, "Site")
            if not stack:
                raise InputError(source, f"HIERARCHY line {line}", "End Site outside a joint")
            pending = declare(unique_name(f"{names[stack[-1]]}_End", names), stack[-1], True)
            i += 2
        elif tok == "{":
            if pending is None:
                raise InputError(source, f"HIERARCHY line {line}", "'{' without a joint")
            stack.append(pending)
            pending = None
            i += 1
        elif tok == "}":
            if not stack:
                raise InputError(source, f"HIERARCHY line {line}", "unbalanced '}'")
            stack.pop()
            i += 1
        elif word == "OFFSET":
            need(3, "three OFFSET numbers")
            try:
                offsets[stack[-1]] = [float(toks[i + k][0]) for k in (1, 2, 3)]
            except (ValueError, IndexError):
                raise InputError(source, f"HIERARCHY line {line}", "OFFSET needs three numbers") from None
            i += 4
        elif word == "CHANNELS":
            need(1, "a channel count")
            try:
                n = int(toks[i + 1][0])
            except ValueError:
                raise InputError(source, f"HIERARCHY line {line}", f"channel count {toks[i + 1][0]!r} is not an integer") from None
            need(1 + n, f"{n} channel names")
            chans = tuple(toks[i + 2 + k][0] for k in range(n))
            for c in chans:
                if c.lower() not in _ROT_CHANNELS and c.lower() not in _POS_CHANNELS:
                    raise InputError(source, f"HIERARCHY line {line}",
                                     f"CHANNELS {n} lists {' '.join(chans)}; {c!r} is not a channel name "
                                     "(the count and the names disagree?)")
            if not stack or end_site[stack[-1]]:
                raise InputError(source, f"HIERARCHY line {line}", "CHANNELS outside a joint")
            channels[stack[-1]] = chans
            i += 2 + n
        elif tok.lower() in _ROT_CHANNELS or tok.lower() in _POS_CHANNELS:
            raise InputError(source, f"HIERARCHY line {line}",
                             f"channel name {tok!r} beyond the CHANNELS count (the count and the names disagree)")
        else:
            raise InputError(source, f"HIERARCHY line {line}", f"unexpected {tok!r}")
    if stack:
        raise InputError(source, "HIERARCHY", f"{len(stack)} unclosed '{{' at the end of the hierarchy")
    if not names:
        raise InputError(source, "HIERARCHY", "no ROOT joint")
    starts, c = [], 0
    for ch in channels:
        starts.append(c)
        c += len(ch)
    return BvhHierarchy(tuple(names), tuple(parents), np.array(offsets, dtype=np.float64), tuple(channels),
                        tuple(starts), tuple(end_site))


def read_bvh_hierarchy(path: str | Path) -> BvhHierarchy:
    """The skeleton (names, parents, offsets, channels) of a BVH file, without its motion."""
    path = Path(path)
    head, _, _ = _split(path)
    return _parse_hierarchy(head, str(path))


def bvh_rate(frame_time: float, text: str = "") -> float:
    """Frame rate meant by a ``Frame Time`` value printed with limited digits.

    ``.0083333`` is 120 fps, ``0.016667`` is 60 fps: a rate whose period rounds to the printed
    value (integer rates and the NTSC rates ``n·1000/1001`` are tried) is preferred over
    ``1 / frame_time``.
    """
    decimals = len(text.split(".")[1]) if "." in text else 6
    tol = 0.5 * 10.0 ** (-decimals) + 1e-12
    raw = 1.0 / frame_time
    candidates = [Fraction(round(raw)), *NTSC_RATES]
    best = [c for c in candidates if c > 0 and abs(1.0 / float(c) - frame_time) <= tol]
    if best:
        return float(min(best, key=lambda c: abs(float(c) - raw)))
    return raw


def _header_value(lines: list[str], idx: int, label: str, expected: str, source: str, line_no: int) -> str:
    """The value of the MOTION header line ``lines[idx]`` = ``<label> <value>`` (``label`` a regex;
    ``line_no`` its number after ``MOTION``, for the error)."""
    m = re.match(rf"\s*{label}\s*(\S+)\s*$", lines[idx]) if idx < len(lines) else None
    if m is None:
        raise InputError(source, f"MOTION line {line_no}", f"expected {expected!r}")
    return m.group(1)


def _convert(text: str, kind: type, what: str, source: str, field: str) -> Any:
    """``kind(text)``; a :class:`InputError` ``"<text> is not <what>"`` on ``field`` when it fails."""
    try:
        return kind(text)
    except ValueError:
        raise InputError(source, field, f"{text!r} is not {what}") from None


def read_bvh(path: str | Path) -> BvhMotion:
    """Parse a BVH file; raises :class:`InputError` when frames or channels disagree with the data."""
    path = Path(path)
    source = str(path)
    head, motion, motion_line = _split(path)
    hier = _parse_hierarchy(head, source)
    lines = motion.split("\n")
    # header lines: Frames: N, Frame Time: dt
    idx = 0
    while idx < len(lines) and not lines[idx].strip():
        idx += 1
    raw = _header_value(lines, idx, r"Frames:", "Frames: N", source, motion_line + idx)
    n_frames = _convert(raw, int, "an integer", source, "Frames")
    idx += 1
    text = _header_value(lines, idx, r"Frame\s+Time:", "Frame Time: seconds", source, motion_line + idx)
    frame_time = _convert(text, float, "a number", source, "Frame Time")
    if not (frame_time > 0 and np.isfinite(frame_time)):
        raise InputError(source, "Frame Time", f"must be positive, got {text}")
    fps = bvh_rate(frame_time, text)
    rows = [ln for ln in lines[idx + 1:] if ln.strip()]
    if len(rows) != n_frames:
        raise InputError(source, "Frames", f"header says {n_frames} frames, data has {len(rows)} rows")
    n_ch = hier.n_channels
    split = [row.split() for row in rows]
    for k, vals in enumerate(split):  # row by row: rows of 95 and 97 values would sum right and shift frames
        if len(vals) != n_ch:
            raise InputError(source, f"MOTION frame {k}",
                             f"row has {len(vals)} values, the hierarchy declares {n_ch} channels")
    flat = [v for vals in split for v in vals]
    try:
        values = np.array(flat, dtype=np.float64).reshape(n_frames, n_ch)
    except ValueError:
        raise InputError(source, "MOTION", "data rows contain a value that is not a number") from None
    unit, first = _stated(path)
    check_channels(hier, values, fps, source, first)
    return BvhMotion(hier, frame_time, fps, values, source, unit=unit, first_frame=first)


def max_rotation_step_deg(fps: float) -> float:
    """Largest change (degrees) of a rotation channel between two frames at ``fps`` (module docstring)."""
    return 360.0 + 180.0 + MAX_JOINT_SPEED_DEG_S / float(fps)


def check_channels(hier: BvhHierarchy, values: np.ndarray, fps: float, source: str, first_frame: int = 0) -> None:
    """Refuse non-finite channel values and rotation values no joint can have (module docstring).

    ``values`` is ``(F, C)`` in file order; frames are reported as ``first_frame + row``.
    """
    values = np.asarray(values, dtype=np.float64)
    if not values.size:
        return
    owner = [(j, c) for j, chans in enumerate(hier.channels) for c in chans]

    def fail(row: int, col: int, problem: str) -> None:
        j, c = owner[col]
        raise InputError(source, f"joint {hier.names[j]}: {c}", f"frame {first_frame + row}: {problem}")

    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        fail(row, col, f"value {float(values[row, col])!r} is not finite (a BVH cannot express a missing sample)")
    rot = np.array([c.lower() in _ROT_CHANNELS for _, c in owner], dtype=bool)
    if not rot.any():
        return
    angles = values[:, rot]
    cols = np.flatnonzero(rot)
    huge = np.abs(angles) > MAX_ANGLE_DEG
    if huge.any():
        row, k = np.argwhere(huge)[0]
        fail(row, cols[k], f"{angles[row, k]:.6g}° is beyond ±{MAX_ANGLE_DEG:.3g}°, where float64 no longer holds "
                           f"the angle to 1e-6°")
    limit = max_rotation_step_deg(fps)
    step = np.abs(np.diff(angles, axis=0))
    jump = step > limit
    if jump.any():
        row, k = np.argwhere(jump)[0]
        fail(row + 1, cols[k], f"changes by {step[row, k]:.6g}° from frame {first_frame + row}, more than any joint "
                               f"turns in one frame at {fps:g} fps (at most {limit:.0f}°: one 360° wrap, one 180° "
                               f"Euler branch switch and {MAX_JOINT_SPEED_DEG_S:.0f}°/s); a corrupt value")


def _axis_rotation(axis: int, deg: np.ndarray) -> np.ndarray:
    """``(F, 3, 3)`` right-handed rotations by ``deg`` degrees about axis 0/1/2 (x/y/z)."""
    rad = np.deg2rad(deg)
    c, s = np.cos(rad), np.sin(rad)
    out = np.zeros(deg.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def forward_kinematics(hier: BvhHierarchy, values: np.ndarray) -> np.ndarray:
    """World positions ``(F, J, 3)`` of every joint (End Sites included), in the file's unit.

    Implements ``R_j = R_p R_j^local``, ``X_j = X_p + R_p t_j^local`` (module docstring),
    vectorised over the ``F`` frames.
    """
    values = np.asarray(values, dtype=np.float64)
    n_frames = values.shape[0]
    n_j = len(hier.names)
    pos = np.zeros((n_frames, n_j, 3))
    rot = np.empty((n_j, n_frames, 3, 3))
    eye = np.broadcast_to(np.eye(3), (n_frames, 3, 3))
    for j in range(n_j):
        p = hier.parents[j]
        moved = p >= 0 and any(c.lower() in _POS_CHANNELS for c in hier.channels[j])
        local_t = (np.zeros((n_frames, 3)) if moved  # channels are the local position (module docstring)
                   else np.broadcast_to(hier.offsets[j], (n_frames, 3)).copy())
        local_r = None
        for k, ch in enumerate(hier.channels[j]):
            col = values[:, hier.channel_start[j] + k]
            key = ch.lower()
            if key in _POS_CHANNELS:
                local_t[:, _POS_CHANNELS[key]] += col
            else:
                r = _axis_rotation(_ROT_CHANNELS[key], col)
                local_r = r if local_r is None else local_r @ r
        if p < 0:
            pos[:, j] = local_t
            rot[j] = eye if local_r is None else local_r
        else:
            pos[:, j] = pos[:, p] + np.einsum("fab,fb->fa", rot[p], local_t)
            rot[j] = rot[p] if local_r is None else rot[p] @ local_r
    return pos


def read_bvh_points(path: str | Path) -> SourcePoints:
    """Joint positions of a BVH file by forward kinematics, in the file's (undeclared) unit.

    BVH states neither its length unit nor its up axis; by convention Y is up, and the unit
    comes from the first-line comment wasou-ik writes (``HIERARCHY # unit: m``), the user or the
    name map (``cmu``: 1 unit = 56.444 mm; ``iclone``: cm).
    """
    from ..auto_map import Skeleton
    from .points import SourcePoints

    motion = read_bvh(path)
    pos = forward_kinematics(motion.hierarchy, motion.values)
    meta = {"bvh_frame_time": motion.frame_time,
            "bvh_rotation_orders": sorted({"".join(c[0].upper() for c in ch if c.lower().endswith("rotation"))
                                           for ch in motion.hierarchy.channels if ch}),
            "bvh_end_sites": [n for n, e in zip(motion.hierarchy.names, motion.hierarchy.end_site) if e]}
    h = motion.hierarchy
    rest = np.zeros((len(h.names), 3))
    for j, p in enumerate(h.parents):
        rest[j] = h.offsets[j] + (rest[p] if p >= 0 else 0.0)
    return SourcePoints(names=h.names, positions=pos, source=motion.source, fmt="bvh",
                        unit=motion.unit, fps=motion.fps, up_axis=None, meta=meta, first_frame=motion.first_frame,
                        skeleton=Skeleton(h.names, h.parents, rest, pos[:: max(1, len(pos) // 100)], motion.source,
                                          h.end_site))


def _number(x: float) -> str:
    """A channel or OFFSET value with enough digits to read back to ~1e-10 of its magnitude."""
    return f"{x:.10g}"


def bvh_motion_text(motion: BvhMotion) -> str:
    """The BVH text of ``motion``: its hierarchy (End Sites as ``End Site`` blocks) and its values.

    ``read_bvh`` of this text gives back the same names, offsets, channels, values (numbers with
    10 significant digits) and unit (``HIERARCHY # unit: U`` when ``motion.unit`` is set).
    """
    h = motion.hierarchy
    kids: list[list[int]] = [[] for _ in h.names]
    for j, p in enumerate(h.parents):
        if p >= 0:
            kids[p].append(j)
    said = ([f"unit: {motion.unit}"] if motion.unit else []) + ([f"first_frame: {motion.first_frame}"]
                                                                if motion.first_frame else [])
    lines = ["HIERARCHY" + (f" # {'; '.join(said)}" if said else "")]

    def emit(j: int, depth: int) -> None:
        pad = "\t" * depth
        if h.end_site[j]:
            lines.append(f"{pad}End Site")
        else:
            lines.append(f"{pad}{'ROOT' if h.parents[j] < 0 else 'JOINT'} {h.names[j]}")
        lines.append(pad + "{")
        lines.append(f"{pad}\tOFFSET {' '.join(_number(v) for v in h.offsets[j])}")
        if not h.end_site[j]:
            lines.append(f"{pad}\tCHANNELS {len(h.channels[j])} {' '.join(h.channels[j])}".rstrip())
        for k in kids[j]:
            emit(k, depth + 1)
        lines.append(pad + "}")

    emit(h.parents.index(-1), 0)
    lines += ["MOTION", f"Frames: {len(motion.values)}", f"Frame Time: {motion.frame_time:.10g}"]
    lines += [" ".join(_number(v) for v in row) for row in motion.values]
    return "\n".join(lines) + "\n"


def write_bvh_motion(motion: BvhMotion, path: str | Path) -> Path:
    """Write :func:`bvh_motion_text` to ``path`` atomically; returns the path."""
    path = Path(path)
    with atomic_file(path) as tmp:
        tmp.write_text(bvh_motion_text(motion), encoding="utf-8")
    return path
