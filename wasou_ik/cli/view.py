"""``wasou-ik view OUT_DIR``: a rerun recording (.rrd) of a run for 3D review."""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

from ..errors import InputError


def run(args: argparse.Namespace) -> int:
    """Write the recording; with ``--open`` start the rerun viewer on it."""
    try:
        import rerun  # noqa: F401
    except ModuleNotFoundError:
        raise InputError("wasou-ik view", "rerun-sdk", "not installed: pip install 'wasou-ik[view]'") from None
    from ..atomic import atomic_file
    from ..rig import load_rig
    from ..viewer import write_recording

    target = args.out if args.out is not None else args.out_dir / "review.rrd"
    if not args.out_dir.is_dir():
        raise InputError(args.out_dir, "OUT_DIR", "folder not found")
    with atomic_file(target) as tmp:
        res = write_recording(args.out_dir, tmp, rig=None if args.rig is None else load_rig(args.rig))
    sys.stdout.write(f"wrote {target}: {res.frames} frames, {len(res.entities)} entities "
                     f"({', '.join(sorted({e.split('/')[1] if e.count('/') else e for e in res.entities}))})\n")
    if args.open:
        exe = shutil.which("rerun")
        if exe is None:
            raise InputError("--open", "rerun", "the rerun viewer is not on PATH (it comes with rerun-sdk)")
        subprocess.Popen([exe, str(target)])
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``view`` to the ``wasou-ik`` command line."""
    p = subparsers.add_parser("view", help="3D review of a run: a rerun recording (.rrd)",
                              description="Write a rerun recording of a `wasou-ik run` output folder: on one "
                                          "timeline the matched suit pose, the reconstruction (coloured by sigma when "
                                          "present), the visible targets, the ground truth when present, the cameras "
                                          "with their images and 2D labels, and the flagged frames.")
    p.add_argument("out_dir", type=Path, metavar="OUT_DIR", help="output folder of `wasou-ik run`")
    p.add_argument("--out", type=Path, default=None, help="recording to write (default OUT_DIR/review.rrd)")
    p.add_argument("--rig", default=None, help="rig name or .toml (default paper25)")
    p.add_argument("--open", action="store_true", help="open the recording in the rerun viewer")
    p.set_defaults(handler=run)
