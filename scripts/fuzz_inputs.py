"""The attack table (issue 15): hostile inputs, outputs, signals and concurrent runs, counted.

::

    PYTHONPATH=$PWD python scripts/fuzz_inputs.py [--seed 0] [--scale 1.0] [--only FAMILY ...] [--list-failures]

Every case runs in a fresh temporary folder. Mutants are made there from the shared recordings
(``../shared/data``; never written anywhere else). In-process cases run in a forked child with a
deadline, so a crash or a hang of the case is seen as such. Command-line cases call
``wasou_ik.cli.main`` in a forked child with stderr captured; the signal and concurrency
cases start real ``python -m wasou_ik`` processes.

A case **passes** when the outcome is the one expected:

* ``error``: an :class:`~wasou_ik.errors.InputError` (or, on the command line, exit 2) whose text
  is one line naming the file (or argument) attacked;
* ``any``: that, or a successful read (a random byte may well hit a harmless place);
* ``ok``: a successful read or run.

It **fails** as ``traceback`` (another exception, or more than one line), ``crash`` (the child
died by a signal), ``hang`` (past the deadline), ``silent`` (success where an error was due:
a silently wrong read), ``lost`` (an input changed or vanished, or a complete output vanished)
or ``wrong`` (another exit status or message than the case states).

Families: ``c3d_byte`` one random byte of either shared C3D file; ``c3d_layout`` the damaged
layouts the issue lists (byte 11288 → 166, byte 709 → 10, POINT:USED, truncation, data start 0,
parameter block 0, ...); ``bvh`` random and targeted edits of a CMU BVH; ``csv`` and ``npz``
edits of a take written by wasou-ik; ``take_file`` every number of the take file set to absurd
values; ``urdf`` hostile URDFs; ``sandbox`` the child-process reader under a crash, a hang and a
runaway allocation; ``output`` every command pointed at a folder holding its inputs, a git
repository, the current folder, itself; ``signal`` SIGINT/SIGTERM/SIGKILL at random instants of a
run (also while ``--force`` replaces an output), from 0.5 s on (a Ctrl-C in the first ~0.3 s, while
the interpreter itself starts, is Python's and was seen swallowed there); ``concurrent`` two runs
to one output.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import multiprocessing
import os
import random
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("WASOU_SHARED_DATA", REPO.parent / "shared" / "data"))
PIG = DATA / "c3d_pig" / "PiG_Motion-FlatFoot-Full.c3d"
WALK = DATA / "c3d_pig" / "FunctionalWalk.c3d"
BVH = DATA / "cmu_131" / "131_01.bvh"
BVH2 = DATA / "cmu_131" / "131_02.bvh"
DEADLINE_S = 120.0


@dataclass
class Case:
    """One attack: ``run(tmp)`` does it (in a child), ``expect`` says what must happen."""

    family: str
    name: str
    run: Callable[[Path], object]
    expect: str = "error"  # error | any | ok
    source: str = ""  # a name the one-line error must contain ("" = any)
    kind: str = "inproc"  # inproc | process (run() itself starts processes and returns an outcome)


@dataclass
class Outcome:
    status: str  # pass | traceback | crash | hang | silent | lost | wrong
    detail: str = ""


@dataclass
class Table:
    rows: dict[str, list[tuple[str, Outcome]]] = field(default_factory=dict)

    def add(self, case: Case, out: Outcome) -> None:
        self.rows.setdefault(case.family, []).append((case.name, out))


# ---------------------------------------------------------------------------------------- harness
def _child(conn, case: Case, tmp: Path) -> None:
    os.chdir(tmp)
    try:
        value = case.run(tmp)
        conn.send(("value", value if isinstance(value, (Outcome, str, int, type(None))) else None))
    except BaseException as exc:  # noqa: BLE001 - the parent classifies it
        from wasou_ik.errors import InputError

        if isinstance(exc, InputError):
            conn.send(("input", str(exc)))
        else:
            conn.send(("exception", f"{type(exc).__name__}: {exc}".splitlines()[0][:300]))
    finally:
        conn.close()


def _classify_inproc(case: Case, kind: str, value: object) -> Outcome:
    if kind == "exception":
        return Outcome("traceback", str(value))
    if kind == "input":
        msg = str(value)
        if "\n" in msg.strip():
            return Outcome("traceback", "error of more than one line: " + msg[:200])
        if case.source and case.source not in msg:
            return Outcome("wrong", f"error does not name {case.source}: {msg[:200]}")
        return Outcome("pass" if case.expect in ("error", "any") else "wrong", msg[:200])
    if isinstance(value, Outcome):
        return value
    return Outcome("pass" if case.expect in ("any", "ok") else "silent", "read without an error")


def execute(case: Case) -> Outcome:
    """Run ``case`` in a fresh temporary folder (module docstring)."""
    tmp = Path(tempfile.mkdtemp(prefix="fuzz-"))
    try:
        if case.kind == "process":
            try:
                return case.run(tmp)
            except BaseException as exc:  # noqa: BLE001
                return Outcome("traceback", f"harness: {type(exc).__name__}: {exc}"[:300])
        ctx = multiprocessing.get_context("fork")
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_child, args=(child, case, tmp))
        proc.start()
        child.close()
        if not parent.poll(DEADLINE_S):
            proc.kill()
            proc.join()
            return Outcome("hang", f"no answer within {DEADLINE_S:.0f} s")
        try:
            kind, value = parent.recv()
        except EOFError:
            proc.join()
            return Outcome("crash", f"child died, exit {proc.exitcode}")
        proc.join(30)
        return _classify_inproc(case, kind, value)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _tree_digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and not p.is_symlink()}


def _cli_in_child(argv: list[str], tmp: Path) -> tuple[int, str]:
    """``wasou_ik.cli.main(argv)`` with stderr captured (called inside the forked child)."""
    err = tmp / ".stderr"
    fd = os.open(err, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    os.dup2(fd, 2)
    sys.stderr = open(2, "w", closefd=False)
    from wasou_ik.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    sys.stderr.flush()
    text = err.read_text()
    err.unlink()
    return code, text


def cli_case(family: str, name: str, argv: list[str], setup: Callable[[Path], None], want: int = 2,
             text: str = "") -> Case:
    """A command-line case: exit ``want``, one ``wasou-ik:`` line containing ``text``, inputs intact."""

    def run(tmp: Path) -> Outcome:
        setup(tmp)
        before = _tree_digest(tmp)
        code, err = _cli_in_child(argv, tmp)
        after = _tree_digest(tmp)
        lost = [k for k in before if after.get(k) != before[k]]
        if lost:
            return Outcome("lost", f"inputs changed or gone: {lost[:3]}")
        ours = [ln for ln in err.splitlines() if ln.startswith("wasou-ik:")]
        if "Traceback" in err:
            return Outcome("traceback", err.strip().splitlines()[-1][:200])
        if code != want:
            return Outcome("silent" if code == 0 else "wrong", f"exit {code}: {err.strip()[-200:]}")
        if want == 2 and (len(ours) != 1 or text not in ours[0]):
            return Outcome("wrong", f"stderr: {err.strip()[-200:]}")
        if want == 2 and set(after) != set(before):
            return Outcome("wrong", f"wrote {sorted(set(after) - set(before))[:3]}")
        return Outcome("pass", ours[0] if ours else "")

    return Case(family, name, run)


# ---------------------------------------------------------------------------------------- mutants
def _write(tmp: Path, name: str, data: bytes | str) -> Path:
    p = tmp / name
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return p


def _load(path: Path, **kw) -> object:
    from wasou_ik.io import load_take

    take = load_take(path, **kw)
    return f"{take.n_frames} frames"


def c3d_byte_cases(rng: random.Random, n: int) -> list[Case]:
    out = []
    for src in (PIG, WALK):
        data = src.read_bytes()
        start = struct.unpack("<H", data[16:18])[0]
        for i in range(n):
            region = i % 3  # header, parameters, data
            lo, hi = [(0, 512), (512, (start - 1) * 512), ((start - 1) * 512, len(data))][region]
            pos = rng.randrange(lo, hi)
            val = rng.randrange(256)

            def run(tmp: Path, pos=pos, val=val, data=data, name=src.stem) -> object:
                m = bytearray(data)
                m[pos] = val
                return _load(_write(tmp, f"{name}_{pos}.c3d", bytes(m)))

            out.append(Case("c3d_byte", f"{src.stem} byte {pos} -> {val}", run, "any", ".c3d"))
    return out


def c3d_layout_cases() -> list[Case]:
    from wasou_ik.io.c3d_layout import point_parameter_offset

    out = []

    def mutant(src: Path, edits: dict[int, int] | None = None, size: int | None = None,
               raw: Callable[[bytes], bytes] | None = None) -> Callable[[Path], object]:
        def run(tmp: Path) -> object:
            d = bytearray(src.read_bytes())
            for k, v in (edits or {}).items():
                d[k] = v
            b = bytes(d if size is None else d[:size])
            if raw is not None:
                b = raw(b)
            return _load(_write(tmp, "m.c3d", b))
        return run

    out.append(Case("c3d_layout", "PiG byte 11288 -> 166 (ezc3d segfault)", mutant(PIG, {11288: 166}), source="m.c3d"))
    out.append(Case("c3d_layout", "FunctionalWalk byte 709 -> 10 (16.8 GB)", mutant(WALK, {709: 10}), source="m.c3d"))
    for src in (PIG, WALK):
        data = src.read_bytes()
        k = point_parameter_offset(data, "USED")
        used = struct.unpack("<h", data[k:k + 2])[0]
        for new in (used + 1, used + 10, 2 * used, 357, 0, 32767):
            out.append(Case("c3d_layout", f"{src.stem} POINT:USED {used} -> {new}",
                            mutant(src, raw=lambda b, k=k, new=new: b[:k] + struct.pack("<h", new) + b[k + 2:]),
                            source="m.c3d"))
        for cut in (1, 100, 511, 4096, 100_000, len(data) // 2, 600):
            out.append(Case("c3d_layout", f"{src.stem} truncated by {cut} bytes", mutant(src, size=len(data) - cut),
                            source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} truncated to 100 bytes", mutant(src, size=100), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} header data start 0", mutant(src, {16: 0, 17: 0}), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} header data start 1", mutant(src, {16: 1, 17: 0}), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} header byte 0 = 0", mutant(src, {0: 0}), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} header byte 0 = 255", mutant(src, {0: 255}), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} key byte 0x51", mutant(src, {1: 0x51}), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} last frame 65535", mutant(src, {8: 255, 9: 255}), source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} header points x2",
                        mutant(src, raw=lambda b: b[:2] + struct.pack("<H", 2 * struct.unpack("<H", b[2:4])[0]) + b[4:]),
                        source="m.c3d"))
        out.append(Case("c3d_layout", f"{src.stem} empty file", lambda tmp: _load(_write(tmp, "m.c3d", b"")),
                        source="m.c3d"))
    return out


def _bvh_text() -> str:
    return BVH.read_text()


def bvh_cases(rng: random.Random, n: int) -> list[Case]:
    text = _bvh_text()
    lines = text.splitlines()
    mline = next(i for i, ln in enumerate(lines) if ln.startswith("Frame Time")) + 1
    out: list[Case] = []

    def edit(fn: Callable[[list[str]], list[str]]) -> Callable[[Path], object]:
        def run(tmp: Path) -> object:
            return _load(_write(tmp, "m.bvh", "\n".join(fn(list(lines))) + "\n"))
        return run

    # targeted: must be refused
    def shift(ls, k):
        a, b = ls[mline + k].split(), ls[mline + k + 1].split()
        ls[mline + k], ls[mline + k + 1] = " ".join(a[:-1]), " ".join([a[-1]] + b)
        return ls

    for k in (0, 5, 500, 992):
        out.append(Case("bvh", f"rows {k},{k + 1} of 95 and 97 values", edit(lambda ls, k=k: shift(ls, k)), source="m.bvh"))
    for v in ("1e10", "1e-300", "0", "-0.0083333", "nan", "inf", "abc", "1e-10", "10"):
        out.append(Case("bvh", f"Frame Time {v}", edit(lambda ls, v=v: [f"Frame Time: {v}" if ln.startswith("Frame Time")
                                                                         else ln for ln in ls]), source="m.bvh"))
    offsets = [i for i, ln in enumerate(lines[:mline]) if ln.strip().startswith("OFFSET")
               and any(float(x) != 0 for x in ln.split()[1:])]
    for f in (1e300, 1e6, 1e4, -1e300):
        for i in rng.sample(offsets, 3):
            out.append(Case("bvh", f"OFFSET line {i + 1} x {f:g}",
                            edit(lambda ls, i=i, f=f: ls[:i] + ["OFFSET " + " ".join(repr(float(x) * f) for x in
                                                                ls[i].split()[1:])] + ls[i + 1:]), source="m.bvh"))
    for v in ("nan", "inf", "-inf", "1e999"):
        i = rng.choice(offsets)
        out.append(Case("bvh", f"OFFSET line {i + 1} = {v}",
                        edit(lambda ls, i=i, v=v: ls[:i] + [f"OFFSET {v} 0 0"] + ls[i + 1:]), source="m.bvh"))
    for v in ("inf", "-inf", "1e999", "1e308", "abc"):
        r = rng.randrange(mline, len(lines))
        out.append(Case("bvh", f"root position of row {r - mline} = {v}",
                        edit(lambda ls, r=r, v=v: ls[:r] + [" ".join([v] + ls[r].split()[1:])] + ls[r + 1:]),
                        source="m.bvh"))
    for v in ("0", "-1", "993", "995", "100000000", "x"):
        out.append(Case("bvh", f"Frames: {v}", edit(lambda ls, v=v: [f"Frames: {v}" if ln.startswith("Frames:")
                                                                     else ln for ln in ls]), source="m.bvh"))
    # random edits: a one-line error or a read
    ops = ["drop_token", "dup_row", "drop_row", "nan_token", "big_token", "drop_brace", "channels", "cut", "dup_joint"]
    for k in range(n):
        op = ops[k % len(ops)]
        seed = rng.randrange(2**31)

        def fn(ls, op=op, seed=seed):
            r = random.Random(seed)
            if op == "drop_token":
                i = r.randrange(mline, len(ls))
                t = ls[i].split()
                del t[r.randrange(len(t))]
                ls[i] = " ".join(t)
            elif op == "dup_row":
                i = r.randrange(mline, len(ls))
                ls.insert(i, ls[i])
            elif op == "drop_row":
                del ls[r.randrange(mline, len(ls))]
            elif op == "nan_token":
                i = r.randrange(mline, len(ls))
                t = ls[i].split()
                t[r.randrange(len(t))] = r.choice(["nan", "NaN", "-nan"])
                ls[i] = " ".join(t)
            elif op == "big_token":
                i = r.randrange(mline, len(ls))
                t = ls[i].split()
                t[r.randrange(len(t))] = r.choice(["1e308", "-1e308", "1e30", "123456789"])
                ls[i] = " ".join(t)
            elif op == "drop_brace":
                idx = [i for i, ln in enumerate(ls[:mline]) if ln.strip() in ("{", "}")]
                del ls[r.choice(idx)]
            elif op == "channels":
                idx = [i for i, ln in enumerate(ls[:mline]) if ln.strip().startswith("CHANNELS")]
                i = r.choice(idx)
                t = ls[i].split()
                t[1] = str(int(t[1]) + r.choice([-1, 1, 5]))
                ls[i] = " ".join(t)
            elif op == "cut":
                ls = "\n".join(ls)[: r.randrange(10, len("\n".join(ls)))].splitlines()
            elif op == "dup_joint":
                idx = [i for i, ln in enumerate(ls[:mline]) if ln.strip().startswith("JOINT")]
                a, b = r.sample(idx, 2)
                ls[a] = ls[b]
            return ls

        out.append(Case("bvh", f"random {op} #{k}", edit(fn), "any", "m.bvh"))
    return out


def _csv_text() -> str:
    from wasou_ik.io import load_take, save_take

    tmp = Path(tempfile.mkdtemp(prefix="fuzz-csv-"))
    try:
        return save_take(load_take(BVH).crop(0, 240), tmp / "t.csv").read_text()
    finally:
        shutil.rmtree(tmp)


def csv_cases(rng: random.Random, text: str) -> list[Case]:
    lines = text.splitlines()
    hdr = next(i for i, ln in enumerate(lines) if ln.startswith("frame,"))
    out: list[Case] = []

    def edit(fn: Callable[[list[str]], list[str]], **kw) -> Callable[[Path], object]:
        def run(tmp: Path) -> object:
            return _load(_write(tmp, "m.csv", "\n".join(fn(list(lines))) + "\n"), **kw)
        return run

    def cell(ls, r, c, v):
        cells = ls[r].split(",")
        cells[c] = v
        ls[r] = ",".join(cells)
        return ls

    for v, want in (("1e308", "error"), ("-1e308", "error"), ("inf", "error"), ("-inf", "error"), ("1e400", "error"),
                     ("1e9", "error"), ("abc", "error"), ("0x10", "error"), ("nan", "ok"), ("", "ok")):
        for _ in range(3):
            r, c = rng.randrange(hdr + 1, len(lines)), rng.randrange(1, 76)
            out.append(Case("csv", f"cell ({r - hdr - 1},{c}) = {v!r}", edit(lambda ls, r=r, c=c, v=v: cell(ls, r, c, v)),
                            want, "m.csv"))
    for v in ("0", "-1", "1e-300", "1e10", "nan", "inf", "abc", "2001", "0.5", ""):
        out.append(Case("csv", f"# fps: {v}", edit(lambda ls, v=v: [f"# fps: {v}" if ln.startswith("# fps:") else ln
                                                                   for ln in ls]), "error", "m.csv"))
    for v in ("furlong", "", "mm mm"):
        out.append(Case("csv", f"# unit: {v!r}", edit(lambda ls, v=v: [f"# unit: {v}" if ln.startswith("# unit:") else ln
                                                                      for ln in ls]), "error", "m.csv"))
    out.append(Case("csv", "negative frame numbers",
                    edit(lambda ls: ls[:hdr + 1] + [",".join([str(i - 5)] + ln.split(",")[1:])
                                                    for i, ln in enumerate(ls[hdr + 1:])]), "error", "m.csv"))
    out.append(Case("csv", "frame numbers not consecutive", edit(lambda ls: cell(ls, hdr + 10, 0, "500")), "error", "m.csv"))
    out.append(Case("csv", "frame number text", edit(lambda ls: cell(ls, hdr + 10, 0, "ten")), "error", "m.csv"))
    out.append(Case("csv", "frame number 1e20", edit(lambda ls: cell(ls, hdr + 1, 0, "100000000000000000000")),
                    "error", "m.csv"))
    out.append(Case("csv", "row with an extra cell", edit(lambda ls: ls[:hdr + 5] + [ls[hdr + 5] + ",1"] + ls[hdr + 6:]),
                    "error", "m.csv"))
    out.append(Case("csv", "row with a cell missing",
                    edit(lambda ls: ls[:hdr + 5] + [ls[hdr + 5].rsplit(",", 1)[0]] + ls[hdr + 6:]), "error", "m.csv"))
    out.append(Case("csv", "no header row", edit(lambda ls: [ln for ln in ls if not ln.startswith("frame,")]), "error",
                    "m.csv"))
    out.append(Case("csv", "duplicate column", edit(lambda ls: ls[:hdr] + [ls[hdr].replace("hip_y", "hip_x", 1)]
                                                    + ls[hdr + 1:]), "error", "m.csv"))
    out.append(Case("csv", "column without axis", edit(lambda ls: ls[:hdr] + [ls[hdr].replace("hip_x", "hip", 1)]
                                                       + ls[hdr + 1:]), "error", "m.csv"))
    out.append(Case("csv", "empty file", lambda tmp: _load(_write(tmp, "m.csv", "")), "error", "m.csv"))
    out.append(Case("csv", "binary garbage", lambda tmp: _load(_write(tmp, "m.csv", bytes(range(256)) * 10)), "error",
                    "m.csv"))
    out.append(Case("csv", "header only", edit(lambda ls: ls[:hdr + 1]), "any", "m.csv"))
    out.append(Case("csv", "femur x10 (unit cm declared for mm), read onto the rig",
                    edit(lambda ls: ["# unit: cm" if ln.startswith("# unit:") else ln for ln in ls], rig="paper25"),
                    "error", "m.csv"))
    return out


def _npz(arrays: dict[str, object], headers: dict[str, tuple[str, tuple[int, ...]]] | None = None) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for k, v in arrays.items():
            b = io.BytesIO()
            np.save(b, np.asarray(v))
            zf.writestr(f"{k}.npy", b.getvalue())
        for k, (descr, shape) in (headers or {}).items():
            b = io.BytesIO()
            np.lib.format.write_array_header_1_0(b, {"descr": descr, "fortran_order": False, "shape": shape})
            zf.writestr(f"{k}.npy", b.getvalue())
    return buf.getvalue()


def npz_cases(rng: random.Random, good: bytes, n: int) -> list[Case]:
    joints = np.array([f"j{i}" for i in range(3)])
    pos = np.random.default_rng(0).normal(size=(20, 3, 3)) * 100
    out: list[Case] = []

    def case(name: str, data: bytes | Callable[[], bytes], want: str = "error", **kw) -> None:
        def run(tmp: Path) -> object:
            return _load(_write(tmp, "m.npz", data() if callable(data) else data), **kw)
        out.append(Case("npz", name, run, want, "m.npz"))

    for shape in ((10**8, 25, 3), (10**10,), (2**40, 3), (10**6, 10**6, 3)):
        case(f"positions header {shape}", _npz({"joints": joints, "fps": 100.0}, {"positions": ("<f8", shape)}))
    case("object positions", _npz({"joints": joints, "fps": 100.0}, {"positions": ("|O", (20, 3, 3))}))
    case("1001 members", _npz({**{f"k{i}": 0 for i in range(1001)}, "joints": joints, "positions": pos, "fps": 100.0}))
    for miss in ("joints", "positions", "fps"):
        d = {"joints": joints, "positions": pos, "fps": 100.0}
        del d[miss]
        case(f"no {miss}", _npz(d))
    case("positions (20, 3)", _npz({"joints": joints, "positions": pos[:, :, 0], "fps": 100.0}))
    case("positions (20, 4, 3)", _npz({"joints": joints, "positions": np.zeros((20, 4, 3)), "fps": 100.0}))
    for fps in (0.0, -1.0, np.nan, np.inf, 1e-300, 1e10, 5000.0):
        case(f"fps {fps}", _npz({"joints": joints, "positions": pos, "fps": fps}))
    for v in (np.inf, 1e308, -1e300, 1e9):
        p = pos.copy()
        p[3, 1, 2] = v
        case(f"one sample {v}", _npz({"joints": joints, "positions": p, "fps": 100.0}))
    case("valid of the wrong shape", _npz({"joints": joints, "positions": pos, "fps": 100.0, "valid": np.ones((3, 3))}))
    case("duplicate joint names", _npz({"joints": np.array(["a", "a", "b"]), "positions": pos, "fps": 100.0}))
    case("first_frame -5", _npz({"joints": joints, "positions": pos, "fps": 100.0, "first_frame": -5}))
    case("not a zip", b"PK\x03\x04" + bytes(200))
    case("empty file", b"")
    for k in range(n):
        cut = rng.randrange(1, len(good))
        case(f"wasou-ik NPZ cut at {cut}", good[:cut], "any")
        pos_ = rng.randrange(len(good))
        m = bytearray(good)
        m[pos_] ^= 1 << rng.randrange(8)
        case(f"wasou-ik NPZ bit flip at {pos_}", bytes(m), "any")
    return out


def take_file_cases() -> list[Case]:
    """Every number of every take-file section set to absurd values: each must be refused."""
    import dataclasses
    import typing

    from wasou_ik import config as C

    out: list[Case] = []
    sections = [(prefix, cls) for _, cls, prefix in C._SECTIONS]
    for prefix, cls in sections:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = C._strip_optional(hints[f.name]) if hasattr(C, "_strip_optional") else hints[f.name]
            if f.metadata.get("internal") or tp not in (int, float):
                continue
            for v in ("1e9", "-1e9", "nan", "inf", "-inf", "1e-300", '"x"', "true", "1e308"):
                if tp is int and v in ("nan", "inf", "-inf", "1e-300", "1e308"):
                    v = {"nan": "1000000000000", "inf": "-1000000000000"}.get(v, v)
                    if v in ("-inf", "1e-300", "1e308"):
                        continue
                if v == "1e-300" and not f.name.endswith("fps"):
                    continue
                if v == "-1e9" and f.metadata.get("minimum") is None and tp is float:
                    pass

                def run(tmp: Path, prefix=prefix, name=f.name, v=v) -> object:
                    from wasou_ik.config import load_config

                    (tmp / "a.bvh").write_text("x")
                    if prefix == "camera":
                        body = f"[synthetic]\n[[camera]]\nsynthetic = true\n{name} = {v}\n"
                    elif prefix == "synthetic":
                        body = f"[synthetic]\n{name} = {v}\n"
                    elif prefix in ("suit", "kimono"):
                        body = "".join(f'[{sec}]\npath = "a.bvh"\n' + (f"{name} = {v}\n" if sec == prefix else "")
                                       for sec in ("suit", "kimono"))
                    elif prefix:
                        body = f"[synthetic]\n[{prefix}]\n{name} = {v}\n"
                    else:
                        body = f"{name} = {v}\n[synthetic]\n"
                    p = tmp / "take.toml"
                    p.write_text(body)
                    load_config(p)
                    return None

                out.append(Case("take_file", f"{prefix or 'top'}.{f.name} = {v}", run, "error", "take.toml"))
    return out


def urdf_cases() -> list[Case]:
    base = (REPO / "skeleton_urdf" / "actor25.urdf").read_text()
    out: list[Case] = []

    def case(name: str, text: Callable[[], str]) -> None:
        def run(tmp: Path) -> object:
            from wasou_ik.actor import load_actor

            p = _write(tmp, "m.urdf", text())
            load_actor(p)
            return None
        out.append(Case("urdf", name, run, "error", "m.urdf"))

    laughs = '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">' + "".join(
        f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">' for i in range(8)) + ']><robot name="&i;"/>'
    case("billion laughs", lambda: laughs)
    case("XXE", lambda: '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"/>')
    case("XInclude", lambda: base.replace("<robot", '<robot xmlns:xi="http://www.w3.org/2001/XInclude"', 1)
         .replace("</robot>", '<xi:include href="/etc/passwd" parse="text"/></robot>'))

    def deep(n: int) -> str:
        links = "".join(f'<link name="l{i}"/>' for i in reversed(range(n)))
        joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/>'
                         f'<origin xyz="0 0 0.01"/></joint>' for i in reversed(range(n - 1)))
        return f'<robot name="deep">{links}{joints}</robot>'

    case("3000 links declared deepest first", lambda: deep(3000))
    import re

    origins = re.findall(r'xyz="([^"]+)"', base)
    for v in ("1e300 0 0", "nan 0 0", "inf 0 0", "0 0 1e6", "1 2", "a b c"):
        case(f"first origin {v}", lambda v=v: base.replace(f'xyz="{origins[0]}"', f'xyz="{v}"', 1))
    case("not XML", lambda: "<robot")
    case("empty", lambda: "")
    case("a cycle", lambda: '<robot name="c"><link name="a"/><link name="b"/><joint name="j1" type="fixed"><parent '
                            'link="a"/><child link="b"/></joint><joint name="j2" type="fixed"><parent link="b"/>'
                            '<child link="a"/></joint></robot>')
    return out


def sandbox_cases() -> list[Case]:
    from wasou_ik.io import sandbox

    out = []

    def case(name: str, fn: Callable, *args, **kw) -> None:
        def run(tmp: Path) -> object:
            src = _write(tmp, "f.bin", b"x")
            return sandbox.run_sandboxed(fn, *args, source=src, reader="reader", **kw)
        out.append(Case("sandbox", name, run, "error", "f.bin"))

    case("segfault", _segfault)
    case("abort", os.abort)
    case("hang", time.sleep, 60, timeout_s=1.0)
    case("runaway allocation", bytearray, 2**36, memory_bytes=2**28)
    case("exit(3)", os._exit, 3)
    case("SIGKILL itself", _kill_self)
    case("raises RuntimeError", _raise_runtime)
    return out


def _segfault() -> None:
    import ctypes

    ctypes.string_at(0)


def _kill_self() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def _raise_runtime() -> None:
    raise RuntimeError("boom")


def output_cases() -> list[Case]:
    """Every command at an output folder that holds its inputs, a git repository or the current folder."""

    def takes(tmp: Path) -> None:
        (tmp / "cmu_131").mkdir()
        for s in (BVH, BVH2):
            shutil.copy(s, tmp / "cmu_131" / s.name)
        (tmp / "take.toml").write_text('output = "cmu_131"\n[suit]\npath = "cmu_131/131_01.bvh"\n'
                                       '[kimono]\npath = "cmu_131/131_02.bvh"\n')
        (tmp / "up.toml").write_text('output = ".."\n[synthetic]\n')
        (tmp / "repo" / ".git").mkdir(parents=True)
        (tmp / "repo" / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
        (tmp / "repo" / "sub").mkdir()
        (tmp / "repo" / "sub" / "take.toml").write_text('output = ".."\n[synthetic]\n')
        (tmp / "repo" / "sub" / "here.toml").write_text('output = "."\n[synthetic]\n')
        shutil.copy(BVH, tmp / "repo" / "walk.bvh")

    s, k = "cmu_131/131_01.bvh", "cmu_131/131_02.bvh"
    spec: list[tuple[str, list[str], str]] = []
    for force in ([], ["--force"]):
        f = " --force" if force else ""
        spec += [
            (f"run, output = the takes' folder{f}", ["run", "take.toml", *force], "input"),
            (f"run --out .{f}", ["run", "take.toml", "--out", ".", *force], "input"),
            (f"run --out cmu_131/131_01.bvh{f}", ["run", "take.toml", "--out", s, *force], "input"),
            (f"run, output = '..' of a repository{f}", ["run", "repo/sub/take.toml", *force], ""),
            (f"run, output = '.' (the take file's folder){f}", ["run", "repo/sub/here.toml", *force], "input"),
            (f"run --out repo (a git repository){f}", ["run", "up.toml", "--out", "repo", *force], ""),
            (f"run --out repo/.git/x{f}", ["run", "up.toml", "--out", "repo/.git/x", *force], "git"),
            (f"demo repo/.git{f}", ["demo", "-q", "repo/.git", *force], ""),
            (f"demo ..{f}", ["demo", "-q", "..", *force], ""),
            (f"evaluate --out the takes' folder{f}", ["evaluate", s, k, "--out", "cmu_131", *force], "input"),
            (f"evaluate --out .{f}", ["evaluate", s, k, "--out", ".", *force], "input"),
            (f"match --out the takes' folder{f}", ["match", s, k, "--out", "cmu_131", *force], "input"),
            (f"match --out .{f}", ["match", s, k, "--out", ".", *force], "input"),
            (f"urdf --out the suit take{f}", ["urdf", s, "--out", s], "input"),
            (f"urdf --bvh the suit take{f}", ["urdf", s, "--out", "a.urdf", "--bvh", s], "input"),
        ]
    spec += [
        ("convert X X", ["convert", "cmu_131/131_01.bvh", "cmu_131/131_01.bvh"], ""),
        ("convert walk.csv walk.csv", ["convert", "w.csv", "w.csv", "--frames", "0:10"], "input"),
        ("convert walk.csv ./cmu_131/../w.csv", ["convert", "w.csv", "./cmu_131/../w.csv"], "input"),
        ("convert onto a folder", ["convert", s, "cmu_131.csv/.."], ""),
        ("demo into a 300-character name", ["demo", "-q", "n" * 300], "longer"),
        ("demo under /proc", ["demo", "-q", "/proc/wasou/out"], ""),
        ("demo under a file", ["demo", "-q", "take.toml/out"], ""),
        ("evaluate on the 1e308 CSV", ["evaluate", "huge.csv", k], "huge.csv: point hip"),
    ]
    out = []
    csv = _csv_text()

    def setup(tmp: Path) -> None:
        takes(tmp)
        (tmp / "w.csv").write_text(csv)
        lines = csv.splitlines()
        r = next(i for i, ln in enumerate(lines) if ln.startswith("frame,")) + 10
        cells = lines[r].split(",")
        cells[1] = "1e308"
        lines[r] = ",".join(cells)
        (tmp / "huge.csv").write_text("\n".join(lines) + "\n")

    for name, argv, text in spec:
        out.append(cli_case("output", name, argv, setup, 2, text))
    return out


# ---------------------------------------------------------------------------------------- processes
def _popen(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "wasou_ik", *args], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": str(REPO)})


def _complete(out: Path, reference: set[str]) -> bool:
    return out.is_dir() and {str(p.relative_to(out)) for p in out.rglob("*")} == reference


_REFERENCE: dict[str, set[str]] = {}


def _reference(take: str) -> set[str]:
    if take not in _REFERENCE:
        tmp = Path(tempfile.mkdtemp(prefix="fuzz-ref-"))
        try:
            (tmp / "t.toml").write_text(take)
            p = _popen(["run", "t.toml", "--out", "out", "-q"], tmp)
            p.communicate(timeout=600)
            _REFERENCE[take] = {str(q.relative_to(tmp / "out")) for q in (tmp / "out").rglob("*")}
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return _REFERENCE[take]


SIGNAL_TAKE = '[synthetic]\nseconds = 6\n[ik]\nmode = "frame"\n'


def signal_cases(rng: random.Random, n: int) -> list[Case]:
    out = []
    sigs = [signal.SIGINT, signal.SIGTERM, signal.SIGKILL]
    for k in range(n):
        sig = sigs[k % 3]
        delay = rng.uniform(0.5, 10.0)  # after the interpreter's own start-up (module docstring)
        force = k % 2 == 1

        def run(tmp: Path, sig=sig, delay=delay, force=force) -> Outcome:
            from wasou_ik.atomic import claim_output

            ref = _reference(SIGNAL_TAKE)
            (tmp / "t.toml").write_text(SIGNAL_TAKE)
            out_dir = tmp / "out"
            if force:  # a complete earlier output that the interrupted --force run must not lose
                p = _popen(["run", "t.toml", "--out", "out", "-q"], tmp)
                p.communicate(timeout=600)
                old = _tree_digest(out_dir)
            p = _popen(["run", "t.toml", "--out", "out", "-q", *(["--force"] if force else [])], tmp)
            time.sleep(delay)
            p.send_signal(sig)
            _, err = p.communicate(timeout=300)
            code = p.returncode
            if "Traceback" in err:
                return Outcome("traceback", err.strip().splitlines()[-1][:200])
            if force and not _complete(out_dir, ref):
                return Outcome("lost", f"exit {code}: the earlier complete output is gone or partial")
            if not force and out_dir.exists() and not _complete(out_dir, ref):
                return Outcome("wrong", f"exit {code}: a partial output folder")
            if code != 0:
                want = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -9}[sig]
                if code != want:
                    return Outcome("wrong", f"exit {code}, expected {want}: {err.strip()[-200:]}")
                if sig != signal.SIGKILL:
                    ours = [ln for ln in err.splitlines() if ln.startswith("wasou-ik:")]
                    if len(ours) != 1 or "no output was written" not in ours[0]:
                        return Outcome("wrong", f"stderr: {err.strip()[-200:]}")
                    if force and _tree_digest(out_dir) != old:
                        return Outcome("wrong", "interrupted --force run changed the earlier output")
            hidden = [q.name for q in tmp.iterdir() if q.name.startswith(".")]
            if sig == signal.SIGKILL:  # the next run proves the leftovers dead and removes them
                claim_output(out_dir, force=True).release()
                hidden = [q.name for q in tmp.iterdir() if q.name.startswith(".")]
            if hidden:
                return Outcome("wrong", f"left behind {hidden}")
            return Outcome("pass", f"exit {code} after {delay:.1f} s")

        out.append(Case("signal", f"{signal.Signals(sig).name} after {delay:.1f} s{' (--force over an output)' if force else ''}",
                        run, kind="process"))
    return out


def concurrent_cases() -> list[Case]:
    out = []
    for first, second, existing, want in (
        ([], [], False, [0, 2]), (["--force"], ["--force"], False, [0, 2]), ([], ["--force"], False, [0, 2]),
        (["--force"], ["--force"], True, [0, 2]), ([], [], True, [2, 2]), ([], ["--force"], True, [0, 2]),
        ([], [], False, [0, 2]), (["--force"], ["--force"], True, [0, 2]),
    ):
        def run(tmp: Path, first=first, second=second, existing=existing, want=want) -> Outcome:
            ref = _reference(SIGNAL_TAKE)
            (tmp / "t.toml").write_text(SIGNAL_TAKE)
            if existing:
                _popen(["run", "t.toml", "--out", "out", "-q"], tmp).communicate(timeout=600)
            ps = [_popen(["run", "t.toml", "--out", "out", "-q", *a], tmp) for a in (first, second)]
            res = [(p.communicate(timeout=600)[1], p.returncode) for p in ps]
            codes = sorted(c for _, c in res)
            if any("Traceback" in e for e, _ in res):
                return Outcome("traceback", "")
            if not _complete(tmp / "out", ref):
                return Outcome("lost", f"exits {codes}: no complete output")
            if codes != want:
                return Outcome("wrong", f"exits {codes}, expected {want}")
            if [q.name for q in tmp.iterdir() if q.name.startswith(".")]:
                return Outcome("wrong", "hidden leftovers")
            return Outcome("pass", f"exits {codes}")

        name = f"{' '.join(first) or 'plain'} + {' '.join(second) or 'plain'}{' over an output' if existing else ''}"
        out.append(Case("concurrent", name, run, kind="process"))
    return out


# ---------------------------------------------------------------------------------------- main
def build(seed: int, scale: float) -> list[Case]:
    rng = random.Random(seed)
    from wasou_ik.io import load_take
    from wasou_ik.io.npz_format import write_npz

    tmp = Path(tempfile.mkdtemp(prefix="fuzz-npz-"))
    try:
        good = write_npz(load_take(BVH).crop(0, 120), tmp / "g.npz").read_bytes()
    finally:
        shutil.rmtree(tmp)
    s = lambda n: max(1, int(round(n * scale)))  # noqa: E731
    return (c3d_byte_cases(rng, s(75)) + c3d_layout_cases() + bvh_cases(rng, s(90)) + csv_cases(rng, _csv_text())
            + npz_cases(rng, good, s(10)) + take_file_cases() + urdf_cases() + sandbox_cases() + output_cases()
            + signal_cases(rng, s(15)) + concurrent_cases())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scale", type=float, default=1.0, help="multiply the number of random cases")
    ap.add_argument("--only", nargs="*", default=None, help="families to run")
    ap.add_argument("--list-failures", action="store_true", help="print every failed case")
    args = ap.parse_args()
    if not DATA.is_dir():
        print(f"shared data not found at {DATA}", file=sys.stderr)
        return 2
    cases = [c for c in build(args.seed, args.scale) if not args.only or c.family in args.only]
    table = Table()
    t0 = time.perf_counter()
    for i, case in enumerate(cases):
        out = execute(case)
        table.add(case, out)
        if out.status != "pass":
            print(f"FAIL {case.family}: {case.name}: {out.status}: {out.detail}", file=sys.stderr, flush=True)
        if (i + 1) % 50 == 0:
            print(f"... {i + 1}/{len(cases)} cases, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    kinds = ("traceback", "crash", "hang", "silent", "lost", "wrong")
    head = f"{'family':<12} {'cases':>6} {'passed':>7} {'failed':>7}  " + " ".join(f"{k:>9}" for k in kinds)
    print(head)
    print("-" * len(head))
    tot = {k: 0 for k in ("cases", "passed", *kinds)}
    for fam, rows in table.rows.items():
        counts = {k: sum(o.status == k for _, o in rows) for k in kinds}
        passed = sum(o.status == "pass" for _, o in rows)
        print(f"{fam:<12} {len(rows):>6} {passed:>7} {len(rows) - passed:>7}  " + " ".join(f"{counts[k]:>9}" for k in kinds))
        tot["cases"] += len(rows)
        tot["passed"] += passed
        for k in kinds:
            tot[k] += counts[k]
    print("-" * len(head))
    print(f"{'total':<12} {tot['cases']:>6} {tot['passed']:>7} {tot['cases'] - tot['passed']:>7}  "
          + " ".join(f"{tot[k]:>9}" for k in kinds))
    details = [o.detail for rows in table.rows.values() for _, o in rows if o.status == "pass"]
    print(f"seed {args.seed}, {time.perf_counter() - t0:.0f} s; caught by the reader sandbox: "
          f"{sum('crashed (SIG' in d for d in details)} crashes, {sum('bad_alloc' in d or 'needs more than' in d for d in details)} "
          f"runaway allocations, {sum('did not finish' in d for d in details)} hangs")
    if args.list_failures:
        for fam, rows in table.rows.items():
            for name, o in rows:
                if o.status != "pass":
                    print(f"  {fam}: {name}: {o.status}: {o.detail}")
    return 0 if tot["passed"] == tot["cases"] else 1


if __name__ == "__main__":
    sys.exit(main())
