"""Progress of long stages: a tqdm bar on a terminal, log lines otherwise, nothing with ``--quiet``.

A :class:`Progress` is made once per run and handed down (no global state). Each long stage
(matching iterations, IK frames, projection) opens a :meth:`Progress.stage`::

    with progress.stage("IK", total=n_frames, unit="frame") as bar:
        for ...:
            bar.update()

On a terminal (``stream.isatty()``) the stage is a tqdm bar on stderr. When stderr is not a
terminal (a log file, a batch worker, CI) the stage logs one line when it starts and one with its
wall time when it ends, at INFO on the ``wasou_ik.progress`` logger. With ``quiet`` nothing is
shown or logged below WARNING.
"""

from __future__ import annotations

import logging
import sys
import time
from dataclasses import dataclass, field
from types import TracebackType
from typing import IO, Callable

log = logging.getLogger("wasou_ik.progress")


@dataclass
class Stage:
    """One running stage: count work with :meth:`update`, or pass :attr:`callback` to a solver."""

    name: str
    total: int | None
    unit: str
    bar: object | None = None
    done: int = 0
    started: float = field(default_factory=time.perf_counter)
    log_lines: bool = False
    seconds: float = 0.0

    def update(self, n: int = 1) -> None:
        """``n`` more units of work are done."""
        self.done += n
        if self.bar is not None:
            self.bar.update(n)  # type: ignore[attr-defined]

    def set(self, done: int, total: int | None = None) -> None:
        """Absolute progress ``done`` (of ``total``, when it changes)."""
        if total is not None and total != self.total:
            self.total = total
            if self.bar is not None:
                self.bar.total = total  # type: ignore[attr-defined]
                self.bar.refresh()  # type: ignore[attr-defined]
        self.update(done - self.done)

    @property
    def callback(self) -> Callable[..., None]:
        """``fn(done, total=None)``: for solvers that report absolute progress."""
        return lambda done, total=None: self.set(int(done), None if total is None else int(total))


@dataclass(frozen=True)
class Progress:
    """How progress is shown for one run.

    Attributes
    ----------
    quiet:
        Show and log nothing below WARNING.
    stream:
        Where bars go (stderr by default); bars only when it is a terminal.
    """

    quiet: bool = False
    stream: IO[str] | None = None

    @property
    def _stream(self) -> IO[str]:
        return self.stream if self.stream is not None else sys.stderr

    @property
    def bars(self) -> bool:
        """True when stages show tqdm bars (not quiet and the stream is a terminal)."""
        if self.quiet:
            return False
        isatty = getattr(self._stream, "isatty", None)
        return bool(isatty and isatty())

    def stage(self, name: str, total: int | None = None, unit: str = "it") -> "_StageContext":
        """A context manager around one stage (see the module docstring)."""
        return _StageContext(self, name, total, unit)

    def info(self, message: str, *args: object) -> None:
        """Log an INFO line unless quiet."""
        if not self.quiet:
            log.info(message, *args)


class _StageContext:
    def __init__(self, progress: Progress, name: str, total: int | None, unit: str) -> None:
        self.progress, self.name, self.total, self.unit = progress, name, total, unit
        self.stage: Stage | None = None

    def __enter__(self) -> Stage:
        bar = None
        if self.progress.bars:
            from tqdm import tqdm

            bar = tqdm(total=self.total, desc=self.name, unit=self.unit, file=self.progress._stream,
                       leave=True, dynamic_ncols=True)
        self.stage = Stage(self.name, self.total, self.unit, bar=bar,
                           log_lines=not self.progress.quiet and bar is None)
        if self.stage.log_lines:
            log.info("%s: started%s", self.name, f" ({self.total} {self.unit})" if self.total else "")
        return self.stage

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        assert self.stage is not None
        self.stage.seconds = time.perf_counter() - self.stage.started
        if self.stage.bar is not None:
            self.stage.bar.close()  # type: ignore[attr-defined]
        if self.stage.log_lines:
            state = "failed" if exc_type else "done"
            log.info("%s: %s in %.2f s", self.name, state, self.stage.seconds)
