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
