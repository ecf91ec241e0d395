"""Each call in its own process: a worker that dies fails only its own call.

``concurrent.futures.ProcessPoolExecutor`` shares workers between calls: when one dies (a
segfault in a native library, the kernel's OOM killer) the pool is broken and every pending
call fails with ``BrokenProcessPool``, the good ones included. :func:`map_isolated` instead
forks one process per call, at most ``workers`` at a time, and reads each result back through
its own pipe, so a death is reported for that call alone (:attr:`Isolated.died`) and the others
go on. Results come back in the order of the arguments.
"""

from __future__ import annotations

import faulthandler
import multiprocessing
import signal
import sys
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Any, Callable, Generic, Sequence, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Isolated(Generic[T]):
    """The outcome of one isolated call: its ``value``, or how the process ended without one."""

    value: T | None
    exitcode: int | None = 0
    error: str = ""

    @property
    def died(self) -> bool:
        """Whether the process ended without handing back a value."""
        return bool(self.error)


def _signal_name(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return signal.Signals(-code).name
        except ValueError:
            return f"signal {-code}"
    return f"exit status {code}"


def _child(conn: Any, fn: Callable[..., Any], args: tuple) -> None:
    faulthandler.disable()  # the parent reports a crash in one line; no C-level dump from the child
    try:
        conn.send(("ok", fn(*args)))
    except BaseException as exc:  # noqa: BLE001 - fn should not raise; report it as a death
        conn.send(("raised", f"{type(exc).__name__}: {exc}".splitlines()[0][:300]))
    finally:
        conn.close()


def _context() -> Any:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods and sys.platform != "darwin" else "spawn")


def map_isolated(fn: Callable[..., T], calls: Sequence[tuple], workers: int = 1,
                 on_done: Callable[[int, Isolated[T]], None] | None = None) -> list[Isolated[T]]:
    """``fn(*args)`` for every ``args`` in ``calls``, each in its own process (module docstring).

    ``workers`` processes run at a time (at least 1). ``fn`` should return rather than raise;
    an exception it raises is reported like a death, with its text in :attr:`Isolated.error`.
    ``on_done(index, outcome)`` is called as each call ends (in the order they end). Ctrl-C
    kills the running children and propagates.
    """
    ctx = _context()
    results: list[Isolated[T] | None] = [None] * len(calls)
    pending = list(range(len(calls)))
    running: dict[Any, tuple[int, Any]] = {}
    try:
        while pending or running:
            while pending and len(running) < max(1, int(workers)):
                i = pending.pop(0)
                parent, child = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(child, fn, tuple(calls[i])), daemon=False)
                proc.start()
                child.close()
                running[parent] = (i, proc)
            for conn in wait(list(running)):
                i, proc = running.pop(conn)
                try:
                    kind, value = conn.recv()
                except EOFError:
                    kind, value = "died", None
                finally:
                    conn.close()
                proc.join()
                if kind == "ok":
                    results[i] = Isolated(value, proc.exitcode)
                elif kind == "raised":
                    results[i] = Isolated(None, proc.exitcode, f"the worker raised {value}")
                else:
                    results[i] = Isolated(None, proc.exitcode, f"the worker died ({_signal_name(proc.exitcode)})")
                if on_done is not None:
                    on_done(i, results[i])  # type: ignore[arg-type]
    except BaseException:
        for _, proc in running.values():
            proc.kill()
            proc.join()
        raise
    return [r for r in results if r is not None]
