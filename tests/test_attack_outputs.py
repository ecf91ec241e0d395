"""Attack suite (issue 15): outputs never cost the user an input, and one run owns one output.

Known answers: the inputs' SHA-256 before and after every refused command; exit statuses 2 and
0; the exact set of entries beside an output after a run (no hidden temporaries, no lock).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from wasou_ik.atomic import atomic_dir, check_output, claim_output, remove_stale
from wasou_ik.errors import InputError

REPO = Path(__file__).resolve().parents[1]


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "wasou_ik", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture()
def takes(shared_data, tmp_path) -> Path:
    """``tmp/cmu_131/131_01.bvh`` and ``131_02.bvh`` and a take file whose output is that folder."""
    d = tmp_path / "cmu_131"
    d.mkdir()
    for n in ("131_01.bvh", "131_02.bvh"):
        shutil.copy(shared_data / "cmu_131" / n, d / n)
    (tmp_path / "take.toml").write_text('output = "cmu_131"\n[suit]\npath = "cmu_131/131_01.bvh"\n'
                                        '[kimono]\npath = "cmu_131/131_02.bvh"\n', encoding="utf-8")
    return tmp_path


@pytest.mark.parametrize("args", [
    ("run", "take.toml", "--force"),
    ("run", "take.toml", "--force", "--out", "."),
    ("evaluate", "cmu_131/131_01.bvh", "cmu_131/131_02.bvh", "--out", "cmu_131", "--force"),
    ("evaluate", "cmu_131/131_01.bvh", "cmu_131/131_02.bvh", "--out", ".", "--force"),
    ("match", "cmu_131/131_01.bvh", "cmu_131/131_02.bvh", "--out", "cmu_131", "--force"),
])
def test_force_on_a_folder_holding_the_inputs_refused(takes, args):
    before = _digest(takes)
    r = _cli(*args, cwd=takes)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wasou-ik: error: ")
    assert _digest(takes) == before
    assert sorted(p.name for p in takes.iterdir()) == ["cmu_131", "take.toml"]


def test_convert_onto_its_own_input_refused(takes):
    assert _cli("convert", "cmu_131/131_01.bvh", "a.csv", "--frames", "0:10", cwd=takes).returncode == 0
    before = _digest(takes)
    for out in ("a.csv", "./cmu_131/../a.csv"):
        r = _cli("convert", "a.csv", out, "--frames", "0:5", cwd=takes)
        assert r.returncode == 2 and "output file is the input a.csv" in r.stderr
    assert _digest(takes) == before


def test_output_rules(tmp_path):
    inp = tmp_path / "in" / "take.bvh"
    inp.parent.mkdir()
    inp.write_text("x")
    with pytest.raises(InputError, match="contains the input"):
        check_output(tmp_path, inputs=[inp], force=True)
    with pytest.raises(InputError, match="is the input"):
        check_output(inp, inputs=[inp], force=True, folder=False)
    (tmp_path / "repo" / ".git").mkdir(parents=True)
    (tmp_path / "repo" / "deep" / "sub" / ".git").mkdir(parents=True)
    with pytest.raises(InputError, match="contains a git repository"):
        check_output(tmp_path / "repo" / "deep", force=True)
    with pytest.raises(InputError, match="inside the git folder"):
        check_output(tmp_path / "repo" / ".git" / "out")
    with pytest.raises(InputError, match="current folder"):
        check_output(Path.cwd().parent, force=True)
    (tmp_path / "exists").mkdir()
    with pytest.raises(InputError, match="already exists; pass force=True"):
        check_output(tmp_path / "exists")
    with pytest.raises(InputError, match="longer than the"):
        check_output(tmp_path / ("n" * 300))
    assert check_output(tmp_path / "new" / "out", inputs=[inp]) == (tmp_path / "new" / "out").resolve()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_target_refused_up_front(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(InputError, match="read-only or no permission"):
            check_output(ro / "out")
    finally:
        ro.chmod(0o700)


def test_one_claim_per_output_and_no_replacement_without_force(tmp_path):
    out = tmp_path / "out"
    first = claim_output(out)
    with pytest.raises(InputError, match=r"another wasou-ik run \(pid \d+\) is writing this output"):
        claim_output(out)
    # a second run that did not claim, finishing after the output appeared, must not replace it
    out.mkdir()
    (out / "mine.txt").write_text("first run")
    with pytest.raises(InputError, match="already exists"):
        with atomic_dir(out, claim=first) as tmp:
            (tmp / "mine.txt").write_text("second run")
    assert (out / "mine.txt").read_text() == "first run"
    assert not first.held
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no lock file, no temporary


def test_force_replaces_in_one_step_and_leaves_nothing_beside(tmp_path):
    out = tmp_path / "out"
    with atomic_dir(out) as tmp:
        (tmp / "a.txt").write_text("old")
    with atomic_dir(out, force=True) as tmp:
        (tmp / "b.txt").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_interrupted_write_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        with atomic_dir(out) as tmp:
            (tmp / "half.txt").write_text("x")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_stale_temporaries_removed_only_when_their_process_is_dead(tmp_path):
    out = tmp_path / "out"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".out.wasou-{dead.pid}-abc"
    live = tmp_path / f".out.wasou-{os.getpid()}-def"
    other = tmp_path / f".other.wasou-{dead.pid}-ghi"
    for p in (stale, live, other):
        p.mkdir()
        (p / "x").write_text("x")
    assert remove_stale(out) == [stale]
    assert not stale.exists() and live.exists() and other.exists()


def test_two_concurrent_runs_one_succeeds_the_other_exits_2(tmp_path):
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "wasou_ik", "demo", "-q", str(out)]
    procs = [subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes == [0, 2], results
    err = next(e for c, e in results if c == 2)
    assert "another wasou-ik run" in err or "already exists" in err or "appeared while this run" in err
    assert (out / "summary.json").is_file() and (out / "report.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def _small_files() -> None:  # runs in the child before exec: writes beyond 64 KiB fail with EFBIG
    import resource
    import signal

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))


def test_write_error_mid_output_is_one_line_and_leaves_nothing(tmp_path):
    """A disk that fills up while the output is written (simulated: a 64 KiB file-size limit)."""
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "wasou_ik", "demo", "-q", str(out)], cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": str(REPO)}, capture_output=True, text=True, timeout=300,
                       preexec_fn=_small_files)
    ours = [ln for ln in r.stderr.splitlines() if ln.startswith("wasou-ik:")]
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(ours) == 1 and "file too large" in ours[0] and "nothing was written" in ours[0]
    assert list(tmp_path.iterdir()) == []
