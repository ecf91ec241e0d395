"""``wasou-ik match`` end to end on a real BVH suit take and a warped kimono take with a known map."""

import json
import subprocess
import sys

import numpy as np
import pytest

from matching import Correspondence
from matching.warp import smooth_warp, warp_take
from matching_data import RATE, VISIBLE, real_visible


@pytest.fixture(scope="module")
def case(shared_data, tmp_path_factory):
    from wasou_ik.io import save_take
    from wasou_ik.take import Take

    bvh = shared_data / "cmu_131" / "131_01.bvh"
    suit = real_visible(str(bvh), 130, 400)  # = file frames 260:800 at 120 fps, resampled
    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, phase=0.5)
    kim = warp_take(suit, w, noise_mm=2.0, drop=0.1, rng=np.random.default_rng(5)) + np.array([500.0, 300.0, 0.0])
    d = tmp_path_factory.mktemp("cli")
    kfile = save_take(Take(VISIBLE, kim, RATE, first_frame=7, rig="paper25"), d / "kimono.npz")
    return bvh, kfile, w, d


def test_cli_writes_correspondence_and_figures(case):
    bvh, kfile, w, d = case
    out = d / "out"
    r = subprocess.run([sys.executable, "-m", "wasou_ik", "match", str(bvh), str(kfile), "--suit-frames", "260:800",
                        "--solver", "dp", "--out", str(out), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    for key in ("energy", "lower_bound", "crossings", "iterations", "seconds", "yaw_deg", "offset_mm", "flags",
                "match_fps", "confidence_median"):
        assert key in summary
    assert abs(summary["yaw_deg"]) < 1.0 and summary["flags"]["count"] == 0 and summary["confidence_median"] > 0.5
    assert summary["fps"] == pytest.approx(RATE)
    # the correspondence speaks each take's own frames: the suit's at 120 fps, the kimono's at RATE
    assert summary["suit_frames"] == [260, 800] and summary["kimono_frames"] == [7, 7 + len(w)]
    corr = Correspondence.load(out / "correspondence.npz")
    to_file = 120.0 / RATE  # suit frames at RATE -> the file's 120 fps frames
    err = np.abs(corr.kimono_to_suit - (w + 130) * to_file) / to_file  # in frames at RATE
    assert np.median(err) <= 0.5 and np.mean(err <= 2) >= 0.99
    assert np.allclose(corr.offset_mm, [500.0, 300.0, 0.0], atol=3.0)
    for name in VISIBLE:
        assert (out / f"match_{name}.png").stat().st_size > 10_000
    assert (out / "time_map.png").is_file() and (out / "summary.json").is_file()
    # existing output is refused without --force, and left untouched
    r2 = subprocess.run([sys.executable, "-m", "wasou_ik", "match", str(bvh), str(kfile), "--suit-frames", "260:800",
                         "--solver", "dp", "--out", str(out)], capture_output=True, text=True)
    assert r2.returncode == 2 and "already exists" in r2.stderr


def test_cli_anchor_pins_and_bad_anchor(case):
    bvh, kfile, w, d = case
    out = d / "pinned"
    truth = int(np.argmin(np.abs(w + 130 - 200)))  # kimono index showing suit frame 200 at RATE
    # anchors are in each take's own frame numbers: suit frame 200 at RATE is file frame 400 at 120 fps
    args = [sys.executable, "-m", "wasou_ik", "match", str(bvh), str(kfile), "--suit-frames", "260:800",
            "--solver", "dp", "--out", str(out), "--anchor", f"head:400:{truth + 7 + 2}"]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    corr = Correspondence.load(out / "correspondence.npz")
    assert corr.labels[0, 400 - 260] == truth + 7 + 2
    bad = subprocess.run(args[:-1] + ["head:two:3"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--anchor: expected JOINT:SUIT:KIMONO" in bad.stderr
