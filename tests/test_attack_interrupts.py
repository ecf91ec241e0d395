"""Attack suite (issue 15): Ctrl-C and SIGTERM anywhere, including inside IPOPT, end cleanly.

Known answers: exit 130 (SIGINT) and 143 (SIGTERM), the one ``wasou-ik: interrupted`` line,
no output folder and nothing hidden left beside it; CasADi's own behaviour under SIGINT (a
``SystemError`` from ``_function_buffer_eval``, or a solve that returns with
``User_Requested_Stop`` / ``NonIpopt_Exception_Thrown``) turned into ``KeyboardInterrupt``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import casadi as ca
import pytest

from wasou_ik.ik.buffered import BufferedFunction, raise_if_interrupted

REPO = Path(__file__).resolve().parents[1]


def _slow_nlp() -> ca.Function:
    """A chained Rosenbrock NLP that IPOPT needs many seconds for (no iteration limit)."""
    n = 3000
    x = ca.SX.sym("x", n)
    f = ca.sum1(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2)
    g = ca.sum1(x ** 2)
    return ca.nlpsol("slow", "ipopt", {"x": x, "f": f, "g": g},
                     {"print_time": False, "ipopt": {"print_level": 0, "max_iter": 10**6, "tol": 1e-300,
                                                     "acceptable_iter": 0}})


def test_ctrl_c_inside_ipopt_raises_keyboard_interrupt():
    """Ctrl-C 1 s into a solve that runs 13-21 s undisturbed ends it with KeyboardInterrupt.

    Python's own Ctrl-C handler is installed for the test: a test run started in the background
    by a shell without job control inherits SIGINT ignored (Python then keeps it ignored, and
    the signal never reaches CasADi), which is how a fresh-clone run of ``.ci/run`` from a
    script failed here in session 6."""
    solver = BufferedFunction(_slow_nlp())
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            solver.call(-1.0, 0.0, -10.0, 10.0, 0.0, 1e9)
            solver.stats()
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize("status", ["User_Requested_Stop", "NonIpopt_Exception_Thrown"])
def test_interrupt_statuses(status):
    with pytest.raises(KeyboardInterrupt):
        raise_if_interrupted({"return_status": status})
    assert raise_if_interrupted({"return_status": "Solve_Succeeded"})["return_status"] == "Solve_Succeeded"


def _run_until(tmp_path: Path, marker: str, sig: int, mode: str) -> tuple[int, str]:
    take = tmp_path / "long.toml"
    take.write_text(f'[synthetic]\nseconds = 10\n[ik]\nmode = "{mode}"\n', encoding="utf-8")
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "wasou_ik", "run", str(take), "--out", str(out)], cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(REPO)}, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    err = []
    deadline = time.monotonic() + 240
    for line in p.stderr:
        err.append(line)
        if marker in line:
            time.sleep(0.8)
            p.send_signal(sig)
            break
        if time.monotonic() > deadline:  # pragma: no cover
            p.kill()
            break
    rest = p.stderr.read()
    code = p.wait(timeout=120)
    return code, "".join(err) + rest


@pytest.mark.parametrize("mode", ["frame", "trajectory"])
def test_ctrl_c_during_ik_exits_130_with_one_line(tmp_path, mode):
    code, err = _run_until(tmp_path, "IK: started", signal.SIGINT, mode)
    assert code == 130, err
    ours = [ln for ln in err.splitlines() if ln.startswith("wasou-ik:")]
    assert ours == ["wasou-ik: interrupted; no output was written"]
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]


def test_sigterm_during_matching_cleans_up(tmp_path):
    code, err = _run_until(tmp_path, "matching: started", signal.SIGTERM, "frame")
    assert code == 143, err
    assert [ln for ln in err.splitlines() if ln.startswith("wasou-ik:")] == ["wasou-ik: terminated; no output was written"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]


def test_casadi_runtime_error_keyboard_interrupt_is_an_interrupt(monkeypatch):
    """A Ctrl-C during a CasADi evaluation can come back as RuntimeError("KeyboardInterrupt")
    (seen once in the full suite: exit 1 with a traceback instead of 130); it is an interrupt."""
    f = BufferedFunction(ca.Function("f", [ca.SX.sym("x")], [ca.SX.sym("x") * 0 + 1]))

    def boom() -> None:
        raise RuntimeError("KeyboardInterrupt")

    monkeypatch.setattr(f, "_eval", boom)
    with pytest.raises(KeyboardInterrupt):
        f.call(1.0)

    def other() -> None:
        raise RuntimeError("some other CasADi failure")

    monkeypatch.setattr(f, "_eval", other)
    with pytest.raises(RuntimeError, match="other"):
        f.call(1.0)
