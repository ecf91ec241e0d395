#!/usr/bin/env python
"""Benchmark of gap filling (issue 12, item 7): how much the occluded MPJPE rises when 20 % of the
visible joints' samples are missing in gaps, with and without filling, in the same run.

For each of the five shared pairs (the second take plays the kimono take, its hidden joints kept
as ground truth), ``wasou-ik evaluate``'s path runs three times on the same frames:

* **full**: every visible sample present (the baseline);
* **no fill**: ``--fraction`` of each visible joint's samples dropped in gaps of ``--min``..``--max``
  frames (at the second take's rate, seeded, gaps apart by at least one frame), frames with a
  missing joint solved without it (``partial``);
* **filled**: the same drops, filled by :mod:`wasou_ik.gap_filling` with the take-file defaults
  (``[gaps]``) or the values given here; the IK holds the filled samples as soft targets with
  their cross-validated σ.

The drops differ a lot from seed to seed (a few 45-60-frame gaps of a fast joint decide a short
take's rise), so every pair runs at every seed of ``--seeds`` (the "full" run once per pair, the
"no fill" run only with ``--no-fill``). It prints, per pair and seed, the occluded MPJPE of each,
the rise over the full run (%), the filling's own error on the dropped samples (filled position
against the dropped truth, mm), the median σ given to the filled samples and their z (RMS of
error / σ: 1 = honest σ) and the samples filled per method; then each pair's rise per seed, its
median over the seeds and its worst seed. Usage::

    python scripts/bench_gaps.py [--pairs walk sword dance dribble slowwalk] [--seeds 0 1 2 3 4]
                                 [--no-fill] [--fraction 0.2] [--min 5] [--max 60]
                                 [--spline-max N] [--pattern-max N]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik import steps  # noqa: E402
from wasou_ik.config import GapsSection  # noqa: E402
from wasou_ik.evaluation.evaluate import evaluate_pair, prepare_pair  # noqa: E402
from wasou_ik.gap_filling import GapLimits  # noqa: E402
from wasou_ik.rig import load_rig  # noqa: E402
from wasou_ik.take import Take  # noqa: E402

from shared_pairs import FILES as PAIRS  # noqa: E402  (scripts/shared_pairs.py: the five shared pairs)


def drop_mask(n_frames: int, rng: np.random.Generator, fraction: float, lo: int, hi: int) -> np.ndarray:
    """``(F,)`` bool, True on ``round(fraction · F)`` frames in gaps of ``lo``..``hi`` frames placed
    at random, never touching each other (the last gap is shortened to hit the count, not below ``lo``)."""
    target = int(round(fraction * n_frames))
    drop = np.zeros(n_frames, dtype=bool)
    for _ in range(100000):
        left = target - int(drop.sum())
        if left <= 0:
            break
        n = int(rng.integers(lo, hi + 1))
        n = min(n, left) if left >= lo else lo
        start = int(rng.integers(0, n_frames - n + 1))
        if drop[max(0, start - 1):min(n_frames, start + n + 1)].any():
            continue
        drop[start:start + n] = True
    return drop


def with_drops(take: Take, joints: tuple[str, ...], seed: int, fraction: float, lo: int, hi: int) -> Take:
    """``take`` with each of ``joints`` missing on its own seeded :func:`drop_mask`."""
    rng = np.random.default_rng(seed)
    pos = np.array(take.positions)
    for j in joints:
        pos[drop_mask(take.n_frames, rng, fraction, lo, hi), take.index(j)] = np.nan
    return dataclasses.replace(take, positions=pos)


@dataclasses.dataclass(frozen=True)
class Row:
    """One (pair, seed) run: occluded MPJPE without and with filling, and the fill's own figures."""

    nofill_mm: float
    filled_mm: float
    fill_err_mm: float
    sigma_mm: float
    z: float
    counts: dict[str, int]
    seconds: float


