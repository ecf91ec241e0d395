"""Many take files: :func:`run_one` (one take, never raises) and :func:`run_batch` (many, in parallel).

:func:`run_batch` runs each take file's :func:`wasou_ik.pipeline.run_take` in its own worker
process (:func:`wasou_ik.isolated.map_isolated`: one process per take, forked after the pipeline is
imported so workers start warm; spawned where fork is unavailable); a take that fails (bad input,
a failed stage, or a worker that dies) is reported and the others go on. Each call of :func:`run_one` is independent: it
reads only its take file and the files it names and writes only its own output folder, so the
same function maps over a cluster (``client.map(run_one, take_files)`` with Dask,
``ray.remote(run_one)`` with Ray; ``tests/test_batch_dask.py`` runs it on a Dask
``LocalCluster``).
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from typing import Callable

from .errors import InputError, WasouError
from .run_summary import OutcomeFigures


@dataclass(frozen=True)
class TakeOutcome:
    """One take's row of the batch table."""

    take: str
    status: str  # "ok", "bad input", "failed"
    seconds: float
    output: str = ""
    error: str = ""
    figures: OutcomeFigures = field(default_factory=OutcomeFigures)

    def as_dict(self) -> dict[str, str | float | dict[str, float | int]]:
        """JSON-ready row (``batch --json``): the fields, with only the known figures."""
        return {"take": self.take, "status": self.status, "seconds": self.seconds, "output": self.output,
                "error": self.error, "figures": self.figures.as_dict()}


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
    return TakeOutcome(path, "ok", time.perf_counter() - t0, output=str(res.output),
                       figures=OutcomeFigures.of(res.summary))


def run_batch(paths: list[str], workers: int = 1, force: bool = False,
              on_done: Callable[[TakeOutcome], None] | None = None) -> list[TakeOutcome]:
    """Run every take file, ``workers`` at a time, each in its own process; outcomes in input order.

    One process per take (:func:`wasou_ik.isolated.map_isolated`, forked after the pipeline is
    imported so each starts warm): a take whose process dies (a segfault in a native library,
    the OOM killer) is one ``failed`` row, and the other takes go on and write their outputs
    (a shared ``ProcessPoolExecutor`` marked every take failed after one death).
    ``on_done(outcome)`` is called as each take ends (in the order they end).
    """
    from . import pipeline  # noqa: F401  (import once here, so forked workers start warm)
    from .isolated import Isolated, map_isolated

    def outcome(i: int, r: Isolated) -> TakeOutcome:
        return r.value if r.value is not None else TakeOutcome(paths[i], "failed", 0.0, error=r.error)

    def done(i: int, r: Isolated) -> None:
        if on_done is not None:
            on_done(outcome(i, r))

    res = map_isolated(run_one, [(p, force) for p in paths], workers=max(1, workers), on_done=done)
    return [outcome(i, r) for i, r in enumerate(res)]
