"""Attack suite (issue 15): damaged inputs give one line naming the file, never a crash or a wrong read.

Every mutant is made in ``tmp_path`` from the shared recordings (never committed). Known answers:
the byte positions the issue names (11288 of ``PiG_Motion-FlatFoot-Full.c3d`` → SIGSEGV in
ezc3d, 709 of ``FunctionalWalk.c3d`` → an unbounded allocation), the files' own layout (193
points, data start block 35, float storage), and the exact field each error names.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.io import load_take, save_take
from wasou_ik.io.c3d_layout import c3d_layout, point_parameter_offset
from wasou_ik.io.npz_limits import check_npz_limits
from wasou_ik.io.sandbox import run_sandboxed

REPO = Path(__file__).resolve().parents[1]
PIG = "c3d_pig/PiG_Motion-FlatFoot-Full.c3d"
WALK = "c3d_pig/FunctionalWalk.c3d"
BVH = "cmu_131/131_01.bvh"


def _mutant(src: Path, dst: Path, edits: dict[int, int] | None = None, size: int | None = None) -> Path:
    data = bytearray(src.read_bytes())
    for pos, value in (edits or {}).items():
        data[pos] = value
    dst.write_bytes(bytes(data[:size] if size is not None else data))
    return dst


def _one_line(exc: pytest.ExceptionInfo, path: Path, field: str) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"{path}: {field}: "), msg
    return msg


# ---------------------------------------------------------------------------------------- sandbox
def test_segfaulting_c3d_is_one_line(shared_data, tmp_path):
    bad = _mutant(shared_data / PIG, tmp_path / "seg.c3d", {11288: 166})
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "the reader crashed (SIGSEGV)" in _one_line(exc, bad, "c3d")


def test_segfaulting_c3d_on_the_command_line_exits_2(shared_data, tmp_path):
    bad = _mutant(shared_data / PIG, tmp_path / "seg.c3d", {11288: 166})
    r = subprocess.run([sys.executable, "-m", "wasou_ik", "inspect", str(bad)], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "crashed (SIGSEGV)" in r.stderr


def test_runaway_c3d_allocation_is_capped(shared_data, tmp_path):
    bad = _mutant(shared_data / WALK, tmp_path / "alloc.c3d", {709: 10})
    t0 = time.perf_counter()
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "bad_alloc" in _one_line(exc, bad, "c3d")
    assert time.perf_counter() - t0 < 60


def test_sandbox_turns_a_hang_and_a_huge_allocation_into_errors(tmp_path):
    src = tmp_path / "f.bin"
    src.write_bytes(b"x")
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"f\.bin: slow: the reader did not finish within 1 s"):
        run_sandboxed(time.sleep, 30, source=src, reader="slow", timeout_s=1.0)
    assert time.perf_counter() - t0 < 10
    with pytest.raises(InputError, match=r"f\.bin: big: the reader needs more than 256 MiB"):
        run_sandboxed(bytearray, 2**34, source=src, reader="big", memory_bytes=2**28)
    with pytest.raises(InputError, match=r"f\.bin: kill: the reader crashed \(SIGABRT\)"):
        run_sandboxed(os.abort, source=src, reader="kill")
    assert run_sandboxed(sum, [1, 2, 3], source=src, reader="ok") == 6


# ---------------------------------------------------------------------------------------- C3D layout
def test_c3d_layout_of_the_shared_file(shared_data):
    lay = c3d_layout(shared_data / PIG)
    assert (lay.points, lay.point_used, lay.data_start, lay.float_storage, lay.frames) == (193, 193, 35, True, 315)
    assert (lay.data_start - 1) * 512 + lay.data_bytes == lay.size  # the data end exactly at the end of the file


def test_c3d_point_used_larger_than_the_data_refused(shared_data, tmp_path):
    data = (shared_data / PIG).read_bytes()
    k = point_parameter_offset(data, "USED")
    assert struct.unpack("<h", data[k:k + 2])[0] == 193
    bad = tmp_path / "used.c3d"
    bad.write_bytes(data[:k] + struct.pack("<h", 357) + data[k + 2:])
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "is 357, the header says 193 points" in _one_line(exc, bad, "POINT:USED")


def test_c3d_truncated_float_storage_refused(shared_data, tmp_path):
    bad = _mutant(shared_data / PIG, tmp_path / "cut.c3d", size=1468928 - 100)
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "float storage: 1468928 bytes), the file has 1468828 bytes" in _one_line(exc, bad, "c3d")


def test_c3d_header_data_start_0_and_parameter_block_0_refused(shared_data, tmp_path):
    bad = _mutant(shared_data / PIG, tmp_path / "start0.c3d", {16: 0, 17: 0})
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "data start block is 0" in _one_line(exc, bad, "c3d header")
    bad = _mutant(shared_data / PIG, tmp_path / "param0.c3d", {0: 0})
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "parameter block is 0" in _one_line(exc, bad, "c3d header")


# ---------------------------------------------------------------------------------------- BVH
def _bvh_lines(shared_data: Path) -> list[str]:
    return (shared_data / BVH).read_text().splitlines()


def test_bvh_rows_of_wrong_length_that_sum_right_refused(shared_data, tmp_path):
    lines = _bvh_lines(shared_data)
    first = next(i for i, ln in enumerate(lines) if ln.startswith("Frame Time")) + 1
    a, b = lines[first + 5].split(), lines[first + 6].split()
    lines[first + 5], lines[first + 6] = " ".join(a[:-1]), " ".join([a[-1]] + b)
    bad = tmp_path / "shift.bvh"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert f"row has {len(a) - 1} values, the hierarchy declares {len(a)} channels" in _one_line(exc, bad,
                                                                                                  "MOTION frame 5")


@pytest.mark.parametrize("line, factor, field, text", [
    (109, 1e4, "bone left_elbow->left_wrist", "outside the plausible 120-400 mm"),  # LeftWrist OFFSET: the forearm
    (105, 1e300, "point LeftElbow", "not finite or beyond ±1e+08 mm"),  # LeftElbow OFFSET: the upper arm
])
def test_bvh_absurd_offsets_refused(shared_data, tmp_path, line, factor, field, text):
    lines = _bvh_lines(shared_data)
    assert lines[line - 1].startswith("OFFSET 0 -")
    x, y, z = (float(v) for v in lines[line - 1].split()[1:])
    lines[line - 1] = f"OFFSET {x * factor!r} {y * factor!r} {z * factor!r}"
    bad = tmp_path / "offset.bvh"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert text in _one_line(exc, bad, field)


@pytest.mark.parametrize("value", ["1e10", "1e-10", "0", "nan"])
def test_bvh_absurd_frame_time_refused(shared_data, tmp_path, value):
    text = (shared_data / BVH).read_text().replace("Frame Time: .0083333", f"Frame Time: {value}")
    bad = tmp_path / "ft.bvh"
    bad.write_text(text)
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "\n" not in str(exc.value) and str(exc.value).startswith(str(bad))


# ---------------------------------------------------------------------------------------- CSV / NPZ
@pytest.fixture()
def csv_take(shared_data, tmp_path) -> Path:
    return save_take(load_take(shared_data / BVH).crop(0, 300), tmp_path / "suit.csv")


def test_csv_absurd_sample_and_rate_refused(csv_take, tmp_path):
    lines = csv_take.read_text().splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith("frame,")) + 3
    cells = lines[row].split(",")
    cells[4] = "1e308"
    bad = tmp_path / "huge.csv"
    bad.write_text("\n".join(lines[:row] + [",".join(cells)] + lines[row + 1:]) + "\n")
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "1 sample(s) infinite or beyond ±1e+08 mm (first: row 2, value [1e+308, " in _one_line(
        exc, bad, "point right_pelvis")
    slow = tmp_path / "slow.csv"
    slow.write_text(csv_take.read_text().replace("# fps: 120.0", "# fps: 1e-300"))
    with pytest.raises(InputError, match=r"slow\.csv: fps: frame rate must be positive and within 1-2000 fps"):
        load_take(slow)


def test_evaluate_on_the_1e308_csv_exits_2_within_seconds(shared_data, csv_take, tmp_path):
    lines = csv_take.read_text().splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith("frame,")) + 10
    cells = lines[row].split(",")
    cells[1] = "1e308"
    bad = tmp_path / "huge.csv"
    bad.write_text("\n".join(lines[:row] + [",".join(cells)] + lines[row + 1:]) + "\n")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "wasou_ik", "evaluate", str(bad), str(shared_data / "cmu_131/131_02.bvh")],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "huge.csv: point hip: 1 sample(s) infinite" in r.stderr, r.stderr
    assert time.perf_counter() - t0 < 30


def _fake_npz(path: Path, shape: tuple[int, ...], descr: str = "<f8") -> Path:
    """An NPZ whose ``positions`` header declares ``shape`` (no data behind it)."""
    import io

    with zipfile.ZipFile(path, "w") as zf:
        for key, arr in (("joints", np.array(["a"])), ("fps", np.float64(100))):
            buf = io.BytesIO()
            np.save(buf, arr)
            zf.writestr(f"{key}.npy", buf.getvalue())
        buf = io.BytesIO()
        np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False, "shape": shape})
        zf.writestr("positions.npy", buf.getvalue())
    return path


def test_npz_unpacking_to_18_gb_refused_before_loading(tmp_path):
    bad = _fake_npz(tmp_path / "big.npz", (10**8, 25, 3))
    assert bad.stat().st_size < 2000
    with pytest.raises(InputError) as exc:
        load_take(bad)
    assert "unpacks to 55.9 GiB; at most 2 GiB per array" in _one_line(exc, bad, "positions")
    with pytest.raises(InputError, match="holds Python objects"):
        check_npz_limits(_fake_npz(tmp_path / "obj.npz", (3,), "|O"))


# ---------------------------------------------------------------------------------------- take file
@pytest.mark.parametrize("text, field", [
    ("[matching]\niterations = 1000000000\n", "matching.iterations: must be ≤ 1000"),
    ("[[camera]]\nsynthetic = true\nvideo_fps = 1e-300\n", "camera[0].video_fps: must be 0 or a rate within 1-2000"),
    ("[timing]\nfps = nan\n", "timing.fps: must be a finite number"),
    ("[ik]\nd_mm = 1e300\n", "ik.d_mm: must be within ±1e+07"),
    ("[synthetic]\nseconds = 1e9\n", "synthetic.seconds: must be ≤ 600"),
])
def test_take_file_number_limits(tmp_path, text, field):
    from wasou_ik.config import load_config

    f = tmp_path / "t.toml"
    f.write_text("[synthetic]\n" + text if not text.startswith("[synthetic]") else text)
    with pytest.raises(InputError) as exc:
        load_config(f)
    assert f"{f}: {field}" in str(exc.value)


# ---------------------------------------------------------------------------------------- URDF
def _deep_urdf(n: int) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in reversed(range(n)))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="0 0 0.01"/></joint>' for i in reversed(range(n - 1)))
    return f'<robot name="deep">{links}{joints}</robot>'


def test_urdf_3000_links_deepest_first_and_huge_origin_refused(tmp_path):
    from wasou_ik.actor import load_actor
    from wasou_ik.actor.urdf_loader import link_rest_positions

    deep = tmp_path / "deep.urdf"
    deep.write_text(_deep_urdf(3000))
    with pytest.raises(InputError, match=r"deep\.urdf: link: 3000 links; at most 500 are accepted"):
        load_actor(deep)
    # the tree walk itself is iterative: a 3000-deep chain places its last link at 29.99 m, no RecursionError
    pos = link_rest_positions(_tree_without_limit())
    assert pos["l2999"][2] == pytest.approx(29.99)
    text = (REPO / "skeleton_urdf" / "actor25.urdf").read_text()
    first = text.index('xyz="') + 5
    huge = tmp_path / "huge.urdf"
    huge.write_text(text[:first] + "1e300 0 0" + text[text.index('"', first):])
    with pytest.raises(InputError, match=r"huge\.urdf: joint \w+: origin xyz: '1e300 0 0' is beyond ±10 m"):
        load_actor(huge)


def _tree_without_limit():
    from wasou_ik.actor import urdf_loader

    old = urdf_loader.MAX_LINKS
    urdf_loader.MAX_LINKS = 10_000
    try:
        return urdf_loader.parse_urdf(_deep_urdf(3000), "deep")
    finally:
        urdf_loader.MAX_LINKS = old


def test_direct_c3d_reader_checks_the_same_layout(shared_data, tmp_path):
    """io.c3d.read_c3d (the sandbox child's reader) applies io.c3d_layout's one check: a float
    file cut short is refused there too (its old size check counted 2 bytes a value and let it by)."""
    from wasou_ik.io.c3d import read_c3d

    bad = _mutant(shared_data / PIG, tmp_path / "cut.c3d", size=1468928 - 100)
    with pytest.raises(InputError) as exc:
        read_c3d(bad)
    assert "float storage: 1468928 bytes), the file has 1468828 bytes" in _one_line(exc, bad, "c3d")
