"""``wasou-ik pnp``: camera extrinsics from a take's 3D joints and clicked 2D points."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from ..errors import InputError

log = logging.getLogger(__name__)


def run(args: argparse.Namespace) -> int:
    """Read take, points and camera; solve; print the per-point table; write the posed camera."""
    from ..camera.camera_file import load_camera, save_camera
    from ..camera.extrinsics import solve_extrinsics
    from ..io import load_motion
    from ..camera.points_file import load_points, validate_points

    camera = load_camera(args.camera)
    motion = load_motion(args.take, rig=args.rig)
    points = load_points(args.points)
    if args.rig:
        from ..rig import load_rig

        rig = load_rig(args.rig)
        off_rig = sorted({j for j in points.joints if j not in rig.joints})
        if off_rig:
            raise InputError(points.source, "joint", f"joint(s) {', '.join(map(repr, off_rig))} are not on rig {rig.name}")
    if not args.threshold_px > 0:
        raise InputError("--threshold-px", "threshold_px", f"must be positive, got {args.threshold_px}")
    xyz = validate_points(points, motion.joints, motion.frames, motion.positions, take_source=str(args.take))
    res = solve_extrinsics(xyz, points.xy, camera, threshold_px=args.threshold_px, source=points.source)
    save_camera(res.camera, args.out)
    out = sys.stdout
    out.write(f"{'#':>4} {'frame':>7} {'joint':<20} {'x':>9} {'y':>9} {'error_px':>9}\n")
    for i, (f, j, (x, y), e, bad) in enumerate(zip(points.frames, points.joints, points.xy, res.errors_px, res.outliers)):
        flag = "  <- wrong click?" if bad else ""
        out.write(f"{i:>4} {int(f):>7} {j:<20} {x:>9.2f} {y:>9.2f} {e:>9.2f}{flag}\n")
    c = res.camera.centre_mm
    out.write(f"inlier RMS {res.rms_px:.3f} px over {int((~res.outliers).sum())} of {len(points)} points; "
              f"{int(res.outliers.sum())} flagged (error > {res.threshold_px:g} px)\n")
    out.write(f"camera centre (mm) {c[0]:.1f} {c[1]:.1f} {c[2]:.1f}\n")
    out.write(f"wrote {args.out}\n")
    if res.outliers.any():
        log.warning("%d point(s) flagged as wrong clicks: %s", int(res.outliers.sum()),
                    ", ".join(points.labels()[i] for i in res.outlier_indices))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``pnp`` to the ``wasou-ik`` command line."""
    p = subparsers.add_parser("pnp", help="camera extrinsics from a take's 3D joints and clicked 2D points",
                              description="Pose a calibrated camera from 3D joint positions of a take at given "
                                          "frames and their clicked image positions (CSV/JSON frame,joint,x,y): "
                                          "RANSAC PnP + Levenberg-Marquardt; prints the reprojection error per "
                                          "point and flags wrong clicks.")
    p.add_argument("take", type=Path, metavar="TAKE", help="take: .npz, or .bvh/.c3d/.csv read onto --rig by wasou_ik.io")
    p.add_argument("points", type=Path, metavar="POINTS", help="clicked points, CSV or JSON: frame, joint, x, y")
    p.add_argument("--camera", required=True, type=Path, help="camera JSON from `wasou-ik calibrate`")
    p.add_argument("--out", required=True, type=Path, help="posed camera JSON to write")
    p.add_argument("--rig", default=None, help="rig (name or .toml) to read a BVH/C3D take onto and to check the clicked joints against")
    p.add_argument("--threshold-px", type=float, default=4.0, help="inlier threshold in px (default 4)")
    p.set_defaults(handler=run)
