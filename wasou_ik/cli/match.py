"""``wasou-ik match``: STEP 2 alone, the MRF correspondence of a suit take and a kimono take.

::

    wasou-ik match SUIT KIMONO [--rig paper25] [--suit-frames a:b] [--kimono-frames a:b]
                   [--solver trws|dp] [--preset default|paper] [--anchor J:S:K ...] [--fps F]
                   --out DIR [--force] [--json]

Both takes are read onto the rig, cropped (ranges in each file's own frame numbers, ``a``
inclusive, ``b`` exclusive), brought to one rate (the faster take is resampled with
``Take.resample``; ``--fps`` picks the rate) and matched on the rig's visible joints present in
both. ``DIR`` receives ``correspondence.npz`` (:meth:`matching.Correspondence.save`;
``kimono_to_suit`` is the fractional suit frame of every kimono frame, frame numbers at the
matching rate), ``summary.json`` and the figures ``match_<joint>.png`` and ``time_map.png``,
all written atomically. ``--json`` prints one JSON object (energy, lower_bound, gap, crossings,
iterations, seconds, ...).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..atomic import atomic_dir, claim_output
from ..errors import InputError
from ..rig import DEFAULT_RIG, load_rig
from ..take import Take, exact_rate
from ._common import existing_file, parse_frame_range


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``match`` subcommand."""
    p = subparsers.add_parser("match", help="STEP 2: match a kimono take to a suit take (MRF, TRW-S + ICM)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suit", help="suit take (BVH, C3D, CSV or NPZ)")
    p.add_argument("kimono", help="kimono take")
    p.add_argument("--rig", default=DEFAULT_RIG, help="rig name or TOML file (default %(default)s)")
    p.add_argument("--suit-frames", metavar="A:B", help="crop of the suit take, file frame numbers")
    p.add_argument("--kimono-frames", metavar="A:B", help="crop of the kimono take, file frame numbers")
    p.add_argument("--solver", choices=("trws", "dp"), default="trws", help="default %(default)s")
    p.add_argument("--preset", choices=("default", "paper"), default="default",
                   help="matching weights: default (first-pass time map) or paper (§8.2.1 exactly)")
    p.add_argument("--anchor", action="append", default=[], metavar="JOINT:SUIT:KIMONO",
                   help="pin a known pair (file frame numbers at the matching rate); repeatable")
    p.add_argument("--fps", type=float, default=0.0, help="matching rate; 0 = the lower of the takes' rates")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(handler=run)


def _load(path: str, rig: object) -> Take:
    """Read a take onto ``rig``; an NPZ/CSV take that carries only some rig joints is read as stored."""
    from ..errors import RigMismatchError
    from ..io import load_take

    p = existing_file(path)
    try:
        return load_take(p, rig=rig)
    except RigMismatchError:
        if p.suffix.lower() in (".npz", ".csv"):
            return load_take(p)
        raise


def run(args: argparse.Namespace) -> int:
    """Handler of ``wasou-ik match`` (see the module docstring)."""
    import matching
    from matching.figures import plot_joint, plot_time_map

    inputs = [args.suit, args.kimono, args.rig]
    rig = load_rig(args.rig)
    suit = _load(args.suit, rig)
    kimono = _load(args.kimono, rig)
    joints = [j for j in rig.visible if j in suit.joints and j in kimono.joints]
    if not joints:
        raise InputError(args.kimono, "joints",
                         f"no visible joint of rig {rig.name} ({', '.join(rig.visible)}) is in both takes")
    suit = suit.select(joints).crop(*(parse_frame_range(args.suit_frames, "--suit-frames") or ()))
    kimono = kimono.select(joints).crop(*(parse_frame_range(args.kimono_frames, "--kimono-frames") or ()))
    if args.fps < 0:
        raise InputError("--fps", "--fps", f"must be >= 0, got {args.fps}")
    rate = float(exact_rate(args.fps)) if args.fps > 0 else min(suit.fps, kimono.fps)
    if abs(float(exact_rate(suit.fps)) - rate) > 1e-9:
        suit = suit.resample(rate)
    if abs(float(exact_rate(kimono.fps)) - rate) > 1e-9:
        kimono = kimono.resample(rate)
    params = matching.MatchParams.preset(args.preset)
    anchors = []
    for text in args.anchor:
        try:
            jn, sf, kf = text.split(":")
            anchors.append(matching.Anchor(jn, int(sf), int(kf)))
        except ValueError:
            raise InputError("--anchor", "--anchor", f"expected JOINT:SUIT:KIMONO, got {text!r}") from None
    claim = claim_output(args.out, inputs=inputs, force=args.force)  # before the matching; held to the end
    try:
        corr = matching.match(suit.positions, kimono.positions, joints=tuple(joints), fps=rate,
                              suit_first_frame=suit.first_frame, kimono_first_frame=kimono.first_frame,
                              params=params, anchors=anchors, solver=args.solver)
    except matching.MatchingInputError as exc:
        src = {"suit": args.suit, "kimono": args.kimono}.get(exc.source, exc.source)
        raise InputError(src, exc.field, exc.problem) from None
    summary = {
        "suit": str(args.suit), "kimono": str(args.kimono), "joints": list(joints), "fps": rate,
        "solver": corr.solver, "preset": args.preset, "energy": corr.energy, "lower_bound": corr.lower_bound,
        "gap": corr.energy.get("gap"), "crossings": corr.crossings, "iterations": corr.iterations,
        "seconds": corr.seconds, "offset_mm": np.asarray(corr.offset_mm).tolist(),
        "suit_frames": [int(corr.suit_frames[0]), int(corr.suit_frames[-1]) + 1],
        "kimono_frames": [int(corr.kimono_frames[0]), int(corr.kimono_frames[-1]) + 1],
    }
    with atomic_dir(args.out, force=args.force, inputs=inputs, claim=claim) as tmp:
        corr.save(tmp / "correspondence.npz")
        for j, name in enumerate(joints):
            pins = [a.suit_frame for a in anchors if a.joint == name]
            plot_joint(suit.positions[:, j], kimono.positions[:, j], corr, name, tmp / f"match_{name}.png", pinned=pins)
        plot_time_map(corr, tmp / "time_map.png")
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    if args.json:
        print(json.dumps(summary, default=float))
    return 0
