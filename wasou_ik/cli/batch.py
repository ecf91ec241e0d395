"""``wasou-ik batch TAKE.toml... --workers N``: many take files in parallel processes.

A take that fails (bad input or a failed stage) is reported and the others go on; each take's
line is printed as it ends, and at the end a table lists every take's status and figures.
Exit status 0 when every take succeeded, 1 when any failed, 2 for bad usage. The library
functions are :func:`wasou_ik.batch.run_one` and :func:`wasou_ik.batch.run_batch`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ._common import help_text
from ..batch import TakeOutcome, run_batch
from ..errors import InputError
from . import cli_message


def format_table(outcomes: list[TakeOutcome]) -> str:
    """The summary table: take, status, seconds, frames, % within d, infeasible, MPJPE, copy, error."""
    head = ("take", "status", "s", "frames", "within d", "infeasible", "MPJPE mm", "copy mm", "error / output")
    rows = [head]
    for o in outcomes:
        f = o.figures.as_dict()
        pct = f"{100 * f['within_d']:.1f} %" if f.get("within_d") is not None else ""
        rows.append((o.take, o.status, f"{o.seconds:.1f}", str(f.get("frames", "")), pct,
                     str(f.get("infeasible", "")), str(f.get("mpjpe_mm", "")), str(f.get("copy_mm", "")),
                     cli_message(o.error) if o.error else o.output))
    widths = [max(len(r[i]) for r in rows) for i in range(len(head) - 1)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1] for r in rows]
    n_bad = sum(o.status != "ok" for o in outcomes)
    lines.append(f"{len(outcomes) - n_bad} of {len(outcomes)} takes succeeded")
    return "\n".join(lines)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``batch`` subcommand."""
    p = subparsers.add_parser("batch", help="run many take files in parallel processes",
                              description=help_text(__doc__, 1))
    p.add_argument("takes", nargs="+", metavar="TAKE.toml", help="take files")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="parallel processes (default 1)")
    p.add_argument("--force", action="store_true", help="replace existing output folders")
    p.add_argument("--json", action="store_true", help="print the outcomes as one JSON array instead of a table")
    p.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run the batch, print the table; 1 when any take failed."""
    if args.workers < 1:
        raise InputError("--workers", "workers", f"must be at least 1, got {args.workers}")
    workers = min(args.workers, len(args.takes))
    paths = [str(Path(t)) for t in args.takes]
    done: list[TakeOutcome] = []

    def report(o: TakeOutcome) -> None:  # progress: one line per take as it ends
        done.append(o)
        print(f"[{len(done)}/{len(paths)}] {o.take}: {o.status} in {o.seconds:.1f} s", file=sys.stderr, flush=True)

    outcomes = run_batch(paths, workers, args.force, on_done=report)
    if args.json:
        print(json.dumps([o.as_dict() for o in outcomes], indent=2))
    else:
        print(format_table(outcomes))
    for o in outcomes:
        if o.status != "ok":
            print(f"wasou-ik: error: {cli_message(o.error)}", file=sys.stderr)
    return 0 if all(o.status == "ok" for o in outcomes) else 1
