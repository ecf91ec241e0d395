"""One image-naming rule: frames named ``img_0010.png`` (the last number is the video frame) give
COCO ``file_name``s that exist, and the overlays are drawn on those images."""

from __future__ import annotations

import json

import cv2
import numpy as np

from wasou_ik.config import parse_config
from wasou_ik.pipeline import run_take

COLOUR = (40, 160, 220)  # BGR of every provided frame


def test_run_with_img_names_uses_the_files(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    img = np.zeros((48, 64, 3), np.uint8)
    img[:] = COLOUR
    for v in range(0, 200):
        cv2.imwrite(str(frames / f"img_{v:04d}.png"), img)
    cfg = parse_config({"output": str(tmp_path / "out"), "synthetic": {"seed": 3, "seconds": 1.2},
                        "outputs": {"bvh": False, "c3d": False, "csv": False, "overlays": 2},
                        "camera": [{"name": "c", "synthetic": True, "image_size": [64, 48], "images": "frames"}]},
                       source=str(tmp_path / "take.toml"), base=tmp_path)
    res = run_take(cfg)
    cdir = res.output / "cameras" / "c"
    coco = json.loads((cdir / "keypoints.json").read_text())
    names = [im["file_name"] for im in coco["images"]]
    assert names and all(n.startswith("img_") for n in names)
    assert all((frames / n).is_file() for n in names)
    assert names[0] == f"img_{coco['images'][0]['video_frame']:04d}.png"
    overlays = sorted((cdir / "overlays").glob("*.png"))
    assert len(overlays) == 2
    for p in overlays:
        o = cv2.imread(str(p))
        assert tuple(int(c) for c in o[1, 1]) == COLOUR, p.name  # the frame's own pixels, not the grey canvas
