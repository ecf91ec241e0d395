"""``wasou-ik calibrate``: camera intrinsics and distortion from chessboard images or videos."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from ..errors import InputError

log = logging.getLogger(__name__)

VIDEO_SUFFIXES = {".mp4", ".avi", ".mov", ".mkv", ".m4v", ".mpg", ".mpeg", ".mts", ".m2ts", ".webm", ".wmv"}


def parse_pattern(text: str) -> tuple[int, int]:
    """``"9x6"`` → ``(9, 6)`` inner corners (columns × rows)."""
    try:
        cols, rows = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError("--pattern", "pattern", f"must be COLUMNSxROWS of inner corners like 9x6, got {text!r}") from None
    if cols < 2 or rows < 2:
        raise InputError("--pattern", "pattern", f"needs at least 2x2 inner corners, got {text!r}")
    return cols, rows


def expand_inputs(paths: list[str]) -> tuple[list[Path], list[Path]]:
    """Split the arguments into image files and video files; folders contribute their images."""
    from ..camera.export import IMAGE_SUFFIXES

    images: list[Path] = []
    videos: list[Path] = []
    for arg in paths:
        p = Path(arg)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
            if not found:
                raise InputError(p, "images", "folder holds no images")
            images += found
        elif not p.exists():
            raise InputError(p, "input", "file not found")
        elif p.suffix.lower() in VIDEO_SUFFIXES:
            videos.append(p)
        else:
            images.append(p)
    return images, videos


def run(args: argparse.Namespace) -> int:
    """Detect, calibrate, print the per-image report, write the camera file."""
    from ..camera.calibration import BoardView, calibrate_views, detect_views, read_image
    from ..camera.camera_file import save_camera
    from ..camera.video_frames import sample_video

    pattern = parse_pattern(args.pattern)
    if not args.square_mm > 0:
        raise InputError("--square-mm", "square_mm", f"must be positive, got {args.square_mm}")
    images, videos = expand_inputs(args.inputs)
    views = detect_views(((p.name, read_image(p)) for p in images), pattern)
    for video in videos:
        sample = sample_video(video, pattern, count=args.video_count, step=args.video_step)
        log.info("%s: scanned %d frames, board in %d, chose %d", video, sample.scanned, len(sample.found), len(sample.views))
        if not sample.views:
            views.append(BoardView(name=video.name, image_size=(0, 0), corners=None))
        for v in sample.views:
            if views and v.image_size != views[0].image_size:
                raise InputError(video, "image_size", f"{v.image_size[0]}x{v.image_size[1]} differs from "
                                 f"{views[0].name} ({views[0].image_size[0]}x{views[0].image_size[1]})")
            views.append(v)
    result = calibrate_views(views, pattern, args.square_mm, source=" ".join(args.inputs[:3]) or "calibrate",
                             min_views=args.min_views)
    save_camera(result.camera, args.out)
    k = result.camera.camera_matrix
    out = sys.stdout
    out.write(f"{'image':<32} rms_px\n")
    for name in result.used:
        out.write(f"{name:<32} {result.per_image_rms[name]:.4f}\n")
    for name in result.not_found:
        out.write(f"{name:<32} board not found\n")
    out.write(f"overall RMS {result.rms:.4f} px over {len(result.used)} views "
              f"({len(result.not_found)} without board)\n")
    out.write(f"fx {k[0, 0]:.3f}  fy {k[1, 1]:.3f}  cx {k[0, 2]:.3f}  cy {k[1, 2]:.3f}  "
              f"dist {' '.join(f'{d:.6g}' for d in result.camera.dist_coeffs)}\n")
    out.write(f"wrote {args.out}\n")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``calibrate`` to the ``wasou-ik`` command line."""
    p = subparsers.add_parser("calibrate", help="camera intrinsics + distortion from chessboard images/videos",
                              description="Detect a chessboard (sub-pixel corners) in images, folders of images "
                                          "or videos, run OpenCV calibrateCamera, report the RMS reprojection error "
                                          "per image and overall, and write camera.json.")
    p.add_argument("inputs", nargs="+", metavar="IMAGES_OR_VIDEO", help="image files, folders of images, or videos")
    p.add_argument("--pattern", default="9x6", help="inner corners COLUMNSxROWS (default 9x6)")
    p.add_argument("--square-mm", type=float, default=38.6, help="square side in mm (default 38.6, the paper's board)")
    p.add_argument("--out", required=True, type=Path, help="camera JSON to write")
    p.add_argument("--min-views", type=int, default=3, help="fewest views with a board (default 3)")
    p.add_argument("--video-step", type=int, default=5, help="scan every Nth video frame (default 5)")
    p.add_argument("--video-count", type=int, default=20, help="views to choose per video (default 20)")
    p.set_defaults(handler=run)
