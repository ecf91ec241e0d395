"""Ctrl-C and SIGTERM that native code cannot swallow.

Python delivers SIGINT as a :class:`KeyboardInterrupt` raised at the next bytecode, or inside
native code that polls for signals. CasADi polls between IPOPT iterations and in its callbacks,
and then *catches* the interrupt: the solve returns with a failure status and the Python
exception is gone, so the run would go on and mark frames infeasible (measured: exit 0 after
Ctrl-C in ``evaluate --mode trajectory``). :func:`raise_if_interrupted` in
:mod:`wasou_ik.ik.buffered` recognises the statuses it returns then, but a status cannot cover
every path.

:class:`InterruptWatch` (installed by the command line for the length of one command) replaces
the SIGINT and SIGTERM handlers by ones that *record* the signal before raising, so that
:func:`check` can re-raise it after any native call returns: it is called after every IPOPT
solve and before an output is moved into place, so a swallowed Ctrl-C can neither let the run
go on nor let it write. Signals are process-wide, so the record is too (one per process, only
while a watch is installed); without a watch (library use) :func:`check` does nothing.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that every ``finally`` (temporary outputs) runs."""


_seen: list[int] = []  # signals recorded by the installed watch (module docstring: process-wide)
_installed: list[bool] = []


def _handler(signum: int, frame: FrameType | None) -> None:
    _seen.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def check() -> None:
    """Raise the interrupt recorded by the installed watch, if any (module docstring)."""
    if _seen:
        raise Terminated() if signal.SIGTERM in _seen else KeyboardInterrupt()


class InterruptWatch:
    """Context manager: record SIGINT/SIGTERM while active (main thread only; else a no-op)."""

    def __init__(self) -> None:
        self._previous: dict[int, object] = {}

    @property
    def terminated(self) -> bool:
        """Whether a SIGTERM was seen."""
        return signal.SIGTERM in _seen

    def __enter__(self) -> InterruptWatch:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, _handler)
            _installed.append(True)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._previous.items():
            signal.signal(sig, old)  # type: ignore[arg-type]
        if self._previous:
            _installed.pop()
            if not _installed:
                _seen.clear()
