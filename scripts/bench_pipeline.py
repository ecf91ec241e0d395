"""Benchmark of the whole pipeline: `wasou-ik demo` wall time and batch parallelism.

Prints, measured in the same run:

1. the demo (built-in 4 s act, the CLI's default) per stage and in total, against the issue's
   target of one minute on this 2-core machine;
2. the same demo take file run twice, one after the other (`--workers 1`, the baseline) and in
   two worker processes (`--workers 2`), with the ratio of the wall times.

Usage: ``python scripts/bench_pipeline.py [--seconds 4.0] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from wasou_ik.batch import run_batch
from wasou_ik.cli.demo import demo_config
from wasou_ik.pipeline import run_take


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="length of the generated act (default 4)")
    ap.add_argument("--repeat", type=int, default=3, help="demo runs to take the median of (default 3)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        runs = []
        for i in range(args.repeat):
            t0 = time.perf_counter()
            res = run_take(demo_config(tmp_path / f"demo{i}", seconds=args.seconds))
            runs.append((time.perf_counter() - t0, res.seconds))
        totals = [r[0] for r in runs]
        med = statistics.median(totals)
        print(f"demo ({args.seconds:g} s act, {res.summary.ik.frames} kimono frames at "
              f"{res.summary.fps:.5g} fps), median of {args.repeat} runs:")
        for stage in ("takes", "suit_fit", "matching", "ik", "projection", "outputs"):
            print(f"  {stage:<11} {statistics.median(r[1].get(stage, 0.0) for r in runs):7.2f} s")
        print(f"  {'total':<11} {med:7.2f} s   target 60 s   ratio {med / 60.0:.2f}")

        take = tmp_path / "take.toml"
        take.write_text(f'[synthetic]\nseconds = {args.seconds}\n[[camera]]\nsynthetic = true\n', encoding="utf-8")
        copies = []
        for k in range(2):
            p = tmp_path / f"take{k}.toml"
            p.write_text(take.read_text().replace("[synthetic]", f'output = "out{k}"\n[synthetic]'), encoding="utf-8")
            copies.append(str(p))
        t0 = time.perf_counter()
        seq = run_batch(copies, workers=1, force=True)
        t_seq = time.perf_counter() - t0
        t0 = time.perf_counter()
        par = run_batch(copies, workers=2, force=True)
        t_par = time.perf_counter() - t0
        assert all(o.status == "ok" for o in seq + par), [o.error for o in seq + par]
        print("batch of 2 demo takes:")
        print(f"  --workers 1 (baseline) {t_seq:7.2f} s")
        print(f"  --workers 2            {t_par:7.2f} s   speed-up {t_seq / t_par:.2f}x")


if __name__ == "__main__":
    main()
