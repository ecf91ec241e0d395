"""``wasou-ik match``: STEP 2 alone, the MRF correspondence of a suit take and a kimono take.

::

    wasou-ik match SUIT KIMONO [--rig R] [--map M] [--unit U] [--up-axis A] [--fps F]
                   [--suit-frames a:b] [--kimono-frames a:b]
                   [--solver trws|dp] [--preset default|paper] [--anchor J:S:K ...] [--match-fps F]
                   --out DIR [--force] [--json]

Both takes are read onto the rig, cropped (ranges in each file's own frame numbers, ``a``
inclusive, ``b`` exclusive; without a range a leading T-pose the reader detected is dropped) and
matched on the rig's visible joints present in both, at the matcher's one rate (59.94 fps;
``--match-fps`` picks another). DIR receives ``correspondence.npz``
(``kimono_to_suit`` is the fractional suit frame of every kimono frame, in each take's own frame
numbers and rate), ``summary.json`` and the figures ``match_<joint>.png`` and ``time_map.png``,
all written atomically. ``--json`` prints one JSON object (energy, lower_bound, gap, crossings,
iterations, seconds, ...).
"""

from __future__ import annotations

import argparse
import json

from ..atomic import atomic_dir, claim_output
from ..jsonable import jsonable
from ..errors import InputError
from ._common import add_take_arguments, help_text, read_take


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``match`` subcommand."""
    p = subparsers.add_parser("match", help="STEP 2: match a kimono take to a suit take (MRF, TRW-S + ICM)",
                              description=help_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suit", help="suit take (BVH, C3D, CSV or NPZ)")
    p.add_argument("kimono", help="kimono take")
    add_take_arguments(p)
    p.add_argument("--suit-frames", metavar="A:B", help="crop of the suit take, file frame numbers")
    p.add_argument("--kimono-frames", metavar="A:B", help="crop of the kimono take, file frame numbers")
    p.add_argument("--solver", choices=("trws", "dp"), default="trws", help="default %(default)s")
    p.add_argument("--preset", choices=("default", "paper"), default="default",
                   help="matching weights: default (first-pass time map) or paper (§8.2.1 exactly)")
    p.add_argument("--anchor", action="append", default=[], metavar="JOINT:SUIT:KIMONO",
                   help="pin a known pair (each take's own file frame numbers); repeatable")
    p.add_argument("--match-fps", type=float, default=0.0,
                   help="matching rate; 0 = the matcher's own (59.94 fps, the rate of the paper's weights)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Handler of ``wasou-ik match`` (see the module docstring)."""
    import matching
    from matching.figures import plot_joint, plot_time_map

    from ..steps import match_takes, rig_of, suit_as_matched

    if args.match_fps < 0:
        raise InputError("--match-fps", "fps", f"must be >= 0, got {args.match_fps}")
    inputs = [args.suit, args.kimono, args.rig, args.name_map]
    rig = rig_of(args.rig)
    suit = read_take(args, args.suit, args.suit_frames, "--suit-frames", drop_tpose=True)
    kimono = read_take(args, args.kimono, args.kimono_frames, "--kimono-frames", drop_tpose=True)
    params = matching.MatchParams.preset(args.preset)
    anchors = []
    for text in args.anchor:
        try:
            jn, sf, kf = text.split(":")
            anchors.append(matching.Anchor(jn, int(sf), int(kf)))
        except ValueError:
            raise InputError("--anchor", "--anchor", f"expected JOINT:SUIT:KIMONO, got {text!r}") from None
    claim = claim_output(args.out, inputs=inputs, force=args.force)  # before the matching; held to the end
    corr = match_takes(suit, kimono, rig, params=params, anchors=anchors, solver=args.solver,
                       fps=args.match_fps or None)
    joints = list(corr.joints)
    suit = suit_as_matched(suit, corr, rig)  # its mirror image when the kimono take mirrors it
    suit, kimono = suit.select(joints), kimono.select(joints)
    summary = {
        "suit": str(args.suit), "kimono": str(args.kimono), "joints": list(joints), "fps": corr.match_fps,
        "preset": args.preset, **corr.summary(), "gap": corr.energy.gap, "seconds": corr.seconds,
        "suit_frames": [int(corr.suit_frames[0]), int(corr.suit_frames[-1]) + 1],
        "kimono_frames": [int(corr.kimono_frames[0]), int(corr.kimono_frames[-1]) + 1],
    }
    with atomic_dir(args.out, force=args.force, inputs=inputs, claim=claim) as tmp:
        corr.save(tmp / "correspondence.npz")
        for j, name in enumerate(joints):
            pins = [a.suit_frame for a in anchors if a.joint == name]
            plot_joint(suit.positions[:, j], kimono.positions[:, j], corr, name, tmp / f"match_{name}.png", pinned=pins)
        plot_time_map(corr, tmp / "time_map.png")
        (tmp / "summary.json").write_text(json.dumps(jsonable(summary), indent=2))
    if args.json:
        print(json.dumps(jsonable(summary)))
    else:
        print(f"{corr.summary_line()}; wrote {args.out}")
    return 0
