#!/usr/bin/env python
"""Benchmark of the IK stage (issues 5 and 10): every figure next to a baseline measured in the same run.

0. IK time per frame over all frames (issue 10: no slower than the first build): the shipped IK
   (fused with the pose model, as ``evaluate`` and ``run`` solve it; and matched-pose only)
   against, in the same run and in ``--rounds`` rounds, (a) the shipped code with the settings of
   the session-4 start (``IpoptSettings(lm_iterations=6, lm_tol=0)``: IPOPT on every frame),
   solved alternately with the shipped configurations frame by frame (same load for all three),
   and (b) the code of earlier commits, each run by its own ``scripts/bench_ik.py`` from a ``git
   archive`` of the commit (:data:`BASELINE_REVS`: the first build, whose per-frame median was
   2.25 ms on the walk, and the session-4 start; skipped with a note when git or the commit is
   missing). The last column is the shipped fused median over the row's (median over rounds).
1. IK time per frame: the tuned per-frame IPOPT (LM predictor + small barrier, warm start) against
   IPOPT with its own default options (``IpoptSettings.untuned()``), on the same frames.
2. COBYLA (the paper's solver) against IPOPT on N sampled frames: time per frame, constraint
   satisfaction, occluded MPJPE.
3. Per-frame against trajectory mode on a stretch of frames: jitter (mean joint acceleration),
   occluded MPJPE, time per frame.

Usage::

    python scripts/bench_ik.py [--pair walk|sword] [--rounds 2] [--no-revs] [--frames 300] [--cobyla 2] [--untuned 150]

Timings on a shared machine are noisy: read the ratios and medians, not single numbers.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik import steps  # noqa: E402
from wasou_ik.evaluation import figures, jitter_mm, prepare_pair  # noqa: E402
from wasou_ik.evaluation.baselines import sample_indices  # noqa: E402
from wasou_ik.ik.per_frame import PREDICTOR_STATUS, FrameSolver, IpoptSettings, solve_frames  # noqa: E402
from wasou_ik.ik.posture import PostureWeights  # noqa: E402
from wasou_ik.ik.solver import IKProblem, make_solver  # noqa: E402
from wasou_ik.ik.trajectory import TrajectorySolver, solve_trajectory  # noqa: E402
from shared_pairs import PAIRS, load_pair  # noqa: E402  (scripts/shared_pairs.py)

#: Earlier commits timed in the same run by their own bench_ik.py (matched-pose IK, all frames).
BASELINE_REVS: dict[str, str] = {
    "first build": "db29f66",      # 2026-12-13, per-frame IK 2.25 ms (walk) / 2.60 ms (sword) quiet
    "session-4 start": "35e27cf",  # 2026-12-15, 3.3-4.0 ms (walk) / 3.35 ms (sword) quiet
}

#: The settings at the start of session 4: 6 predictor steps, IPOPT on every frame.
SESSION4_START = IpoptSettings(lm_iterations=6, lm_tol=0.0)

_MEDIAN_LINE = re.compile(r"all (\d+) frames \(tuned\): median ([0-9.]+) ms")


def extract_rev(rev: str, into: Path) -> str | None:
    """``git archive`` of ``rev`` unpacked into ``into``; the reason as text when that is impossible."""
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "archive", rev], capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"git not usable ({exc})"
    if out.returncode != 0:
        return out.stderr.decode(errors="replace").strip().splitlines()[-1] if out.stderr else "git archive failed"
    with tarfile.open(fileobj=io.BytesIO(out.stdout)) as tar:
        tar.extractall(into, filter="data")
    return None


def rev_median_ms(tree: Path, pair: str, data: str) -> tuple[float | None, str]:
    """Per-frame median (ms) of the tuned matched-pose IK over all frames, printed by ``tree``'s own
    ``scripts/bench_ik.py`` (its other sections made as short as its options allow)."""
    cmd = [sys.executable, str(tree / "scripts" / "bench_ik.py"), "--pair", pair, "--data", data,
           "--untuned", "1", "--cobyla", "0", "--frames", "25", "--rounds", "0"]
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0 and "unrecognized arguments" in out.stderr:  # a script before --rounds
        out = subprocess.run(cmd[:-2], capture_output=True, text=True, env=env, timeout=1800)
    m = _MEDIAN_LINE.search(out.stdout)
    if m is None:
        return None, f"no median line (exit {out.returncode}: {out.stderr.strip().splitlines()[-1:] or ''})"
    return float(m.group(2)), f"{m.group(1)} frames"


def paired_medians(ctx, rig) -> tuple[dict[str, float], object]:
    """Per-frame medians (ms) of the in-process configurations, solved alternately frame by frame
    (each warm-started from its own previous frame), so that every frame of each sees the same load."""
    fused, matched = steps.ik_problem(ctx.ik, prior=True), steps.ik_problem(ctx.ik, prior=False)
    runs = {label: FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, steps.posture_weights(rig), settings)
            .frames(problem) for label, settings, problem in in_process_runs(fused, matched)}
    sols: dict[str, list] = {label: [] for label in runs}
    for _ in range(fused.n_frames):
        for label, it in runs.items():
            sols[label].append(next(it))
    return ({label: 1e3 * float(np.median([s.seconds for s in v])) for label, v in sols.items()},
            sols[SHIPPED])


SHIPPED = "shipped, fused (evaluate, run)"
BASE = "session-4 start settings, fused (IPOPT every frame)"


def in_process_runs(fused, matched):
    """The in-process configurations of section 0: (label, settings, problem)."""
    return ((BASE, SESSION4_START, fused), ("shipped, matched", None, matched), (SHIPPED, None, fused))


def speed_rounds(ctx, rig, args) -> None:
    """Section 0 (module docstring)."""
    rows: dict[str, list[float]] = {}
    notes: dict[str, str] = {}
    shipped = None
    with tempfile.TemporaryDirectory() as tmp:
        trees: dict[str, Path] = {}
        if not args.no_revs:
            for name, rev in BASELINE_REVS.items():
                tree = Path(tmp) / rev
                why = extract_rev(rev, tree)
                if why is None:
                    trees[f"{name} {rev} (matched, own pipeline)"] = tree
                else:
                    notes[f"{name} {rev}"] = why
        for _ in range(args.rounds):
            for label, tree in trees.items():
                ms, note = rev_median_ms(tree, args.pair, args.data)
                if ms is None:
                    notes[label] = note
                else:
                    rows.setdefault(label, []).append(ms)
            medians, shipped = paired_medians(ctx, rig)
            for label, ms in medians.items():
                rows.setdefault(label, []).append(ms)
    print(f"\n0. IK time per frame, all frames (median ms per round; {args.rounds} rounds; the last three rows "
          f"solved alternately frame by frame, the commits in their own processes before them)")
    print(f"   {'':54s}{'rounds':>{8 * args.rounds}s}  median  shipped fused / row")
    for label, v in rows.items():
        ratio = np.median(np.array(rows[SHIPPED]) / np.array(v)) if len(v) == len(rows[SHIPPED]) else float("nan")
        print(f"   {label:54s}" + "".join(f"{x:8.2f}" for x in v) + f"  {np.median(v):6.2f}  {ratio:19.2f}")
    for label, note in notes.items():
        print(f"   {label}: not measured ({note})")
    if shipped is not None:
        alone = np.array([s.ipopt_status == PREDICTOR_STATUS for s in shipped])
        sec = np.array([s.seconds for s in shipped])
        print(f"   shipped fused, last round: {alone.mean() * 100:.0f} % of frames solved by the predictor alone "
              f"(no IPOPT call), IPOPT iterations mean {np.mean([s.iterations for s in shipped]):.2f}, "
              f"mean {1e3 * sec.mean():.2f} ms, p90 {1e3 * np.percentile(sec, 90):.2f} ms")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pair", choices=sorted(PAIRS), default="walk")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--frames", type=int, default=300, help="frames for the trajectory comparison")
    ap.add_argument("--untuned", type=int, default=150, help="frames for the tuned-vs-untuned timing")
    ap.add_argument("--cobyla", type=int, default=2, help="frames for COBYLA vs IPOPT (seconds each)")
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds of section 0 (0: skip it)")
    ap.add_argument("--no-revs", action="store_true", help="section 0 without the earlier commits' own runs")
    args = ap.parse_args()
    rig, suit, second = load_pair(args.pair, args.data)
    t0 = time.perf_counter()
    ctx = prepare_pair(suit, second, rig)
    print(f"pair {args.pair}: suit {suit.n_frames} frames, second {second.n_frames} frames at {second.fps:g} fps; "
          f"prepare {time.perf_counter() - t0:.1f} s {ctx.seconds}")
    ref, tg, truth = ctx.reference, ctx.targets_mm, ctx.truth_mm
    hid = (rig.hidden, rig.visible)
    if args.rounds > 0:
        speed_rounds(ctx, rig, args)

    def run(settings, sl):
        fs = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, PostureWeights.for_rig(rig), settings)
        return solve_frames(fs, ref.q[sl], ref.positions_mm[sl], tg[sl], ctx.second.frames[sl], ctx.second.fps, 5.0)

    # 1. tuned vs untuned IPOPT, same frames, interleaved order of runs (--untuned 0: the full run alone)
    n = min(args.untuned, len(ref.q))
    full = run(IpoptSettings(), slice(0, len(ref.q)))
    print("\n1. IPOPT time per frame (median, ms)        tuned   untuned   ratio")
    if n > 0:
        sl = slice(0, n)
        untuned = run(IpoptSettings.untuned(), sl)
        tuned = run(IpoptSettings(), sl)
        mt, mu = np.median(tuned.seconds) * 1e3, np.median(untuned.seconds) * 1e3
        print(f"   first {n} frames                         {mt:6.2f}  {mu:7.2f}   {mt / mu:5.2f}")
        print(f"   iterations (median)                      {np.median(tuned.iterations):6.0f}  "
              f"{np.median(untuned.iterations):7.0f}")
    print(f"   all {full.n_frames} frames (tuned): median {np.median(full.seconds) * 1e3:.2f} ms, "
          f"p90 {np.percentile(full.seconds, 90) * 1e3:.2f} ms, total {full.seconds.sum():.1f} s, "
          f"flagged {int(full.ik_flagged.sum())}")
    if n > 0:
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

    # 3. per-frame vs trajectory (--frames 0: skipped)
    m = min(args.frames, len(ref.q))
    if m <= 0:
        return 0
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
