"""``wasou-ik inspect FILE [--rig R] [--map M] [--unit U] [--up-axis A] [--fps F] [--json] [--write-map OUT.toml]``.

Reads a take (BVH, C3D, CSV, NPZ) onto a rig and reports frames, frame rate, duration, the map
chosen (and why), joints found and missing, C3D gaps stored as (0, 0, 0) (read as missing), the
fraction of missing samples per joint, and the
bone lengths (median, spread = interquartile range) per bone, keyed by the bone's child joint.
When no shipped map fits a BVH skeleton, the map is GUESSED from the skeleton's chains (each
choice and its reason is printed); ``--write-map OUT.toml`` saves the map used, for review and
reuse with ``--map OUT.toml``.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..atomic import atomic_file
from ..bones import bone_lengths
from ..errors import InputError
from ..jsonable import jsonable
from ..rig import load_rig
from ..take import Take
from ._common import add_take_arguments, help_text, read_take


def summary(take: Take) -> dict:
    """The ``inspect --json`` object of a take."""
    rig = None
    if take.rig:
        try:
            rig = load_rig(take.meta.rig_file or take.rig)
        except Exception:  # a stored take on a rig file that is not at hand: no bone table
            rig = None
    miss = take.missing_fraction()
    bones = bone_lengths(take, rig) if rig is not None else {}
    out = {
        "file": take.meta.file or take.source,
        "format": take.meta.format or None,
        "frames": take.n_frames,
        "fps": take.fps,
        "duration_s": jsonable(take.duration, 6),
        "first_frame": take.first_frame,
        "rig": take.rig,
        "map": take.meta.map or None,
        "map_reason": take.meta.map_reason or None,
        "map_guessed": take.meta.map_guessed,
        "map_notes": dict(take.meta.map_notes),
        "map_inferred": list(take.meta.map_inferred),
        "unit": take.meta.unit or None,
        "up_axis": take.up_axis,
        "source_up_axis": take.meta.source_up_axis or None,
        "tpose_frames": list(take.meta.tpose_frames),
        "joints": list(take.joints),
        "joints_missing": [j for j, m in miss.items() if m == 1.0],
        "c3d_zero_samples": dict(take.meta.c3d_zero_samples),
        "missing_fraction": jsonable(miss, 6),
        "bone_length_mm": jsonable({c: b.median_mm for c, b in bones.items()}, 3),
        "bone_spread_mm": jsonable({c: b.spread_mm for c, b in bones.items()}, 3),
        "bone_parent": {c: b.parent for c, b in bones.items()},
    }
    return out


def _text(info: dict) -> str:
    lines = [
        f"file          {info['file']} ({info['format']})",
        f"map           {info['map']}: {info['map_reason']}",
        f"rig           {info['rig'] or '(source names)'}",
        f"frames        {info['frames']} (first {info['first_frame']}) at {info['fps']:g} fps = {info['duration_s']:.3f} s",
        f"unit          {info['unit']} (positions in mm), up axis {info['up_axis']} (source: {info['source_up_axis']})",
        f"T-pose frames {info['tpose_frames'] or 'none'}",
        f"joints        {len(info['joints']) - len(info['joints_missing'])} found, "
        f"{len(info['joints_missing'])} missing{': ' + ', '.join(info['joints_missing']) if info['joints_missing'] else ''}",
    ]
    if info["map_guessed"]:
        lines.append("GUESSED map   the name map was inferred, not recognised: check it (--write-map OUT.toml)")
        lines += [f"  {ln}" for ln in info["map_inferred"]]
    if info["c3d_zero_samples"]:
        z = info["c3d_zero_samples"]
        lines.append(f"C3D zero gaps {sum(z.values())} samples at exactly (0, 0, 0) in {len(z)} points, read as "
                     f"missing: {', '.join(f'{k} {v}' for k, v in sorted(z.items()))}")
    lines += [
        "",
        f"{'joint':<24}{'missing':>9}{'bone from':>18}{'median mm':>11}{'spread mm':>11}",
    ]
    for j in info["joints"]:
        m = info["missing_fraction"][j]
        if j in info["bone_length_mm"]:
            med, spr = info["bone_length_mm"][j], info["bone_spread_mm"][j]
            bone = (f"{info['bone_parent'][j]:>18}{'-' if med is None else f'{med:.1f}':>11}"
                    f"{'-' if spr is None else f'{spr:.1f}':>11}")
        else:
            bone = f"{'':>18}{'':>11}{'':>11}"
        lines.append(f"{j:<24}{m:>8.1%} {bone}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Handler of ``wasou-ik inspect``."""
    take = read_take(args)
    info = summary(take)
    if args.write_map:
        text = take.meta.map_toml
        if not text:
            raise InputError(args.write_map, "--write-map", f"no name map was used for {args.file} "
                             f"({take.meta.map}: {take.meta.map_reason})")
        with atomic_file(args.write_map) as tmp:
            tmp.write_text(text, encoding="utf-8")
    if args.json:
        sys.stdout.write(json.dumps(info, indent=2) + "\n")
    else:
        sys.stdout.write(_text(info) + "\n")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``inspect`` subcommand."""
    p = subparsers.add_parser("inspect", help="report frames, rate, joints, missing samples and bone lengths of a take",
                              description=help_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="a .bvh, .c3d, .csv or .npz take")
    add_take_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--write-map", metavar="OUT.toml", default=None,
                   help="save the name map used (a guessed one with each choice's reason) as TOML")
    p.set_defaults(handler=run)
