"""The batch as a library on a real Dask cluster: ``client.map(run_one, take_files)`` on a
``LocalCluster`` of 2 worker processes gives the same ``summary.json`` bytes as the local batch."""

from __future__ import annotations

from pathlib import Path

import pytest

from wasou_ik.batch import TakeOutcome, run_batch, run_one

distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] is in the test extra")

TAKES = {"a": 0, "b": 1}  # two generated take pairs (different seeds), 1.2 s each


def _takes(folder: Path) -> list[str]:
    folder.mkdir()
    paths = []
    for name, seed in TAKES.items():
        p = folder / f"{name}.toml"
        p.write_text(f'name = "{name}"\noutput = "{name}_out"\n[synthetic]\nseed = {seed}\nseconds = 1.2\n'
                     '[outputs]\nbvh = false\nc3d = false\ncsv = false\n', encoding="utf-8")
        paths.append(str(p))
    return paths


def test_dask_local_cluster_gives_the_local_batch_bytes(tmp_path):
    local = _takes(tmp_path / "local")
    remote = _takes(tmp_path / "dask")
    expected = run_batch(local, workers=1)
    assert [o.status for o in expected] == ["ok", "ok"], [o.error for o in expected]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        outcomes = client.gather(client.map(run_one, remote))
    assert all(isinstance(o, TakeOutcome) for o in outcomes)
    assert [o.status for o in outcomes] == ["ok", "ok"], [o.error for o in outcomes]
    for name, e, o in zip(TAKES, expected, outcomes):
        a = (Path(e.output) / "summary.json").read_bytes()
        b = (Path(o.output) / "summary.json").read_bytes()
        assert Path(o.output) == tmp_path / "dask" / f"{name}_out"
        assert a == b, name
        assert e.figures == o.figures
