"""Attack suite (issue 15): one call per process, so a worker death fails only its own call.

Known answers: the values of the good calls, in argument order, and SIGSEGV / SIGKILL / the exit
status of the calls that die (``ProcessPoolExecutor`` fails every pending call instead).
"""

from __future__ import annotations

import ctypes
import os
import signal

import pytest

from wasou_ik.isolated import map_isolated


def _work(kind: str, x: int) -> int:
    if kind == "segfault":
        ctypes.string_at(0)
    if kind == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if kind == "exit":
        os._exit(3)
    if kind == "raise":
        raise RuntimeError("boom")
    return x * x


@pytest.mark.parametrize("workers", [1, 2])
def test_a_dying_worker_fails_only_its_call(workers):
    calls = [("ok", 2), ("segfault", 0), ("ok", 3), ("kill", 0), ("exit", 0), ("raise", 0), ("ok", 4)]
    res = map_isolated(_work, calls, workers=workers)
    assert [r.value for r in res] == [4, None, 9, None, None, None, 16]
    assert [r.died for r in res] == [False, True, False, True, True, True, False]
    assert res[1].error == "the worker died (SIGSEGV)"
    assert res[3].error == "the worker died (SIGKILL)"
    assert res[4].error == "the worker died (exit status 3)"
    assert res[5].error == "the worker raised RuntimeError: boom"
