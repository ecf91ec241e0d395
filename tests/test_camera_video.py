"""Choosing calibration frames from a video: sharp, one per distinct view, calibration still right.

The video is made here from the 13 real OpenCV chessboard images: each image is shown for four
frames — a blank frame (board out of view), the image, a motion-blurred copy (15 px horizontal
box blur, the board still detectable), the image again — so the known answer is: frames
``4 i + 2`` (blurred) are never chosen, and 13 requested frames are 13 different images.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from wasou_ik.camera.calibration import calibrate_views
from wasou_ik.camera.video_frames import farthest_point_order, sample_video, sharp_frames
from wasou_ik.errors import InputError


@pytest.fixture(scope="module")
def board_video(shared_data: Path, tmp_path_factory) -> Path:
    ref = json.loads((shared_data / "chessboard" / "reference.json").read_text())
    path = tmp_path_factory.mktemp("video") / "board.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (640, 480))
    assert writer.isOpened()
    blur = np.full((1, 15), 1 / 15)
    for name in ref["images"]:
        img = cv2.imread(str(shared_data / "chessboard" / name))
        for frame in (np.full_like(img, 128), img, cv2.filter2D(img, -1, blur), img):
            writer.write(frame)
    writer.release()
    return path


def test_blurred_frames_are_never_chosen_and_views_are_distinct(board_video, shared_data):
    sample = sample_video(board_video, pattern=(9, 6), count=13, step=1, window=2)
    assert sample.scanned == 52
    assert len(sample.frames) == 13
    assert all(f % 4 in (1, 3) for f in sample.frames), sample.frames
    assert sorted(f // 4 for f in sample.frames) == list(range(13))
    # the blurred copies were detected but judged blurred: sharpness well below their neighbours
    for i in range(13):
        if 4 * i + 2 in sample.sharpness:
            assert sample.sharpness[4 * i + 2] < 0.5 * sample.sharpness[4 * i + 1]
    ref = json.loads((shared_data / "chessboard" / "reference.json").read_text())["published_reference"]
    res = calibrate_views(sample.views, (9, 6), 38.6)
    # MJPEG re-encoding adds a little corner noise: RMS within 0.01 px, K within 0.5 px
    assert abs(res.rms - ref["rms"]) < 0.01
    np.testing.assert_allclose(res.camera.camera_matrix, ref["camera_matrix"], atol=0.5)
    assert res.used[0].startswith("board.avi#")


def test_step_scans_every_nth_frame(board_video):
    sample = sample_video(board_video, count=3, step=4, window=8)
    assert sample.scanned == 13  # frames 0, 4, 8, ... are the blank ones
    assert sample.frames == () and sample.found == ()


def test_farthest_point_order_known_answer():
    pts = np.array([[0.0, 0.0], [0.1, 0.0], [10.0, 0.0], [5.0, 0.1], [0.0, 6.0]])
    # from 0: farthest is 2 (10); then the point farthest from {0, 2}: 4 (6.0 away from 0); then 3
    assert farthest_point_order(pts, 0, 4) == [0, 2, 4, 3]
    assert farthest_point_order(pts[[0, 0, 0]], 0, 3) == [0]  # duplicates add nothing


def test_sharp_frames_compares_with_neighbours_only():
    s = {0: 100.0, 1: 40.0, 2: 100.0, 10: 30.0, 11: 29.0}
    assert sharp_frames(s, window=1, ratio=0.5) == [0, 2, 10, 11]


def test_unreadable_video_is_input_error(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"\x00" * 100)
    with pytest.raises(InputError, match="bad.mp4"):
        sample_video(bad)
