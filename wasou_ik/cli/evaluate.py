"""``wasou-ik evaluate``: reconstruct hidden joints of a fully measured take and compare with the truth.

::

    wasou-ik evaluate SUIT SECOND [--rig R] [--map M] [--unit U] [--up-axis A] [--fps F]
                      [--suit-frames a:b] [--second-frames a:b]
                      [--d 5] [--mode frame|trajectory] [--cobyla N] [--match-fps F]
                      [--solver trws|dp] [--window 20] [--overlap 6]
                      [--spline-max-frames 60] [--pattern-max-frames 0] [--out DIR [--force]] [--json]

SECOND must carry every rig joint: every joint the kimono hides is removed from it, the takes are
matched on the visible joints, the hidden joints are reconstructed by IK (hard bound ``d`` mm on
the visible joints) and compared with the hidden truth. Frame ranges are the files' own frame
numbers (``a`` inclusive, ``b`` exclusive); without a range a leading T-pose that the reader
detected is cropped. Gaps in the visible joints are filled as in ``wasou-ik run`` (the take file's
``[gaps]`` settings, same names and defaults; both 0 = no filling) and reported in the ``gaps`` block.
``--json`` prints one object with ``occluded_mpjpe_mm``, ``per_joint_mm``,
``visible_max_mm``, ``frames``, ``infeasible_frames``, ``ik_flagged_frames`` (frames the IK flags:
partial, infeasible, not solved), ``match_doubtful_frames`` (solved, but the matching flagged the
reference: ``doubtful_ref``), ``seconds`` (per stage) and ``baselines``
(``copy`` always, ``cobyla`` with ``--cobyla N`` on N evenly spaced frames). ``--out DIR`` also
writes the reconstruction (``reconstruction.npz``, ``.csv``, ``.c3d``, ``.bvh``) and
``evaluation.json``, atomically.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..atomic import atomic_dir, claim_output
from ..errors import InputError
from ._common import add_gap_arguments, add_take_arguments, gap_limits, help_text, read_take



def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` subcommand."""
    p = subparsers.add_parser("evaluate", help="hide the kimono-covered joints of a full take, reconstruct, compare",
                              description=help_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suit", help="suit take (all rig joints)")
    p.add_argument("second", help="second take of the same act, all rig joints (the hidden truth)")
    add_take_arguments(p)
    p.add_argument("--suit-frames", metavar="A:B", help="crop of the suit take, file frame numbers")
    p.add_argument("--second-frames", metavar="A:B", help="crop of the second take, file frame numbers")
    p.add_argument("--d", type=float, default=5.0, help="visible-joint bound in mm (default %(default)s)")
    p.add_argument("--mode", choices=("frame", "trajectory"), default="frame", help="default %(default)s")
    p.add_argument("--cobyla", type=int, default=0, metavar="N", help="also run the paper's COBYLA on N frames")
    p.add_argument("--match-fps", type=float, default=0.0,
                   help="matching rate; 0 = the matcher's own (59.94 fps, the rate of the paper's weights)")
    p.add_argument("--solver", choices=("trws", "dp"), default="trws", help="matching solver (default %(default)s)")
    p.add_argument("--window", type=int, default=20, help="trajectory window in frames (default %(default)s)")
    p.add_argument("--overlap", type=int, default=6, help="trajectory window overlap (default %(default)s)")
    add_gap_arguments(p)
    p.add_argument("--out", help="write the reconstruction and evaluation.json into this folder")
    p.add_argument("--force", action="store_true", help="replace an existing --out folder")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object on stdout")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Handler of ``wasou-ik evaluate`` (see the module docstring)."""
    from ..evaluation import evaluate_pair
    from ..steps import rig_of

    if not args.d > 0:
        raise InputError("--d", "d", f"the visible-joint bound must be a positive number of mm, got {args.d}")
    if args.cobyla < 0:
        raise InputError("--cobyla", "cobyla", f"must be >= 0, got {args.cobyla}")
    if args.window < 3:
        raise InputError("--window", "window", f"must be at least 3 frames, got {args.window}")
    if args.match_fps < 0:
        raise InputError("--match-fps", "fps", f"must be >= 0, got {args.match_fps}")
    gaps = gap_limits(args)
    inputs = [args.suit, args.second, args.rig, args.name_map]
    claim = claim_output(args.out, inputs=inputs, force=args.force) if args.out else None  # before any work
    rig = rig_of(args.rig)
    suit = read_take(args, args.suit, args.suit_frames, "--suit-frames", drop_tpose=True)
    second = read_take(args, args.second, args.second_frames, "--second-frames", drop_tpose=True)
    ev, rec, ctx = evaluate_pair(suit, second, rig, d_mm=args.d, mode=args.mode, cobyla=args.cobyla,
                                 match_fps=args.match_fps or None, solver=args.solver, window=args.window,
                                 overlap=args.overlap, gaps=gaps)
    out = ev.to_dict()
    if args.out:
        from ..ik.export import write_bvh, write_c3d, write_csv, write_npz

        with atomic_dir(args.out, force=args.force, inputs=inputs, claim=claim) as tmp:
            write_npz(rec, tmp / "reconstruction.npz")
            write_csv(rec, tmp / "reconstruction.csv")
            write_c3d(rec, tmp / "reconstruction.c3d")
            write_bvh(rec, ctx.actor, tmp / "reconstruction.bvh")
            (tmp / "evaluation.json").write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(out))
    else:
        b = ev.baselines["copy"]
        print(f"occluded MPJPE {ev.ik.occluded_mpjpe_mm:.1f} mm (copy {b.occluded_mpjpe_mm:.1f} mm, "
              f"ratio {ev.ratio_to_copy:.3f}); visible within d in {100 * ev.ik.within_d_fraction:.2f} % of "
              f"{ev.ik.frames} frames; infeasible {ev.ik.infeasible_frames}; flagged by the IK {ev.ik.ik_flagged_frames}; "
              f"doubtful reference (matching) {ev.ik.match_doubtful_frames}; IK {ev.ik_ms_per_frame_median:.2f} ms/frame")
        for w in ev.warnings:
            print(f"WARNING: {w}")
    return 0
