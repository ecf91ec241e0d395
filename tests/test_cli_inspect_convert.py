"""``wasou-ik inspect`` and ``wasou-ik convert`` on the shared files, and every bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from wasou_ik.cli import main
from wasou_ik.io import load_take

CMU_MM = 56.444


def _json(capsys, *argv) -> dict:
    assert main(["inspect", "--json", *map(str, argv)]) == 0
    return json.loads(capsys.readouterr().out)


def test_inspect_json_cmu(shared_data, capsys):
    info = _json(capsys, shared_data / "cmu_131/131_01.bvh")
    assert {"frames", "fps", "joints", "rig", "missing_fraction", "bone_length_mm"} <= set(info)
    assert info["frames"] == 994 and info["fps"] == 120.0 and info["rig"] == "paper25"
    assert info["duration_s"] == pytest.approx(994 / 120)
    assert info["map"] == "cmu" and "recognised the cmu naming" in info["map_reason"]
    assert info["unit"] == "cmu" and info["up_axis"] == "z" and info["source_up_axis"] == "y"
    assert len(info["joints"]) == 25 and info["joints_missing"] == []
    assert set(info["missing_fraction"].values()) == {0.0}
    assert len(info["bone_length_mm"]) == 24 and "hip" not in info["bone_length_mm"]
    # femur = |LeftKnee OFFSET| in CMU units; shin = |LeftAnkle OFFSET|
    assert info["bone_length_mm"]["left_knee"] == pytest.approx(np.hypot(2.49329, 6.85026) * CMU_MM, abs=1e-3)
    assert info["bone_length_mm"]["left_ankle"] == pytest.approx(np.hypot(2.36770, 6.50520) * CMU_MM, abs=1e-3)
    assert info["bone_spread_mm"]["left_knee"] == pytest.approx(0.0, abs=1e-6)


def test_inspect_json_maps_on_every_shared_take(shared_data, capsys):
    expected = {"cmu_sword/002_08.bvh": ("iclone", 750, 60.0), "c3d_pig/PiG_Motion-FlatFoot-Full.c3d": ("plug-in-gait", 315, 100.0),
                "c3d_pig/FunctionalWalk.c3d": ("plug-in-gait", 438, 120.0)}
    for name, (nmap, frames, fps) in expected.items():
        info = _json(capsys, shared_data / name)
        assert (info["map"], info["frames"], info["fps"]) == (nmap, frames, fps), name
        femur = info["bone_length_mm"]["left_knee"]
        assert 350 < femur < 500, (name, femur)
    # NaN gaps are counted: FunctionalWalk tracks no upper body; PiG loses LFHD for 30 frames
    walk = _json(capsys, shared_data / "c3d_pig/FunctionalWalk.c3d")
    assert walk["missing_fraction"]["head"] == 1.0 and "head" in walk["joints_missing"]
    assert walk["missing_fraction"]["left_ankle"] == 0.0
    assert walk["bone_length_mm"]["head"] is None
    raw = _json(capsys, shared_data / "c3d_pig/PiG_Motion-FlatFoot-Full.c3d", "--map", "none")
    assert raw["rig"] == "" and raw["missing_fraction"]["LFHD"] == pytest.approx(30 / 315, abs=1e-6)


def test_inspect_text(shared_data, capsys):
    assert main(["inspect", str(shared_data / "cmu_sword/002_09.bvh")]) == 0
    out = capsys.readouterr().out
    assert "map           iclone: recognised the iclone naming" in out
    assert "frames        517 (first 0) at 60 fps = 8.617 s" in out
    assert "T-pose frames none" in out


def test_inspect_shipped_map_explicitly(shared_data, capsys):
    info = _json(capsys, shared_data / "cmu_131/131_02.bvh", "--map", "cmu", "--rig", "paper25")
    assert info["frames"] == 1247 and info["map"] == "cmu" and info["map_reason"] == "map cmu given"


@pytest.mark.parametrize("suffix", ["npz", "csv"])
def test_convert_crop_and_resample(shared_data, tmp_path, capsys, suffix):
    out = tmp_path / f"walk.{suffix}"
    assert main(["convert", str(shared_data / "cmu_131/131_01.bvh"), str(out), "--frames", "100:300", "--resample", "60"]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}: 100 frames (first 50) x 25 joints at 60 fps")
    take = load_take(out)
    ref = load_take(shared_data / "cmu_131/131_01.bvh")
    assert take.n_frames == 100 and take.fps == 60.0 and take.first_frame == 50  # frame 100 @120 = 50 @60
    np.testing.assert_array_equal(take.positions, ref.positions[100:300:2])
    info = _json(capsys, out)
    assert info["frames"] == 100 and info["map"] == "stored" and info["bone_length_mm"]["left_knee"] == pytest.approx(
        np.hypot(2.49329, 6.85026) * CMU_MM, abs=1e-3)


def test_convert_c3d_to_npz(shared_data, tmp_path):
    out = tmp_path / "pig.npz"
    assert main(["convert", str(shared_data / "c3d_pig/PiG_Motion-FlatFoot-Full.c3d"), str(out)]) == 0
    with np.load(out) as data:
        assert data["positions"].shape == (315, 25, 3) and float(data["fps"]) == 100.0
        assert data["valid"].all()


def _bad(capsys, argv, tmp_path, pattern):
    before = set(tmp_path.rglob("*"))
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code != 0
    assert len(err.splitlines()) == 1, err
    assert err.startswith("wasou-ik: error: ")
    assert pattern in err, err
    assert set(tmp_path.rglob("*")) == before  # nothing written
    return code


def test_bad_inputs_one_line_nonzero_nothing_written(shared_data, tmp_path, capsys):
    out = str(tmp_path / "o" / "out.npz")
    src = (shared_data / "cmu_131/131_01.bvh").read_text()
    frames = tmp_path / "frames.bvh"
    frames.write_text(src.replace("Frames: 994", "Frames: 990"))
    chans = tmp_path / "chans.bvh"
    chans.write_text(src.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 2 Zrotation Yrotation Xrotation", 1))
    c3d = tmp_path / "bad.c3d"
    c3d.write_bytes(b"\x02\x50" + b"\x00" * 100)
    user_map = tmp_path / "typo.toml"
    user_map.write_text('unit = "cmu"\n[joints]\n' + "\n".join(
        f'{j} = "{s}"' for j, s in __import__("wasou_ik.name_map", fromlist=["x"]).load_name_map("cmu").joints.items()
    ).replace('"Head"', '"Haed"') + "\n")
    cases = [
        (["convert", str(tmp_path / "missing.bvh"), out], "missing.bvh: file: not found"),
        (["convert", str(tmp_path), out], "format: unknown file type"),
        (["convert", str(frames), out], "frames.bvh: Frames: header says 990 frames, data has 994 rows"),
        (["convert", str(chans), out], "chans.bvh: HIERARCHY line 9: channel name 'Xrotation' beyond the CHANNELS count"),
        (["convert", str(c3d), out], "bad.c3d: c3d: file has 102 bytes, less than a C3D header"),
        (["convert", str(shared_data / "cmu_131/131_01.bvh"), out, "--map", str(user_map)],
         "map 'typo' needs Haed (for head), which the file lacks; the file has: Hips,"),
        (["convert", str(shared_data / "cmu_131/131_01.bvh"), out, "--unit", "parsec"], "unit: unknown length unit 'parsec'"),
        (["convert", str(shared_data / "cmu_131/131_01.bvh"), out, "--unit", "mm"], "(pass --unit cmu)"),
        (["convert", str(shared_data / "cmu_131/131_01.bvh"), out, "--rig", "kimono99"], "rig: rig: unknown rig 'kimono99'"),
        (["convert", str(shared_data / "cmu_131/131_01.bvh"), out, "--frames", "5000:6000"], "frames: range 5000:6000 is outside"),
        (["convert", str(shared_data / "cmu_131/131_01.bvh"), str(tmp_path / "o.txt")], "o.txt: output: must end in .csv or .npz"),
        (["inspect", str(shared_data / "cmu_131/131_01.bvh"), "--map", "none"], "does not state its length unit"),
    ]
    for argv, pattern in cases:
        assert _bad(capsys, argv, tmp_path, pattern) == 2, argv


def test_console_script_runs(shared_data, tmp_path):
    """The installed entry point (python -m wasou_ik) prints the same JSON and exits 0 / 2."""
    ok = subprocess.run([sys.executable, "-m", "wasou_ik", "inspect", "--json", str(shared_data / "cmu_131/131_03.bvh")],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["frames"] == 1102
    bad = subprocess.run([sys.executable, "-m", "wasou_ik", "inspect", str(tmp_path / "none.c3d")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.strip().endswith("none.c3d: file: not found")
