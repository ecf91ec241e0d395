"""Many take files: :func:`run_one` (one take, never raises) and :func:`run_batch` (many, in parallel).

:func:`run_batch` runs each take file's :func:`wasou_ik.pipeline.run_take` in its own worker
process (:class:`concurrent.futures.ProcessPoolExecutor`, forked after the pipeline is imported
so workers start warm; spawned where fork is unavailable); a take that fails (bad input or a
failed stage) is reported and the others go on. Each call of :func:`run_one` is independent: it
reads only its take file and the files it names and writes only its own output folder, so the
same function maps over a cluster (``client.map(run_one, take_files)`` with Dask,
``ray.remote(run_one)`` with Ray; ``tests/test_batch_dask.py`` runs it on a Dask
``LocalCluster``).
"""

from __future__ import annotations

import multiprocessing
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Callable

from .errors import InputError, WasouError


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
    from .pipeline import run_take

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


def run_batch(paths: list[str], workers: int = 1, force: bool = False,
              on_done: Callable[[TakeOutcome], None] | None = None) -> list[TakeOutcome]:
    """Run every take file, ``workers`` at a time in separate processes; outcomes in input order.

    ``on_done(outcome)`` is called as each take ends (in the order they end).
    """
    if workers <= 1 or len(paths) <= 1:
        out = []
        for p in paths:
            out.append(run_one(p, force))
            if on_done is not None:
                on_done(out[-1])
        return out
    from . import pipeline  # noqa: F401  (import once here, so forked workers start warm)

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
            if on_done is not None:
                on_done(results[i])
    return [results[i] for i in range(len(paths))]
