"""The layout a C3D file promises (header and ``POINT`` parameters), checked against its size.

Read in pure Python before ezc3d sees the file, so that a file whose numbers disagree is refused
with one line instead of being read as garbage (ezc3d reads ``POINT:USED`` points per frame
wherever that leads). The header (512 bytes; 16-bit words, 1-based) holds: byte 1 the first
parameter block, byte 2 the key ``0x50``, word 2 the points per frame, word 3 the analog samples
per frame, words 4-5 the first and last frame, words 7-8 the scale (a float; negative = the data
are floats), word 9 the first data block, words 11-12 the rate. The parameter section starts at
block ``(byte 1 − 1)``; its byte 4 is the processor (84 Intel, 85 DEC, 86 MIPS: byte order and
float format). Records: ``int8`` name length (negative = locked), ``int8`` group id (negative
= a group, positive = a parameter of that group), the name, ``int16`` offset to the next
record, then for a parameter ``int8`` type (−1 char, 1 byte, 2 int16, 4 float), ``int8``
dimensions, the dimensions and the data.

The data take ``frames · (4 · points + analog) · b`` bytes from ``(start − 1) · 512`` with
``b = 4`` for float storage and 2 for integers. :func:`check_c3d_layout` raises
:class:`InputError` when the parameter block or data start is 0 or points into the header,
when the header and ``POINT:USED`` / ``POINT:DATA_START`` / ``POINT:FRAMES`` disagree, or when the file is shorter than its data.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

_BLOCK = 512


@dataclass(frozen=True)
class C3DLayout:
    """What a C3D file's header and ``POINT`` group promise (module docstring)."""

    processor: int
    parameter_block: int
    data_start: int
    points: int
    analog_per_frame: int
    first_frame: int
    last_frame: int
    float_storage: bool
    rate: float
    point_used: int | None
    point_data_start: int | None
    point_frames: int | None
    size: int

    @property
    def frames(self) -> int:
        """Frames of point data the header promises."""
        return self.last_frame - self.first_frame + 1

    @property
    def data_bytes(self) -> int:
        """Bytes the point and analog data take."""
        per = 4 if self.float_storage else 2
        return self.frames * (4 * self.points + self.analog_per_frame) * per


def _float(raw: bytes, processor: int) -> float:
    if processor == 86:
        return struct.unpack(">f", raw)[0]
    if processor == 85:  # DEC F-float: the two 16-bit words swapped give IEEE bits, value = IEEE / 4
        return struct.unpack("<f", bytes([raw[2], raw[3], raw[0], raw[1]]))[0] / 4.0
    return struct.unpack("<f", raw)[0]


def _point_parameters(data: bytes, start: int, processor: int) -> dict[str, tuple[int, list, int]]:
    """``{name: (type, values, offset)}`` of the ``POINT`` group's integer/float parameters (best effort);
    ``offset`` is where the first value lies in ``data``."""
    end = "<" if processor != 86 else ">"
    pos = start + 4
    groups: dict[int, str] = {}
    params: list[tuple[int, str, int, list, int]] = []
    for _ in range(10_000):
        if pos + 2 > len(data):
            break
        nlen = abs(struct.unpack("b", data[pos:pos + 1])[0])
        gid = struct.unpack("b", data[pos + 1:pos + 2])[0]
        if nlen == 0 or gid == 0:
            break
        name = data[pos + 2:pos + 2 + nlen].decode("ascii", "replace").strip().upper()
        q = pos + 2 + nlen
        if q + 2 > len(data):
            break
        nxt = struct.unpack(end + "h", data[q:q + 2])[0]
        if gid < 0:
            groups[-gid] = name
        elif q + 4 <= len(data):
            typ = struct.unpack("b", data[q + 2:q + 3])[0]
            ndim = data[q + 3]
            dims = list(data[q + 4:q + 4 + ndim])
            count = 1
            for d in dims:
                count *= d
            vals: list = []
            v0 = q + 4 + ndim
            if typ == 2 and count <= 64:
                vals = list(struct.unpack(end + f"{count}h", data[v0:v0 + 2 * count])) if v0 + 2 * count <= len(data) else []
            elif typ == 4 and count <= 64 and v0 + 4 * count <= len(data):
                vals = [_float(data[v0 + 4 * i:v0 + 4 * i + 4], processor) for i in range(count)]
            params.append((gid, name, typ, vals, v0))
        if nxt == 0:
            break
        pos = q + nxt
    point = [k for k, v in groups.items() if v == "POINT"]
    return {name: (typ, vals, off) for gid, name, typ, vals, off in params if gid in point}


