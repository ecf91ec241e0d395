"""``wasou-ik convert FILE OUT.npz|OUT.csv [take options] [--frames a:b] [--resample F]``.

Writes the take on its rig (millimetres, Z up) as NPZ (keys ``joints``, ``positions``, ``fps``,
``valid`` + extras, see :mod:`wasou_ik.io.npz_format`) or CSV (:mod:`wasou_ik.io.csv_format`).
``--frames a:b`` keeps source frames ``a <= frame < b`` (either side may be empty);
``--resample F`` resamples to ``F`` frames per second (:meth:`wasou_ik.take.Take.resample`). The
output appears whole or not at all.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from ..atomic import check_output
from ..errors import InputError
from ..io import WRITERS, save_take
from ._common import add_take_arguments, help_text, read_take

log = logging.getLogger(__name__)


def run(args: argparse.Namespace) -> int:
    """Handler of ``wasou-ik convert``."""
    out = Path(args.out)
    if out.suffix.lower() not in WRITERS:
        raise InputError(out, "output", f"must end in {' or '.join(sorted(WRITERS))}")
    check_output(out, inputs=[args.file, args.rig, args.name_map], force=True, folder=False)
    take = read_take(args, frames=args.frames, option="--frames")
    if args.resample is not None:
        if not args.resample > 0:
            raise InputError("--resample", "fps", f"must be > 0, got {args.resample}")
        take = take.resample(args.resample)
    save_take(take, out)
    print(f"wrote {out}: {take.n_frames} frames (first {take.first_frame}) x {take.n_joints} joints at {take.fps:g} fps, "
          f"rig {take.rig or 'none'}, mm, Z up")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``convert`` subcommand."""
    p = subparsers.add_parser("convert", help="write a take on its rig as NPZ or CSV",
                              description=help_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="a .bvh, .c3d, .csv or .npz take")
    p.add_argument("out", help="output .npz or .csv")
    add_take_arguments(p)
    p.add_argument("--frames", default=None, help="source frame range a:b to keep (b exclusive)")
    p.add_argument("--resample", type=float, default=None, metavar="FPS", help="resample the output to this frame rate")
    p.set_defaults(handler=run)
