"""`wasou-ik batch`: parallel takes, one failure doesn't stop the others, a table, exit 1."""

from __future__ import annotations

import json
from pathlib import Path

from wasou_ik.cli import main


def _take(tmp: Path, name: str, body: str) -> Path:
    p = tmp / f"{name}.toml"
    p.write_text(body, encoding="utf-8")
    return p


def test_batch_runs_the_good_take_and_reports_the_failing_ones(tmp_path, capsys):
    good = _take(tmp_path, "good", '[synthetic]\nseconds = 1.5\n[[camera]]\nsynthetic = true\n')
    (tmp_path / "garbage.bvh").write_text("HIERARCHY\nROOT nonsense\n")
    broken = _take(tmp_path, "broken", '[suit]\npath = "garbage.bvh"\n[kimono]\npath = "garbage.bvh"\n')
    typo = _take(tmp_path, "typo", '[synthetic]\nseconds = 1.5\n[ik]\nd = 5\n')
    code = main(["batch", str(good), str(broken), str(typo), "--workers", "2"])
    out, err = capsys.readouterr()
    assert code == 1
    lines = out.splitlines()
    assert lines[0].split()[:2] == ["take", "status"]
    rows = {line.split()[0]: line for line in lines[1:4]}
    assert rows[str(good)].split()[1] == "ok"
    assert "bad input" in rows[str(broken)] and "garbage.bvh" in rows[str(broken)]
    assert "bad input" in rows[str(typo)] and "ik.d: unknown key" in rows[str(typo)]
    assert lines[-1] == "1 of 3 takes succeeded"
    assert (tmp_path / "good_out" / "report.html").is_file()
    assert not (tmp_path / "broken_out").exists() and not (tmp_path / "typo_out").exists()
    assert err.count("wasou-ik: error:") == 2


def test_batch_json_and_success_exit_code(tmp_path, capsys):
    good = _take(tmp_path, "one", '[synthetic]\nseconds = 1.5\n')
    assert main(["batch", str(good), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["status"] == "ok" and rows[0]["figures"]["frames"] > 0
    assert 0.99 <= rows[0]["figures"]["within_d"] <= 1.0
    # a second batch does not overwrite without --force: the take fails, the output is kept
    assert main(["batch", str(good), "--json"]) == 1
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["status"] == "bad input" and "already exists" in rows[0]["error"]


def test_batch_usage_errors_exit_2(tmp_path, capsys):
    assert main(["batch", str(tmp_path / "x.toml"), "--workers", "0"]) == 2
    assert "workers" in capsys.readouterr().err
