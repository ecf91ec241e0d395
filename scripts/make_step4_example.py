"""Make the STEP 4 example that ships in ``examples/step4`` (the README's ``pnp`` / ``project`` commands).

Everything is made by the project's own code:

* ``suit.npz``, ``reconstruction.npz``: the demo's procedural take pair (``wasou_ik.synthetic.make_pair``,
  seed 3, 120 fps like the shared recordings, 2.5 s), matched and reconstructed by
  ``match_takes`` + ``reconstruct``;
* a studio camera: the intrinsics ``wasou-ik calibrate`` finds on the shared chessboard (so the
  README's ``calibrate`` output is the camera to pose) placed 5 m from the performance;
* ``clicks.csv``: head, wrists, ankles, hip and knees of the suit take at four frames projected
  through that camera, with 0.4 px click noise and one wrong click (``left_wrist`` at frame 180,
  25 px off, which ``pnp`` flags);
* ``frames/frame_<video frame>.png``: the kimono take's video at 60 fps (video frame v shows
  mocap frame 2 v), every sixth frame, drawn as the actor's capsule proxy
  (``wasou_ik.camera.proxy_render``).

Run from the repository root with the shared data beside it::

    python scripts/make_step4_example.py            # rewrites examples/step4
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik import load_rig, match_takes, reconstruct  # noqa: E402
from wasou_ik.camera import load_camera, synthetic_camera  # noqa: E402
from wasou_ik.camera.proxy_render import render_proxy  # noqa: E402
from wasou_ik.camera.self_occlusion import bone_lengths_from_positions, capsule_proxy  # noqa: E402
from wasou_ik.cli import main as cli  # noqa: E402
from wasou_ik.ik import export  # noqa: E402
from wasou_ik.io import save_take  # noqa: E402
from wasou_ik.synthetic import make_pair, performance_centre_mm  # noqa: E402

CLICK_FRAMES = (0, 90, 180, 270)
CLICK_JOINTS = ("head", "right_wrist", "left_wrist", "right_ankle", "left_ankle", "hip", "right_knee", "left_knee")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    ap.add_argument("--out", type=Path, default=ROOT / "examples" / "step4")
    args = ap.parse_args()
    out: Path = args.out
    (out / "frames").mkdir(parents=True, exist_ok=True)
    for old in (out / "frames").glob("*.png"):
        old.unlink()

    with tempfile.TemporaryDirectory() as tmp:
        cam_json = Path(tmp) / "camera.json"
        code = cli(["calibrate", str(args.shared / "chessboard"), "--pattern", "9x6", "--square-mm", "38.6",
                    "--out", str(cam_json)])
        if code != 0:
            return code
        intrinsics = load_camera(cam_json)

    rig = load_rig("paper25")
    pair = make_pair(seed=3, seconds=2.5, mocap_fps=120.0, rig=rig)
    suit, kimono, truth = pair.suit, pair.kimono, pair.kimono_truth
    corr = match_takes(suit, kimono, rig)
    rec = reconstruct(suit, kimono, corr, rig, d_mm=5.0)
    save_take(suit, out / "suit.npz")
    export.write_npz(rec, out / "reconstruction.npz")

    centre = performance_centre_mm(truth)
    look = synthetic_camera(centre, 5000.0, intrinsics.image_size, azimuth_deg=35.0, elevation_deg=12.0)
    camera = intrinsics.with_pose(look.rvec, look.tvec)

    rng = np.random.default_rng(3)
    from wasou_ik.camera.projection import project_points

    rows = []
    for f in CLICK_FRAMES:
        for j in CLICK_JOINTS:
            xy = project_points(suit.joint(j)[f - suit.first_frame], camera).xy + rng.normal(0.0, 0.4, 2)
            if (f, j) == (180, "left_wrist"):
                xy = xy + np.array([25.0, 0.0])
            rows.append((f, j, round(float(xy[0]), 2), round(float(xy[1]), 2)))
    with open(out / "clicks.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "joint", "x", "y"])
        w.writerows(rows)

    proxy = capsule_proxy(rig, bone_lengths_from_positions(rig, truth.joints, truth.positions))
    positions = truth.select(list(rig.joints)).positions
    n_video = truth.n_frames // 2
    for v in range(0, n_video, 6):
        img = render_proxy(positions[2 * v], camera, rig, proxy)
        cv2.imwrite(str(out / "frames" / f"frame_{v:06d}.png"), img)
    sys.stdout.write(f"wrote {out}: suit.npz ({suit.n_frames} frames), reconstruction.npz ({rec.n_frames} frames), "
                     f"clicks.csv ({len(rows)} points), frames/ ({len(range(0, n_video, 6))} images)\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
