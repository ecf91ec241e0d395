"""Cameras from files and video frames from an image folder, in a take file."""

from __future__ import annotations

import json

import cv2
import numpy as np

from wasou_ik.camera.camera_file import save_camera
from wasou_ik.camera.synthetic import synthetic_camera
from wasou_ik.pipeline import run_take


def test_camera_file_images_and_time_offset(tmp_path):
    cam = synthetic_camera(np.array([0.0, 0.0, 1000.0]), 5000.0, (640, 360), fov_deg=60.0, azimuth_deg=90.0)
    save_camera(cam, tmp_path / "cam.json")
    frames = tmp_path / "frames"
    frames.mkdir()
    # a "video" at half the matching rate whose frame numbers start 10 before mocap time 0
    for v in range(10, 60):
        img = np.zeros((360, 640, 3), np.uint8)
        img[:] = (40, 90, 160)
        cv2.imwrite(str(frames / f"{v:06d}.png"), img)
    take = tmp_path / "take.toml"
    take.write_text("""
[synthetic]
seconds = 1.5
[[camera]]
name = "studio"
file = "cam.json"
video_fps = 29.97
offset_frames = 10
images = "frames"
[outputs]
overlays = 2
bvh = false
c3d = false
""", encoding="utf-8")
    res = run_take(take)
    out = res.output
    assert not (out / "reconstruction.bvh").exists() and not (out / "reconstruction.c3d").exists()
    coco = json.loads((out / "cameras/studio/keypoints.json").read_text())
    pairs = [(im["mocap_frame"], im["video_frame"]) for im in coco["images"]]
    assert all(v == m // 2 + 10 and m % 2 == 0 for m, v in pairs)  # 59.94 -> 29.97 exactly 2:1, offset 10
    assert coco["images"][0]["width"] == 640
    saved = json.loads((out / "cameras/studio/camera.json").read_text())
    np.testing.assert_allclose(saved["camera_matrix"], cam.camera_matrix)
    pngs = sorted((out / "cameras/studio/overlays").glob("frame_*.png"))
    assert len(pngs) == 2
    overlay = cv2.imread(str(pngs[0]))
    # drawn over the given video frame: its background colour survives around the skeleton
    assert tuple(int(c) for c in overlay[-5, -5]) == (40, 90, 160)
