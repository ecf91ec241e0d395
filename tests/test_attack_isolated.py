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


def test_batch_goes_on_after_a_worker_dies(tmp_path, monkeypatch):
    """A take whose process segfaults is one failed row; the good take writes its outputs."""
    from wasou_ik import batch
    from wasou_ik.cli.batch import format_table

    real = batch.run_one

    def run_one(path: str, force: bool = False):
        if path.endswith("crash.toml"):
            ctypes.string_at(0)
        return real(path, force)

    monkeypatch.setattr(batch, "run_one", run_one)
    good = tmp_path / "good.toml"
    good.write_text("[synthetic]\nseconds = 2\n", encoding="utf-8")
    crash = tmp_path / "crash.toml"
    crash.write_text("[synthetic]\n", encoding="utf-8")
    for workers in (1, 2):
        out = batch.run_batch([str(crash), str(good)], workers=workers, force=True)
        assert [o.status for o in out] == ["failed", "ok"]
        assert out[0].error == "the worker died (SIGSEGV)"
        assert (tmp_path / "good_out" / "summary.json").is_file()
    assert "1 of 2 takes succeeded" in format_table(out)
