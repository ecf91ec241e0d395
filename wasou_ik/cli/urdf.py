"""``wasou-ik urdf SUIT_TAKE [--rig R] [--map M] [--unit U] [--up-axis A] [--fps F] --out actor.urdf
[--bvh fit.bvh [--bvh-unit m|cm|mm]]``.

Measures every bone of the rig on the suit take (median length over the valid frames, spread =
interquartile range), writes the actor's URDF in the ``skeleton_urdf/`` conventions and prints
the per-bone table. The URDF is loaded into Pinocchio before it is written (an unusable model is
never written). With ``--bvh`` the suit take is also fitted (θ_M(n)) and the fitted motion written
as BVH on the actor's skeleton, with the per-joint fit residuals printed.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..rig import load_rig
from ._common import add_take_arguments, help_text, read_take


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``urdf`` subcommand."""
    p = sub.add_parser("urdf", help="measure the actor on a suit take and write its URDF",
                       description=help_text(__doc__, 1))
    p.add_argument("file", metavar="SUIT_TAKE", help="the suit take (BVH, C3D, CSV, NPZ)")
    add_take_arguments(p)
    p.add_argument("--out", required=True, help="URDF file to write")
    p.add_argument("--name", default=None, help="robot name in the URDF (default: the output file's stem)")
    p.add_argument("--max-spread", type=float, default=20.0,
                   help="reject a bone whose length spread (IQR, mm) exceeds max(this, 10%% of its length) (default 20)")
    p.add_argument("--min-frames", type=int, default=10, help="frames that must see a bone (default 10)")
    p.add_argument("--bvh", default=None, help="also fit the take and write the fitted motion as BVH here")
    p.add_argument("--bvh-unit", default="m", choices=("m", "cm", "mm"),
                   help="length unit of the BVH (default m: real size in Blender at import scale 1.0; cm for MotionBuilder)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Handler of ``wasou-ik urdf``."""
    from pathlib import Path

    from ..actor import fit_suit, load_actor, measure_offsets
    from ..actor.bvh_export import bvh_text
    from ..actor.urdf_writer import urdf_text

    from ..atomic import check_output

    inputs = [args.file, args.rig, args.name_map]
    for target in (args.out, args.bvh):
        if target:
            check_output(target, inputs=inputs, force=True, folder=False)
    if args.bvh and Path(args.bvh).resolve() == Path(args.out).resolve():
        raise InputError(args.bvh, "--bvh", "same file as --out")
    rig = load_rig(args.rig)
    take = read_take(args)
    m = measure_offsets(take, rig, min_frames=args.min_frames, abs_spread_mm=args.max_spread)
    out = Path(args.out)
    text = urdf_text(rig, m.offsets_mm, name=args.name or out.stem, comment=m.summary_comment())
    actor = load_actor(out, rig, text=text)  # must load in Pinocchio before anything is written
    bvh = None
    if args.bvh:
        fit = fit_suit(actor, take)
        bvh = bvh_text(actor, fit, hold_missing=True, unit=args.bvh_unit)
    with atomic_file(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    if bvh is not None:
        with atomic_file(args.bvh) as tmp:
            tmp.write_text(bvh, encoding="utf-8")
    lines = [f"{take.source}: {take.n_frames} frames at {take.fps:g} fps, rig {rig.name}"]
    lines.extend(m.table())
    lines.append(f"wrote {out} (nq = {actor.nq}, {len(actor.joint_q_index)} revolute joints)")
    if bvh is not None:
        med, mx = fit.residual_median_mm, fit.residual_max_mm
        lines.append(f"{'joint':<16} {'fit median mm':>14} {'fit max mm':>11}")
        lines.extend(f"{j:<16} {med[j]:14.5f} {mx[j]:11.5f}" for j in rig.joints)
        lines.append(f"fitted {int(np.sum(fit.ok))} of {len(fit.q)} frames; wrote {args.bvh}")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0
