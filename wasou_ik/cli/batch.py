"""``wasou-ik batch TAKE.toml... --workers N``: many take files in parallel processes.

Each take file runs :func:`wasou_ik.pipeline.run_take` in its own worker process
(:class:`concurrent.futures.ProcessPoolExecutor`, forked after the pipeline is imported so workers start
warm; spawned where fork is unavailable); a take that fails (bad input or a failed stage)
is reported and the others go on. At the end a table lists every take's status and figures.
Exit status 0 when every take succeeded, 1 when any failed, 2 for bad usage.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..errors import InputError, WasouError


@dataclass(frozen=True)
class TakeOutcome:
    """One take's row of the batch table."""

    take: str
    status: str  # "ok", "bad input", "failed"
    seconds: float
    output: str = ""
    error: str = ""
    figures: dict = field(default_factory=dict)


def run_one(path: str, force: bool = False) -> TakeOutcome:
    """Run one take file in this process; never raises (the outcome says what happened)."""
    from ..pipeline import run_take

    t0 = time.perf_counter()
    try:
        res = run_take(path, force=force, quiet=True)
    except InputError as exc:
        return TakeOutcome(path, "bad input", time.perf_counter() - t0, error=str(exc))
    except WasouError as exc:
        return TakeOutcome(path, "failed", time.perf_counter() - t0, error=str(exc))
    except Exception as exc:  # noqa: BLE001 - one take's bug must not stop the batch
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return TakeOutcome(path, "failed", time.perf_counter() - t0, error=tb)
    s = res.summary
    ik = s.get("ik", {})
    fig = {"frames": ik.get("frames"), "within_d": ik.get("visible_within_d_fraction"),
           "infeasible": ik.get("infeasible_frames")}
    gt = s.get("ground_truth")
    if gt:
        fig["mpjpe_mm"] = gt["occluded_mpjpe_mm"]
        fig["copy_mm"] = gt["copy_baseline"]["occluded_mpjpe_mm"]
    return TakeOutcome(path, "ok", time.perf_counter() - t0, output=str(res.output), figures=fig)


def run_batch(paths: list[str], workers: int = 1, force: bool = False) -> list[TakeOutcome]:
    """Run every take file, ``workers`` at a time in separate processes; outcomes in input order."""
    if workers <= 1 or len(paths) <= 1:
        return [run_one(p, force) for p in paths]
    import wasou_ik.pipeline  # noqa: F401  (import once here, so forked workers start warm)

    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    results: dict[int, TakeOutcome] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = {pool.submit(run_one, p, force): i for i, p in enumerate(paths)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                results[i] = fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker that died
                results[i] = TakeOutcome(paths[i], "failed", 0.0, error=f"worker died: {exc!r}")
    return [results[i] for i in range(len(paths))]


def format_table(outcomes: list[TakeOutcome]) -> str:
    """The summary table: take, status, seconds, frames, % within d, infeasible, MPJPE, copy, error."""
    head = ("take", "status", "s", "frames", "within d", "infeasible", "MPJPE mm", "copy mm", "error / output")
    rows = [head]
    for o in outcomes:
        f = o.figures
        pct = f"{100 * f['within_d']:.1f} %" if f.get("within_d") is not None else ""
        rows.append((o.take, o.status, f"{o.seconds:.1f}", str(f.get("frames", "")), pct,
                     str(f.get("infeasible", "")), str(f.get("mpjpe_mm", "")), str(f.get("copy_mm", "")),
                     o.error or o.output))
    widths = [max(len(r[i]) for r in rows) for i in range(len(head) - 1)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1] for r in rows]
    n_bad = sum(o.status != "ok" for o in outcomes)
    lines.append(f"{len(outcomes) - n_bad} of {len(outcomes)} takes succeeded")
    return "\n".join(lines)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``batch`` subcommand."""
    p = subparsers.add_parser("batch", help="run many take files in parallel processes",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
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
    outcomes = run_batch([str(Path(t)) for t in args.takes], workers, args.force)
    if args.json:
        print(json.dumps([asdict(o) for o in outcomes], indent=2))
    else:
        print(format_table(outcomes))
    for o in outcomes:
        if o.status != "ok":
            print(f"wasou-ik: error: {o.error}", file=sys.stderr)
    return 0 if all(o.status == "ok" for o in outcomes) else 1