def run_seed(suit: Take, second: Take, rig, name: str, seed: int, args, limits: GapLimits) -> Row:
    """Drop, fill and evaluate one pair at one seed (``no fill`` only with ``--no-fill``)."""
    t0 = time.perf_counter()
    dropped = with_drops(second, rig.visible, seed * 1000 + list(PAIRS).index(name), args.fraction, args.min,
                         args.max)  # the same drops whichever pairs are run
    f1 = evaluate_pair(suit, dropped, rig)[0].ik.occluded_mpjpe_mm if args.no_fill else float("nan")
    ctx = prepare_pair(suit, dropped, rig, gaps=limits)
    f2 = evaluate_pair(suit, dropped, rig, ctx=ctx)[0].ik.occluded_mpjpe_mm
    vis = [ctx.second.index(j) for j in rig.visible]
    got = ctx.ik.filled if ctx.ik.filled is not None else np.zeros((second.n_frames, len(vis)), bool)
    err = np.linalg.norm(ctx.ik.targets_mm - second.select(list(rig.visible)).positions, axis=2)[got]
    sig = ctx.ik.filled_sigma_mm[got] if ctx.ik.filled_sigma_mm is not None else np.full(err.shape, np.nan)
    has = np.isfinite(sig)
    z = float(np.sqrt(np.mean((err[has] / sig[has]) ** 2))) if has.any() else float("nan")
    g = ctx.gaps.summary() if ctx.gaps is not None else {}
    return Row(nofill_mm=float(f1), filled_mm=float(f2), fill_err_mm=float(np.mean(err)) if err.size else float("nan"),
               sigma_mm=float(np.nanmedian(sig)) if has.any() else float("nan"), z=z, counts=g,
               seconds=time.perf_counter() - t0)


def main() -> int:
    gaps_default = GapsSection()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", nargs="+", choices=sorted(PAIRS), default=list(PAIRS))
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--no-fill", action="store_true", help="also run the drops without filling (one more IK each)")
    ap.add_argument("--fraction", type=float, default=0.2)
    ap.add_argument("--min", type=int, default=5)
    ap.add_argument("--max", type=int, default=60)
    ap.add_argument("--spline-max", type=int, default=gaps_default.spline_max_frames)
    ap.add_argument("--pattern-max", type=int, default=gaps_default.pattern_max_frames)  # 0 = off (default)
    args = ap.parse_args()
    limits = GapLimits(args.spline_max, args.pattern_max)
    rig = load_rig()
    data = Path(args.data)
    print(f"drop {args.fraction:.0%} of each visible joint's samples in gaps of {args.min}-{args.max} frames "
          f"(seeds {' '.join(map(str, args.seeds))}); fill: spline <= {limits.spline_max_frames}, "
          f"pattern <= {limits.pattern_max_frames} frames")
    print(f"{'pair':<9} {'seed':>4} {'frames':>6} {'fps':>4} {'full':>7} {'no fill':>8} {'rise':>7} {'filled':>8} "
          f"{'rise':>7} {'fill err':>9} {'sigma':>7} {'z':>5} {'spline':>7} {'pattern':>8} {'window':>7} {'left':>5} "
          f"{'sec':>5}")
    rises: dict[str, list[float]] = {}
    for name in args.pairs:
        s_path, k_path = PAIRS[name]
        suit = steps.load_side(data / s_path, rig)
        second = steps.load_side(data / k_path, rig)
        f0 = evaluate_pair(suit, second, rig)[0].ik.occluded_mpjpe_mm
        rises[name] = []
        for seed in args.seeds:
            r = run_seed(suit, second, rig, name, seed, args, limits)
            rise = 100.0 * (r.filled_mm / f0 - 1.0)
            rises[name].append(rise)
            g = r.counts
            nofill = (f"{r.nofill_mm:>8.1f} {100 * (r.nofill_mm / f0 - 1):>+6.1f}%" if args.no_fill
                      else f"{'-':>8} {'-':>7}")
            print(f"{name:<9} {seed:>4} {second.n_frames:>6} {second.fps:>4.0f} {f0:>7.1f} {nofill} "
                  f"{r.filled_mm:>8.1f} {rise:>+6.1f}% {r.fill_err_mm:>7.1f}mm "
                  f"{r.sigma_mm:>5.1f}mm {r.z:>5.2f} {g.get('spline_samples', 0):>7} {g.get('pattern_samples', 0):>8} "
                  f"{g.get('window_samples', 0):>7} {g.get('missing_samples', 0):>5} {r.seconds:>5.0f}", flush=True)
    print()
    print(f"{'pair':<9} " + " ".join(f"{'seed ' + str(s):>8}" for s in args.seeds) + f" {'median':>8} {'worst':>8}")
    for name, rs in rises.items():
        print(f"{name:<9} " + " ".join(f"{r:>+7.1f}%" for r in rs)
              + f" {np.median(rs):>+7.1f}% {max(rs):>+7.1f}%")
    med = max(float(np.median(rs)) for rs in rises.values())
    worst = max(max(rs) for rs in rises.values())
    print(f"rise with filling, largest over the pairs: median over seeds {med:+.1f}% (target <= +10%), "
          f"worst seed {worst:+.1f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
