"""Benchmark: projecting a whole reconstruction at once vs frame by frame.

``project_points`` sends all ``F × J`` points of a take through one ``cv2.projectPoints`` call
(plus vectorised depth / image / field-of-view tests). The baseline, measured in the same run, is
the obvious loop: one ``cv2.projectPoints`` call per frame plus the same visibility tests per
frame. Both must agree to 1e-9 px. Prints medians of ``--repeat`` runs and their ratio.

    python scripts/bench_camera_projection.py [--frames 20000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2
import numpy as np

from wasou_ik.camera import project_points, synthetic_camera


def baseline(points: np.ndarray, cam) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame projection with the same visibility rule (in front, inside the image)."""
    w, h = cam.image_size
    R = cam.rotation
    xy = np.full(points.shape[:2] + (2,), np.nan)
    vis = np.zeros(points.shape[:2], bool)
    for f in range(points.shape[0]):
        p = points[f]
        z = (p @ R.T + cam.tvec)[:, 2]
        uv = cv2.projectPoints(p.reshape(-1, 1, 3), cam.rvec, cam.tvec, cam.camera_matrix, cam.dist_coeffs)[0].reshape(-1, 2)
        front = z > 0
        xy[f, front] = uv[front]
        vis[f] = front & (uv[:, 0] >= -0.5) & (uv[:, 0] < w - 0.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] < h - 0.5)
    return xy, vis


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    walk = np.cumsum(rng.normal(0, 2.0, (args.frames, 1, 3)), axis=0)
    pts = walk + rng.normal(0, 300.0, (1, 25, 3)) + [0, 0, 1000.0]
    cam = synthetic_camera(pts.reshape(-1, 3).mean(axis=0), 5000.0, (1920, 1080), 60.0,
                           dist_coeffs=[-0.12, 0.06, 0.0005, -0.0003, 0.0])
    t_lib, t_base = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        p = project_points(pts, cam)
        t_lib.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        bxy, bvis = baseline(pts, cam)
        t_base.append(time.perf_counter() - t0)
    np.testing.assert_allclose(p.xy, bxy, atol=1e-9)
    assert np.array_equal(p.visible, bvis), "visibility differs"
    ml, mb = statistics.median(t_lib), statistics.median(t_base)
    n = pts.shape[0] * pts.shape[1]
    print(f"points: {args.frames} frames x 25 joints = {n}, visible {p.visible.mean():.3f}")
    print(f"{'method':<28} {'median s':>10} {'Mpoints/s':>10}")
    print(f"{'project_points (one call)':<28} {ml:>10.4f} {n / ml / 1e6:>10.2f}")
    print(f"{'per-frame loop (baseline)':<28} {mb:>10.4f} {n / mb / 1e6:>10.2f}")
    print(f"speed-up (baseline / project_points): {mb / ml:.1f}x")


if __name__ == "__main__":
    main()
