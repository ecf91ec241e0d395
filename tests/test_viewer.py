"""`wasou-ik view OUT_DIR`: a rerun recording of a run, read back with rerun's own reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rerun", reason="rerun-sdk is in the test extra: pip install -e '.[test]'")

from wasou_ik.cli import main  # noqa: E402
from wasou_ik.cli.demo import demo_config  # noqa: E402
from wasou_ik.pipeline import run_take  # noqa: E402
from wasou_ik.viewer import recording_entities  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("view") / "out"
    return run_take(demo_config(out, seed=1, seconds=2.0)).output


def test_view_writes_a_recording_with_every_layer(run_dir: Path, tmp_path: Path, capsys) -> None:
    rrd = tmp_path / "take.rrd"
    assert main(["view", str(run_dir), "--out", str(rrd)]) == 0
    assert "wrote" in capsys.readouterr().out
    got = recording_entities(rrd)
    n = int(np.load(run_dir / "reconstruction.npz")["frames"].size)
    for entity in ("/world/reconstruction/joints", "/world/reconstruction/bones", "/world/suit/joints",
                   "/world/suit/bones", "/world/targets", "/world/truth/joints", "/flags/ik"):
        assert got.get(entity) == n, entity
    cam = "/world/cameras/cam0"
    assert got.get(cam) == 1  # the pose, static
    images = len(list((run_dir / "cameras" / "cam0" / "frames").iterdir()))
    assert images > 10
    assert got.get(f"{cam}/image") == 1 + images  # the pinhole (static) and every image
    assert got.get(f"{cam}/image/keypoints") == images


def test_view_bad_folder_is_one_line(tmp_path: Path, capsys) -> None:
    assert main(["view", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "OUT_DIR: folder not found" in err[0]
    assert main(["view", str(tmp_path)]) == 2
    assert "reconstruction.npz: reconstruction: not found" in capsys.readouterr().err


def test_sigma_colours_the_reconstruction(run_dir: Path, tmp_path: Path) -> None:
    import shutil

    from rerun.chunk import RrdReader

    from wasou_ik.viewer import write_recording

    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    z = dict(np.load(copy / "reconstruction.npz"))
    sigma = np.zeros(z["positions"].shape[:2])
    sigma[:, 0] = 80.0  # the hip: the most uncertain joint, red
    sigma[:, 1] = 20.0
    z["sigma_mm"] = sigma
    np.savez(copy / "reconstruction.npz", **z)
    res = write_recording(copy, tmp_path / "s.rrd")
    assert "metrics/hidden_sigma_mm" in res.entities
    colours = None
    for chunk in RrdReader(str(res.path)).stream():
        if str(chunk.entity_path) == "/world/reconstruction/joints":
            colours = chunk.to_record_batch().column("Points3D:colors")[0].as_py()
            break
    assert colours is not None and len(set(colours)) > 2
    c = [((v >> 24) & 255, (v >> 8) & 255) for v in colours]  # (red, blue) of packed RGBA
    assert c[0][0] == 255 and c[0][1] == 0      # 80 mm: red
    assert c[2][0] == 0 and c[2][1] == 255      # 0 mm (a measured joint): blue
