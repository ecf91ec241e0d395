"""``wasou-ik run TAKE.toml``: one take pair from files to labels (STEP 1-4, every output)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..pipeline import run_take
from ..run_summary import RunSummary
from ..progress import Progress


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand."""
    p = subparsers.add_parser(
        "run", help="run one take file: takes, matching, IK, projection, report",
        description="Run the whole pipeline on one take file (settings: docs/take_file.md). Writes the "
                    "correspondence, the reconstruction (NPZ/CSV/BVH/C3D), COCO labels and overlays per camera, "
                    "report.html and summary.json into the output folder, atomically.")
    p.add_argument("take", metavar="TAKE.toml", help="the take file")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the take file's `output`)")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or progress logs")
    p.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run the take; print where the report is."""
    result = run_take(args.take, force=args.force, output=args.out, progress=Progress(quiet=args.quiet))
    print(format_result(result.summary, result.report))
    return 0


def format_result(summary: RunSummary, report: Path) -> str:
    """Two lines: the headline figures and the report's path."""
    ik = summary.ik
    parts = [f"{summary.name}: {ik.frames} frames",
             f"{100 * (ik.visible_within_d_fraction or 0):.1f} % visible within d = {ik.d_mm} mm",
             f"{ik.infeasible_frames} infeasible"]
    gt = summary.ground_truth
    if gt:
        parts.append(f"occluded MPJPE {gt.occluded_mpjpe_mm} mm (copy {gt.copy_mpjpe_mm} mm)")
    return ", ".join(parts) + f"\nreport: {report}"
