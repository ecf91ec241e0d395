"""``wasou-ik project``: reconstructed joints → 2D labels (COCO JSON + CSV) and overlays."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError


def run(args: argparse.Namespace) -> int:
    """Validate every input, then write the output folder atomically."""
    from ..atomic import atomic_dir, claim_output
    from ..camera.camera_file import load_camera
    from ..camera.dataset import COCO_FILE
    from ..camera.export import export_labels
    from ..io import load_motion
    from ..camera.timesync import TimeSync
    from ..rig import load_rig

    inputs = [args.reconstruction, args.camera, args.rig, args.images, args.video, args.suit, args.measured]
    claim = claim_output(args.out, inputs=inputs, force=args.force)  # before any work
    camera = load_camera(args.camera)
    if not camera.is_posed:
        raise InputError(args.camera, "rvec", "camera has no extrinsics; run `wasou-ik pnp` first")
    motion = load_motion(args.reconstruction)
    rig = load_rig(args.rig)
    mocap_fps = args.mocap_fps if args.mocap_fps is not None else motion.fps
    if args.mocap_fps is not None and abs(args.mocap_fps - motion.fps) > 0.006:
        raise InputError(args.reconstruction, "fps", f"file says {motion.fps:g} fps but --mocap-fps is {args.mocap_fps:g}")
    video_fps = args.video_fps if args.video_fps is not None else mocap_fps
    sync = TimeSync.from_fps(mocap_fps, video_fps, args.offset)
    if args.images is not None and args.video is not None:
        raise InputError("--images/--video", "frames", "give one source of video frames, not both")
    if args.images is not None and not args.images.is_dir():
        raise InputError(args.images, "images", "folder not found")
    if args.video is not None and not args.video.is_file():
        raise InputError(args.video, "video", "file not found")
    suit = load_motion(args.suit) if args.suit else None
    measured = load_motion(args.measured) if args.measured else None
    with atomic_dir(args.out, force=args.force, inputs=inputs, claim=claim) as tmp:
        res = export_labels(motion, camera, rig, sync, tmp, images=args.images, video=args.video,
                            suit=suit, measured=measured, hidden_visibility=args.hidden_visibility)
    v = res.labels.v
    sys.stdout.write(f"{len(res.labels.video_frames)} video frames labelled "
                     f"(mocap {float(sync.mocap_rate):.4f} fps -> video {float(sync.video_rate):.4f} fps, "
                     f"offset {sync.offset}); keypoints v=2: {int((v == 2).sum())}, v=1: {int((v == 1).sum())}, "
                     f"v=0: {int((v == 0).sum())}; {len(res.coco['annotations'])} annotations; "
                     f"{len(res.overlays)} overlays\n")
    sys.stdout.write(f"wrote {args.out}/: {COCO_FILE}, labels.csv, labels_3d.json/.npz, coco17/, h36m17/, "
                     "keypoint_meta.json" + (", overlays/" if res.overlays else "") + "\n")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``project`` to the ``wasou-ik`` command line."""
    p = subparsers.add_parser("project", help="project reconstructed joints: COCO keypoints, CSV, overlays",
                              description="Project every reconstructed joint of every frame that has a video frame "
                                          "through a posed camera (with distortion); write COCO keypoints "
                                          "(keypoints.json; with --images one image per existing frame file), "
                                          "camera-frame 3D labels (labels_3d.json/.npz), the COCO-17 and "
                                          "Human3.6M-17 sets (coco17/, h36m17/), keypoint metadata "
                                          "(keypoint_meta.json), a per-frame CSV (labels.csv) and, given frames, "
                                          "Fig. 9 style overlays (overlays/*.png).")
    p.add_argument("reconstruction", type=Path, metavar="RECONSTRUCTION.npz")
    p.add_argument("--camera", required=True, type=Path, help="posed camera JSON (from `wasou-ik pnp`)")
    p.add_argument("--out", required=True, type=Path, help="output folder (must not exist unless --force)")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--rig", default=None, help="rig name or .toml (default paper25)")
    p.add_argument("--mocap-fps", type=float, default=None, help="mocap rate (default: the file's fps)")
    p.add_argument("--video-fps", type=float, default=None, help="video rate (default: the mocap rate)")
    p.add_argument("--offset", type=int, default=0, help="video frame number at which mocap frame 0 is shown")
    p.add_argument("--images", type=Path, default=None, help="folder of video frames (frame number in the name)")
    p.add_argument("--video", type=Path, default=None, help="the video itself, read in order")
    p.add_argument("--suit", type=Path, default=None, help="aligned suit take NPZ for the green layer")
    p.add_argument("--measured", type=Path, default=None, help="kimono take NPZ for the blue layer (visible joints)")
    p.add_argument("--hidden-visibility", type=int, choices=(1, 2), default=1,
                   help="COCO flag for joints hidden under the kimono (default 1: labelled, not visible)")
    p.set_defaults(handler=run)
