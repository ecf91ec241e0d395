"""`wasou-ik run` on the shared real take pairs (cropped to keep the suite fast)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wasou_ik.cli import main
from wasou_ik.config import load_config

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((REPO / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_are_valid_take_files(path: Path, shared_data: Path):
    cfg = load_config(path)  # checks every key, type and file
    if cfg.synthetic is None:
        assert cfg.resolve(cfg.suit.path).resolve().is_relative_to(shared_data.resolve())
        assert "../shared/data" in path.read_text() or "shared/data" in cfg.suit.path
        assert cfg.kimono.hide == "occluded"


def test_run_on_the_cmu_walk_pair(shared_data: Path, tmp_path: Path, capsys):
    """131_01 -> 131_02 at 60 fps (2:1 from the files' 120 fps), the kimono take's occluded joints
    hidden and kept as truth, a synthetic camera."""
    take = tmp_path / "walk.toml"
    take.write_text(f"""
name = "cmu_131 crop"
output = "out"
[suit]
path = "{shared_data / 'cmu_131' / '131_01.bvh'}"
frames = [260, 540]
[kimono]
path = "{shared_data / 'cmu_131' / '131_02.bvh'}"
frames = [375, 625]
[timing]
fps = 60
[[camera]]
name = "front"
synthetic = true
distance_mm = 6000.0
video_fps = 30
""", encoding="utf-8")
    assert main(["run", str(take), "--quiet"]) == 0
    printed = capsys.readouterr().out
    out = tmp_path / "out"
    assert f"report: {out / 'report.html'}" in printed
    s = json.loads((out / "summary.json").read_text())
    # STEP 1: crops in the files' frame numbers at 120 fps, then exactly half the rate
    assert s["fps"] == 60.0
    assert s["suit"]["frames"] == [130, 270] and s["kimono"]["frames"] == [188, 313]
    # STEP 3: every solved frame within d or flagged; the hidden joints beat copying the suit pose
    ik = s["ik"]
    assert ik["frames"] == 125
    assert ik["visible_within_d_fraction"] + ik["ik_flagged_frames"] / ik["frames"] >= 0.999
    gt = s["ground_truth"]
    assert gt["occluded_mpjpe_mm"] < gt["copy_baseline"]["occluded_mpjpe_mm"]
    # STEP 4: a 30 fps camera sees every second reconstructed frame
    cam = s["cameras"]["front"]
    assert cam["video_frames"] in (62, 63)
    coco = json.loads((out / "cameras" / "front" / "keypoints.json").read_text())
    assert [im["mocap_frame"] for im in coco["images"]][:3] == [188, 190, 192]
    assert np.all(np.diff([im["video_frame"] for im in coco["images"]]) == 1)
