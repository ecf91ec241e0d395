#!/usr/bin/env python
"""Benchmark of the IK stage (issue 5): every figure next to a baseline measured in the same run.

1. IK time per frame: the tuned per-frame IPOPT (LM predictor + small barrier, warm start) against
   IPOPT with its own default options (``IpoptSettings.untuned()``), on the same frames.
2. COBYLA (the paper's solver) against IPOPT on N sampled frames: time per frame, constraint
   satisfaction, occluded MPJPE.
3. Per-frame against trajectory mode on a stretch of frames: jitter (mean joint acceleration),
   occluded MPJPE, time per frame.

Usage::

    python scripts/bench_ik.py [--pair walk|sword] [--frames 300] [--cobyla 2] [--untuned 150]

Timings on a shared machine are noisy: read the ratios and medians, not single numbers.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik.evaluation import figures, jitter_mm, prepare_pair  # noqa: E402
from wasou_ik.evaluation.baselines import sample_indices  # noqa: E402
from wasou_ik.ik.per_frame import FrameSolver, IpoptSettings, solve_frames  # noqa: E402
from wasou_ik.ik.posture import PostureWeights  # noqa: E402
from wasou_ik.ik.solver import IKProblem, make_solver  # noqa: E402
from wasou_ik.ik.trajectory import TrajectorySolver, solve_trajectory  # noqa: E402
from shared_pairs import PAIRS, load_pair  # noqa: E402  (scripts/shared_pairs.py)



def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pair", choices=sorted(PAIRS), default="walk")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--frames", type=int, default=300, help="frames for the trajectory comparison")
    ap.add_argument("--untuned", type=int, default=150, help="frames for the tuned-vs-untuned timing")
    ap.add_argument("--cobyla", type=int, default=2, help="frames for COBYLA vs IPOPT (seconds each)")
    args = ap.parse_args()
    rig, suit, second = load_pair(args.pair, args.data)
    t0 = time.perf_counter()
    ctx = prepare_pair(suit, second, rig)
    print(f"pair {args.pair}: suit {suit.n_frames} frames, second {second.n_frames} frames at {second.fps:g} fps; "
          f"prepare {time.perf_counter() - t0:.1f} s {ctx.seconds}")
    ref, tg, truth = ctx.reference, ctx.targets_mm, ctx.truth_mm
    hid = (rig.hidden, rig.visible)

    def run(settings, sl):
        fs = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, PostureWeights.for_rig(rig), settings)
        return solve_frames(fs, ref.q[sl], ref.positions_mm[sl], tg[sl], ctx.second.frames[sl], ctx.second.fps, 5.0)

    # 1. tuned vs untuned IPOPT, same frames, interleaved order of runs
    n = min(args.untuned, len(ref.q))
    sl = slice(0, n)
    untuned = run(IpoptSettings.untuned(), sl)
    tuned = run(IpoptSettings(), sl)
    full = run(IpoptSettings(), slice(0, len(ref.q)))
    mt, mu = np.median(tuned.seconds) * 1e3, np.median(untuned.seconds) * 1e3
    print("\n1. IPOPT time per frame (median, ms)        tuned   untuned   ratio")
    print(f"   first {n} frames                         {mt:6.2f}  {mu:7.2f}   {mt / mu:5.2f}")
    print(f"   iterations (median)                      {np.median(tuned.iterations):6.0f}  "
          f"{np.median(untuned.iterations):7.0f}")
    print(f"   all {full.n_frames} frames (tuned): median {np.median(full.seconds) * 1e3:.2f} ms, "
          f"p90 {np.percentile(full.seconds, 90) * 1e3:.2f} ms, total {full.seconds.sum():.1f} s, "
          f"flagged {int(full.ik_flagged.sum())}")
    fu = figures(untuned.positions, truth[sl], rig.joints, *hid, 5.0, untuned.visible_error_mm)
    ft = figures(tuned.positions, truth[sl], rig.joints, *hid, 5.0, tuned.visible_error_mm)
    print(f"   occluded MPJPE mm                        {ft.occluded_mpjpe_mm:6.1f}  {fu.occluded_mpjpe_mm:7.1f}")

    # 2. COBYLA vs IPOPT on sampled frames
    if args.cobyla > 0:
        idx = sample_indices(len(ref.q), args.cobyla)
        cobyla = make_solver("cobyla", ctx.fk, ctx.layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
        cr = cobyla.reconstruct(IKProblem(ref.q, ref.positions_mm, tg, ctx.second.frames, ctx.second.fps, 5.0).subset(idx))
        fc = figures(cr.positions, truth[idx], rig.joints, *hid, 5.0, cr.visible_error_mm)
        fi = figures(full.positions[idx], truth[idx], rig.joints, *hid, 5.0, full.visible_error_mm[idx])
        print(f"\n2. COBYLA vs IPOPT on frames {ctx.second.frames[idx].tolist()}      IPOPT     COBYLA")
        print(f"   time per frame (median, s)               {np.median(full.seconds[idx]):8.4f}  {np.median(cr.seconds):9.2f}"
              f"   (COBYLA/IPOPT {np.median(cr.seconds) / np.median(full.seconds[idx]):.0f}x)")
        print(f"   frames within d                          {fi.within_d_fraction:8.2f}  {fc.within_d_fraction:9.2f}")
        print(f"   visible max mm                           {fi.visible_max_mm:8.2f}  {fc.visible_max_mm:9.2f}")
        print(f"   occluded MPJPE mm                        {fi.occluded_mpjpe_mm:8.1f}  {fc.occluded_mpjpe_mm:9.1f}")

    # 3. per-frame vs trajectory
    m = min(args.frames, len(ref.q))
    a = (len(ref.q) - m) // 2
    sl = slice(a, a + m)
    fs = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
    pf = solve_frames(fs, ref.q[sl], ref.positions_mm[sl], tg[sl], ctx.second.frames[sl], ctx.second.fps, 5.0)
    t0 = time.perf_counter()
    tr = solve_trajectory(TrajectorySolver(fs, window=20), ref.q[sl], ref.positions_mm[sl], tg[sl],
                          ctx.second.frames[sl], ctx.second.fps, 5.0, overlap=6)
    t_tr = time.perf_counter() - t0
    fpf = figures(pf.positions, truth[sl], rig.joints, *hid, 5.0, pf.visible_error_mm)
    ftr = figures(tr.positions, truth[sl], rig.joints, *hid, 5.0, tr.visible_error_mm)
    hcols = [rig.joints.index(j) for j in rig.hidden]
    print(f"\n3. per-frame vs trajectory, frames {ctx.second.frames[a]}..{ctx.second.frames[a + m - 1]}   per-frame  trajectory")
    print(f"   jitter all joints (mm/frame^2)           {fpf.jitter_mm:8.3f}  {ftr.jitter_mm:9.3f}")
    print(f"   jitter hidden joints (mm/frame^2)        {jitter_mm(pf.positions[:, hcols]):8.3f}  "
          f"{jitter_mm(tr.positions[:, hcols]):9.3f}")
    print(f"   occluded MPJPE mm                        {fpf.occluded_mpjpe_mm:8.1f}  {ftr.occluded_mpjpe_mm:9.1f}")
    print(f"   frames within d                          {fpf.within_d_fraction:8.3f}  {ftr.within_d_fraction:9.3f}")
    print(f"   flagged frames                           {int(pf.ik_flagged.sum()):8d}  {int(tr.ik_flagged.sum()):9d}")
    print(f"   time per frame (ms, incl. per-frame start){np.median(pf.seconds) * 1e3:8.2f}  {t_tr / m * 1e3:9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
