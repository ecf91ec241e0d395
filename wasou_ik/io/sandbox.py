"""Native readers in a child process: a crash, a runaway allocation or a hang becomes one InputError.

ezc3d is C++: one damaged byte in a C3D parameter section can make it segfault (byte 11288 of
``PiG_Motion-FlatFoot-Full.c3d`` set to 166), allocate without bound (byte 709 of
``FunctionalWalk.c3d`` set to 10 asked for 16.8 GB) or loop. In-process, any of those kills or
freezes the whole run with no message. :func:`run_sandboxed` runs a reader in a forked child
whose address space is capped with ``resource.setrlimit(RLIMIT_AS)`` at the size it has when it
starts plus :func:`memory_budget` bytes, waits at most :func:`time_budget` seconds, and turns

* death by a signal (SIGSEGV, SIGBUS, SIGABRT, ...) into ``InputError(file, reader, "crashed
  (SIGSEGV) ...")``,
* ``MemoryError`` or a C++ ``bad_alloc`` under the cap into ``InputError(..., "needs more than N
  MiB ...")``,
* a child still running at the deadline (killed) into ``InputError(..., "did not finish within
  N s ...")``,

and hands back the reader's result, or re-raises its :class:`InputError`, unchanged. The child
is forked (no re-import; ~10 ms) where the platform forks, spawned elsewhere.
"""

from __future__ import annotations

import faulthandler
import multiprocessing
import os
import signal
import sys
import traceback
from pathlib import Path
from typing import Any, Callable, TypeVar

from ..errors import InputError
from .points import SourcePoints

T = TypeVar("T")

#: Memory a reader may allocate beyond what the child has when it starts: at least this many bytes ...
MIN_MEMORY_BYTES = 2**30
#: ... or this many times the file's size, whichever is larger.
MEMORY_PER_FILE_BYTE = 64
#: Time a reader may take: at least this many seconds ...
MIN_SECONDS = 60.0
#: ... plus this many per MiB of file.
SECONDS_PER_MIB = 1.0


def memory_budget(path: Path) -> int:
    """Bytes the reader of ``path`` may allocate (module docstring)."""
    size = path.stat().st_size if path.exists() else 0
    return max(MIN_MEMORY_BYTES, MEMORY_PER_FILE_BYTE * size)


def time_budget(path: Path) -> float:
    """Seconds the reader of ``path`` may take (module docstring)."""
    size = path.stat().st_size if path.exists() else 0
    return MIN_SECONDS + SECONDS_PER_MIB * size / 2**20


def _address_space() -> int:
    """This process's current virtual size in bytes (``/proc/self/statm``; 0 where unknown)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def _child(conn: Any, fn: Callable[..., Any], args: tuple, budget: int) -> None:
    faulthandler.disable()  # the parent reports a crash in one line; no C-level dump from the child
    try:
        import resource

        cap = _address_space() + budget
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard != resource.RLIM_INFINITY:
            cap = min(cap, hard)
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    except (ImportError, ValueError, OSError):  # pragma: no cover - no rlimits on this platform
        pass
    try:
        result = ("ok", fn(*args))
    except InputError as exc:
        result = ("input", (exc.source, exc.field, exc.problem))
    except MemoryError:
        result = ("memory", "")
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent as text
        text = f"{type(exc).__name__}: {exc}"
        result = ("memory", text) if "bad_alloc" in text or "alloc" in text.lower() else ("error", text)
    try:
        conn.send(result)
    except BaseException:  # the result may not pickle, or be too large to allocate
        conn.send(("error", traceback.format_exc(limit=1).strip().splitlines()[-1]))
    finally:
        conn.close()


def _context() -> Any:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods and sys.platform != "darwin" else "spawn")


def run_sandboxed(fn: Callable[..., T], *args: Any, source: str | Path, reader: str,
                  memory_bytes: int | None = None, timeout_s: float | None = None) -> T:
    """``fn(*args)`` in a child process with a memory cap and a deadline (module docstring).

    ``source`` is the file named in the errors, ``reader`` the reader's name (the error's field).
    """
    path = Path(source)
    budget = memory_budget(path) if memory_bytes is None else int(memory_bytes)
    deadline = time_budget(path) if timeout_s is None else float(timeout_s)
    ctx = _context()
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, fn, args, budget), daemon=True)
    proc.start()
    child.close()
    result = None
    try:
        if parent.poll(deadline):
            try:
                result = parent.recv()
            except EOFError:  # the child died without a word
                result = None
        else:
            proc.kill()
            raise InputError(path, reader, f"the reader did not finish within {deadline:.0f} s (the file is damaged "
                                           f"or far too large); nothing was read")
    except KeyboardInterrupt:
        proc.kill()
        raise
    finally:
        proc.join(5.0)
        if proc.is_alive():  # pragma: no cover
            proc.kill()
            proc.join()
        parent.close()
    if result is None:
        code = proc.exitcode
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            if -code == signal.SIGKILL:
                raise InputError(path, reader, f"the reader was killed ({name}; out of memory?): the file is damaged "
                                               f"or far too large; nothing was read")
            raise InputError(path, reader, f"the reader crashed ({name}): the file is damaged; nothing was read")
        raise InputError(path, reader, f"the reader exited with status {code} without a result; the file is damaged")
    kind, value = result
    if kind == "ok":
        return value
    if kind == "input":
        raise InputError(*value)
    if kind == "memory":
        raise InputError(path, reader, f"the reader needs more than {budget / 2**20:.0f} MiB (the file is damaged "
                                       f"or far too large){'; ' + value if value else ''}; nothing was read")
    raise InputError(path, reader, f"the reader failed ({value}); the file is damaged")


def read_c3d_sandboxed(path: str | Path) -> SourcePoints:
    """:func:`wasou_ik.io.c3d.read_c3d` in a sandboxed child (module docstring).

    The layout the file promises is checked first (:func:`wasou_ik.io.c3d_layout.check_c3d_layout`:
    header, ``POINT:USED``, data start and file size agree), in this process: it is pure Python.
    """
    from .c3d import read_c3d
    from .c3d_layout import check_c3d_layout

    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "not found" if not path.exists() else "is not a file")
    check_c3d_layout(path)
    return run_sandboxed(read_c3d, path, source=path, reader="c3d")
