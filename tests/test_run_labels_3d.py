"""`wasou-ik run examples/cmu_131_camera.toml`: every camera's 3D labels reproduce its COCO 2D
keypoints through its own K and dist, and its R, t map the world joints onto the camera ones."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from wasou_ik.pipeline import run_take

from conftest import REPO_ROOT


@pytest.fixture(scope="module")
def camera_run(shared_data: Path, tmp_path_factory: pytest.TempPathFactory):
    return run_take(REPO_ROOT / "examples" / "cmu_131_camera.toml", output=tmp_path_factory.mktemp("run") / "out")


def test_every_camera_labels_3d_reproject_within_half_a_pixel(camera_run) -> None:
    cams = sorted((camera_run.output / "cameras").iterdir())
    assert [c.name for c in cams] == ["front", "side"]
    for cdir in cams:
        for sub in (cdir, cdir / "coco17", cdir / "h36m17"):
            coco = json.loads((sub / "keypoints.json").read_text())
            lab = json.loads((sub / "labels_3d.json").read_text())
            images = {im["id"]: im for im in coco["images"]}
            # one annotation per existing image
            assert len(coco["annotations"]) == len(images) > 0
            assert all((cdir / "frames" / im["file_name"]).is_file() for im in images.values())
            kp = {a["image_id"]: np.array(a["keypoints"], float).reshape(-1, 3) for a in coco["annotations"]}
            cam_of = {im["id"]: im["camera"] for im in lab["images"]}
            px, mm, n = 0.0, 0.0, 0
            for a in lab["annotations"]:
                c = cam_of[a["image_id"]]
                K, dist, R, t = (np.array(c[k], float) for k in ("K", "dist", "R", "t"))
                k2 = kp[a["image_id"]]
                on = k2[:, 2] > 0
                xc = np.array([p if p is not None else [np.nan] * 3 for p in a["keypoints_3d_cam"]], float)
                xw = np.array([p if p is not None else [np.nan] * 3 for p in a["keypoints_3d_world"]], float)
                uv = cv2.projectPoints(xc[on], np.zeros(3), np.zeros(3), K, dist)[0].reshape(-1, 2)
                px = max(px, float(np.abs(uv - k2[on, :2]).max()))
                ok = np.isfinite(xw).all(axis=1)
                mm = max(mm, float(np.abs(xw[ok] @ R.T + t - xc[ok]).max()))
                n += int(on.sum())
                assert [c["width"], c["height"]] == [images[a["image_id"]]["width"], images[a["image_id"]]["height"]]
            assert n > 1000 and px < 0.5 and mm < 0.01, (sub, n, px, mm)


def test_review_layers_are_in_the_reconstruction(camera_run) -> None:
    z = np.load(camera_run.output / "reconstruction.npz")
    for key in ("suit_positions", "measured_positions", "truth_positions"):
        assert z[key].shape == z["positions"].shape
    # the truth's visible joints are the measured ones
    vis = [list(z["joints"]).index(j) for j in z["visible_joints"]]
    np.testing.assert_allclose(z["truth_positions"][:, vis], z["measured_positions"][:, vis])
