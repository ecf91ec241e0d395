"""Progress: a bar on a terminal, log lines otherwise, nothing when quiet."""

from __future__ import annotations

import io
import logging

from wasou_ik.progress import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_terminal_gets_a_bar_with_the_count():
    tty = _Tty()
    with Progress(stream=tty).stage("IK", total=5, unit="frame") as st:
        for _ in range(5):
            st.update()
    out = tty.getvalue()
    assert "IK" in out and "5/5" in out
    assert st.done == 5 and st.seconds >= 0


def test_not_a_terminal_logs_start_and_end_instead(caplog):
    pipe = io.StringIO()
    with caplog.at_level(logging.INFO, logger="wasou_ik.progress"):
        with Progress(stream=pipe).stage("matching", total=10, unit="iter") as st:
            st.callback(4, 10)
            st.callback(10)
    assert pipe.getvalue() == ""
    msgs = [r.getMessage() for r in caplog.records]
    assert msgs[0] == "matching: started (10 iter)"
    assert msgs[1].startswith("matching: done in ")
    assert st.done == 10


def test_quiet_shows_and_logs_nothing(caplog):
    tty = _Tty()
    with caplog.at_level(logging.DEBUG, logger="wasou_ik.progress"):
        p = Progress(quiet=True, stream=tty)
        with p.stage("IK", total=3) as st:
            st.update(3)
        p.info("hello")
    assert tty.getvalue() == "" and not caplog.records