def point_parameter_offset(data: bytes, name: str) -> int | None:
    """Byte offset in the C3D file ``data`` of the first value of ``POINT:<name>`` (``None``: absent).

    For tools that edit a parameter in place (the attack suite's mutants)."""
    start = (data[0] - 1) * _BLOCK
    typ_vals_off = _point_parameters(data, start, data[start + 3]).get(name.upper())
    return None if typ_vals_off is None else typ_vals_off[2]


def c3d_layout(path: str | Path) -> C3DLayout | None:
    """The layout ``path`` promises (module docstring); :class:`InputError` when it cannot be read.

    ``None`` when the processor byte is none of 84, 85, 86 (the byte order is then unknown).
    """
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(_BLOCK)
        if len(head) < _BLOCK:
            raise InputError(path, "c3d", f"file has {size} bytes, less than a C3D header ({_BLOCK})")
        if head[1] != 0x50:
            raise InputError(path, "c3d", "not a C3D file (header key byte is not 0x50)")
        pblock = head[0]
        if pblock < 2:
            raise InputError(path, "c3d header", f"parameter block is {pblock}; it must be 2 or more (the header "
                                                 f"is block 1)")
        fh.seek((pblock - 1) * _BLOCK)
        pre = fh.read(4)
        if len(pre) < 4:
            raise InputError(path, "c3d header", f"parameter block {pblock} lies beyond the end of the file")
        processor = pre[3]
        if processor not in (84, 85, 86):
            return None  # byte order unknown: nothing can be checked (ezc3d refuses such a file itself)
        nblocks = pre[2]
        fh.seek((pblock - 1) * _BLOCK)
        section = fh.read(max(1, nblocks) * _BLOCK)
    end = "<" if processor != 86 else ">"
    w = struct.unpack(end + "10H", head[2:22])
    points, analog, first, last = w[0], w[1], w[2], w[3]
    scale = _float(head[12:16], processor)
    start = struct.unpack(end + "H", head[16:18])[0]
    rate = _float(head[20:24], processor)
    p = _point_parameters(section, 0, processor)

    def first_int(key: str) -> int | None:
        typ, vals, _ = p.get(key, (0, [], 0))
        if not vals:
            return None
        v = vals[0]
        if typ == 2 and v < 0:  # stored as signed; C3D counts above 32767 wrap
            v += 65536
        return int(v)

    return C3DLayout(processor=processor, parameter_block=pblock, data_start=start, points=points,
                     analog_per_frame=analog, first_frame=first, last_frame=last, float_storage=scale < 0,
                     rate=float(rate), point_used=first_int("USED"), point_data_start=first_int("DATA_START"),
                     point_frames=first_int("FRAMES"), size=size)


def check_c3d_layout(path: str | Path) -> C3DLayout | None:
    """:func:`c3d_layout`, refused with one :class:`InputError` when it is inconsistent (module docstring)."""
    path = Path(path)
    lay = c3d_layout(path)
    if lay is None:
        return None
    if lay.data_start < 2 or lay.data_start <= lay.parameter_block:
        raise InputError(path, "c3d header", f"data start block is {lay.data_start}; it must lie after the "
                                             f"parameter section (block {lay.parameter_block})")
    if lay.point_data_start is not None and lay.point_data_start != lay.data_start:
        raise InputError(path, "POINT:DATA_START", f"is {lay.point_data_start}, the header says {lay.data_start}")
    if lay.point_used is not None and lay.point_used != lay.points:
        raise InputError(path, "POINT:USED", f"is {lay.point_used}, the header says {lay.points} points per frame")
    if lay.last_frame < lay.first_frame:
        raise InputError(path, "c3d header", f"last frame {lay.last_frame} is before the first {lay.first_frame}")
    if lay.point_frames is not None and lay.point_frames not in (lay.frames, lay.frames % 65536):
        # POINT:FRAMES is an int16 and wraps for long takes; only a small, clear mismatch is refused
        if lay.frames < 32768:
            raise InputError(path, "POINT:FRAMES", f"is {lay.point_frames}, the header says {lay.frames} frames")
    need = (lay.data_start - 1) * _BLOCK + lay.data_bytes
    if lay.size < need:
        kind = "float" if lay.float_storage else "integer"
        raise InputError(path, "c3d", f"truncated: the header promises {lay.frames} frames of {lay.points} points "
                                      f"and {lay.analog_per_frame} analog samples ({kind} storage: {need} bytes), "
                                      f"the file has {lay.size} bytes")
    return lay
