"""Benchmark of the matching stage (issue 4): time, iterations, energy, bound and warp error.

Cases (each run in a fresh subprocess so that its peak memory, ``ru_maxrss``, is its own):

* ``paper``: the paper's size, 390 suit x 440 kimono frames at the matching rate (59.94 fps), 5
  visible joints, k = 200. Suit = ``cmu_131/131_01`` file frames 300:690 (120 fps, walking
  throughout) given as a 59.94 fps take (the walk at half speed, so that the matching sees 390
  frames); kimono = the same take played 13 % slower with a
  ±10 % speed wobble, 2 mm noise, 10 % dropped samples, moved 0.73 m. Presets ``paper``
  (§8.2.1 exactly) and ``default`` (first-pass time map), solvers ``trws`` (TRW-S + ICM) and
  ``dp`` (exact shared warp).
* ``long``: a 10,000-frame pair (smooth synthetic 3-D curves, 5 joints, ±20 % warp, same noise and
  dropout), preset ``default``, both solvers. Targets: <= 30 s, <= 2 GB peak.

Times are medians of :data:`REPEATS` runs for the paper case and the DTW reference (one run for
the long case). The reference in the same run is dtaidistance's multivariate DTW (``dtw_ndim.warping_path``, C
library) on the same visible-joint trajectories (missing samples linearly interpolated for DTW
only, since DTW cannot skip them); its warp error is measured the same way (the path turned into
a kimono -> suit map by averaging the suit frames paired with each kimono frame).

Two accuracy tables follow (issue 11):

* ``hard``: generated hard pairs from ``131_01`` (:func:`matching.warp.hard_pair`: file frames
  260:800 at 120 fps, ±20 % warp, 2 s standing prefix, turned 0/30/90/180°, moved 0.7 m, kimono
  at 120 and at 60 fps), both solvers: median error and share within 2 frames (frames at the
  matching rate, non-prefix frames), crossings, yaw error; and the rate policy (the 90° pair at
  120 fps and decimated to 60 fps: median map difference in 60-fps frames).
* ``pairs``: the five shared pairs against the whole-body oracle
  (:mod:`wasou_ik.evaluation.match_oracle`: slope-constrained DTW, pace 1/2 to 2, on all joints of
  the hidden truth, placed as the IK places the suit pose: turned by the matching's yaw, heads together): median and p95
  ``|τ − τ_oracle|`` (frames at the matching rate); the issue's figures (share of frames more than
  0.5 s off, the share of those flagged, the share of the others flagged: neither far nor without a
  counterpart); frames without a counterpart and their flagged share; the same for frames far *and*
  worse than the oracle (copy error above the oracle's by more than its spread within ±2 frames);
  the copy error (hidden joints, mm) of the matching's map, of the three candidate oracles
  (head-relative = the oracle, world positions, per-frame shape) and of the visible-joint posture map;
  how often the world and shape oracles are more than 0.5 s from the head-relative one; and how often the
  visible-joint posture map (the oracle's own slope-constrained DTW on the visible joints alone) is more than
  0.5 s from the oracle: what a map that sees no hidden joint cannot help. Nothing in the
  matching is tuned on these pairs, so there is no leave-one-pair-out split.

Run::

    python scripts/bench_matching.py            # all cases, a table on stdout
    python scripts/bench_matching.py --case paper
    python scripts/bench_matching.py --case hard     # or pairs
    python scripts/bench_matching.py --case oracle-ik   # candidate oracles as the IK's time map (~4 min)
    python scripts/bench_matching.py --case chains      # chain moves against the plain loop, same process
    python scripts/bench_matching.py --curve    # paper case: TRW-S sweeps vs bound vs energy

The paper case also runs the default preset with the paper's k = 200 (``default k200``), since the
default preset uses k = 64 (same labels on these cases, a third of the memory on long takes).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from shared_pairs import FILES  # noqa: E402  (scripts/shared_pairs.py: the five shared pairs)

from matching.rate import PAPER_RATE  # noqa: E402

RATE = PAPER_RATE
VISIBLE = ("head", "right_wrist", "left_wrist", "right_ankle", "left_ankle")
#: The visible left/right pairs, as :func:`wasou_ik.steps.match_takes` passes them (the mirror test).
PAIRS_LR = (("left_wrist", "right_wrist"), ("left_ankle", "right_ankle"))
#: Runs per timing on the paper case (and for DTW); the median is printed (the first run is cold).
REPEATS = 3


def shared_data() -> Path:
    import os

    return Path(os.environ.get("WASOU_SHARED_DATA", ROOT.parent / "shared" / "data"))


def paper_case() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from matching.warp import warp_take
    from wasou_ik.io import load_take

    take = load_take(shared_data() / "cmu_131" / "131_01.bvh", rig="paper25").select(list(VISIBLE))
    suit = np.array(take.positions[300:690])  # 120 fps, the walking part (no standing still at the ends)
    c = np.arange(440, dtype=float)
    ratio = 389.0 / 439.0
    om = 2 * np.pi / 200.0
    w = ratio * (c + 0.1 / om * np.sin(om * c))
    w = w * (389.0 / w[-1])
    kim = warp_take(suit, w, 2.0, 0.1, np.random.default_rng(3)) + np.array([731.0, -254.0, 0.0])
    return suit, kim, w  # given to the matcher as 59.94 fps takes: 390 x 440 frames at the matching rate


def long_case(n: int = 10_000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from matching.warp import smooth_warp, warp_take

    rng = np.random.default_rng(4)
    t = np.arange(n) / RATE
    suit = np.zeros((n, 5, 3))
    for j in range(5):
        for d in range(3):
            f = rng.uniform(0.05, 1.2, 6)
            a = rng.uniform(50, 300, 6) / (1 + f)
            ph = rng.uniform(0, 2 * np.pi, 6)
            suit[:, j, d] = (a[:, None] * np.sin(2 * np.pi * f[:, None] * t[None, :] + ph[:, None])).sum(axis=0)
        suit[:, j, 0] += 150.0 * t  # slow drift: the performance travels
    w = smooth_warp(n, amplitude=0.2, period=300.0, ratio=1.0, phase=0.3)
    kim = warp_take(suit, w, 2.0, 0.1, np.random.default_rng(5)) + np.array([500.0, 200.0, 0.0])
    return suit, kim, w


def warp_error(k2s: np.ndarray, w: np.ndarray) -> dict:
    e = np.abs(np.asarray(k2s) - w)
    return {"median": float(np.median(e)), "within2": float(np.mean(e <= 2.0)), "max": float(e.max())}


def dtw_reference(suit: np.ndarray, kim: np.ndarray, w: np.ndarray, window: int | None) -> dict:
    from dtaidistance import dtw_ndim

    from matching.invariant import filled

    s, k = (filled(a).reshape(len(a), -1) for a in (suit, kim))
    s = s - s.mean(axis=0)  # DTW has no alignment: centre both (the offset is known to be rigid)
    k = k - k.mean(axis=0)
    kw = {"use_c": True}
    if window is not None:
        kw["window"] = window
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        path = dtw_ndim.warping_path(s, k, **kw)
        times.append(time.perf_counter() - t0)
    sec = float(np.median(times))
    p = np.asarray(path)
    k2s = np.bincount(p[:, 1], weights=p[:, 0], minlength=len(k)) / np.maximum(np.bincount(p[:, 1], minlength=len(k)), 1)
    return {"seconds": sec, "error": warp_error(k2s, w)}


def preset_params(preset: str):
    """``paper``, ``default`` or ``default k200`` (the default preset with the paper's k = 200)."""
    from matching import MatchParams

    if preset == "default k200":
        return MatchParams.default().with_(k=200)
    return MatchParams.preset(preset)


def run_one(case: str, preset: str, solver: str) -> dict:
    from matching import match

    suit, kim, w = paper_case() if case == "paper" else long_case()
    params = preset_params(preset)
    times = []
    for _ in range(REPEATS if case == "paper" else 1):
        t0 = time.perf_counter()
        corr = match(suit, kim, joints=VISIBLE, fps=RATE, params=params, solver=solver, mirror_pairs=PAIRS_LR)
        times.append(time.perf_counter() - t0)
    sec = float(np.median(times))
    out = {"case": case, "preset": preset, "solver": solver, "n_suit": len(suit), "n_kimono": len(kim),
           "seconds": sec, "iterations": corr.iterations, "energy": corr.energy.total,
           "lower_bound": corr.lower_bound, "gap": corr.energy.total - corr.lower_bound,
           "crossings": corr.crossings, "error": warp_error(corr.kimono_to_suit, w),
           "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
    return out


def run_dtw(case: str) -> dict:
    suit, kim, w = paper_case() if case == "paper" else long_case()
    r = dtw_reference(suit, kim, w, window=None if case == "paper" else 600)
    r.update(case=case, preset="-", solver="dtaidistance dtw_ndim" + ("" if case == "paper" else " (window 600)"),
             peak_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    return r


def child(args: list[str]) -> dict:
    r = subprocess.run([sys.executable, __file__, "--child", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", choices=("paper", "long", "hard", "pairs", "oracle-ik", "chains", "all"),
                    default="all")
    ap.add_argument("--curve", action="store_true",
                    help="paper case, TRW-S + ICM: lower bound and energy against the number of sweeps")
    ap.add_argument("--child", nargs="*", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child is not None:
        res = run_dtw(a.child[0]) if a.child[1] == "dtw" else run_one(*a.child)
        print(json.dumps(res))
        return
    if a.curve:
        curve()
        return
    cases = ("paper", "long") if a.case == "all" else tuple(c for c in (a.case,) if c in ("paper", "long"))
    if cases:
        speed_table(cases)
    if a.case in ("hard", "all"):
        hard_table()
    if a.case in ("pairs", "all"):
        pairs_table()
    if a.case == "oracle-ik":
        oracle_ik_table()
    if a.case == "chains":
        chains_table()


def speed_table(cases: tuple[str, ...]) -> None:
    """Time, energy, bound and warp error of the paper-size and 10,000-frame cases, with the DTW baseline."""
    rows = []
    for case in cases:
        runs = [("paper", "trws"), ("paper", "dp"), ("default", "trws"), ("default k200", "trws"), ("default", "dp")] \
            if case == "paper" else [("default", "trws"), ("default", "dp")]
        rows.append(child([case, "dtw"]))
        for preset, solver in runs:
            rows.append(child([case, preset, solver]))
    base = {r["case"]: r["seconds"] for r in rows if r["preset"] == "-"}
    print(f"{'case':6} {'preset':12} {'solver':32} {'sec':>7} {'x DTW':>6} {'iter':>5} {'energy':>12} "
          f"{'bound':>12} {'gap %':>7} {'cross':>5} {'med err':>7} {'<=2f %':>7} {'max':>6} {'peak MB':>8}")
    for r in rows:
        e = r["error"]
        gap = 100 * r["gap"] / abs(r["energy"]) if "energy" in r else float("nan")
        print(f"{r['case']:6} {r['preset']:12} {r['solver']:32} {r['seconds']:7.3f} {r['seconds'] / base[r['case']]:6.0f} "
              f"{r.get('iterations', 0):5d} {r.get('energy', float('nan')):12.0f} {r.get('lower_bound', float('nan')):12.0f} "
              f"{gap:7.2f} {r.get('crossings', 0):5d} {e['median']:7.3f} {100 * e['within2']:7.1f} {e['max']:6.1f} "
              f"{r['peak_mb']:8.0f}")


def hard_table(seed_base: int = 0) -> None:
    """Generated hard pairs from 131_01 (see the module docstring); the same cases as tests/test_matching_hard.py."""
    from matching import match
    from matching.handedness import mirror_image
    from matching.warp import hard_pair
    from wasou_ik.io import load_take

    take = load_take(shared_data() / "cmu_131" / "131_01.bvh", rig="paper25").select(list(VISIBLE))
    suit, fps = np.array(take.positions[260:800]), float(take.fps)
    print()
    print("hard pairs from cmu_131/131_01 (file frames 260:800, ±20 % warp, 2 s standing prefix, 0.7 m shift); "
          "errors in frames at the matching rate over the non-prefix frames")
    print(f"{'solver':6} {'mirror':>6} {'ratio':>5} {'yaw':>5} {'kim fps':>7} {'med err':>7} {'<=2f %':>7} {'max':>6} "
          f"{'cross':>5} {'yaw err':>7} {'flagged':>7} {'sec':>6}  pass")
    shift = np.array([700.0, 0.0, 0.0])
    cols = [(VISIBLE.index(a), VISIBLE.index(b)) for a, b in PAIRS_LR]
    for solver in ("trws", "dp"):
        for mirrored in (False, True):  # the act as recorded, and performed to the other side
            for yaw in (0, 30, 90, 180):
                for kfps in (120.0, 60.0):
                    kim, truth, npre = hard_pair(suit, fps, kfps, yaw_deg=yaw, shift_mm=shift, prefix_s=2.0,
                                                 rng=np.random.default_rng(seed_base + yaw + int(kfps)))
                    kim = mirror_image(kim, cols) if mirrored else kim
                    c = match(suit, kim, joints=VISIBLE, fps=fps, kimono_fps=kfps, solver=solver, reference="head",
                              mirror_pairs=PAIRS_LR)
                    e = np.abs(c.kimono_to_suit - truth)[npre:] * c.match_fps / fps
                    dy = (c.yaw_deg - (-yaw if mirrored else yaw) + 180) % 360 - 180  # M R(ψ) = R(-ψ) M
                    ok = (np.median(e) <= 0.5 and np.mean(e <= 2) >= 0.99 and c.crossings == 0 and abs(dy) <= 3
                          and c.mirrored == mirrored)
                    print(f"{solver:6} {'yes' if mirrored else 'no':>6} {c.handedness.ratio:5.2f} {yaw:5d} {kfps:7.0f} "
                          f"{np.median(e):7.3f} {100 * np.mean(e <= 2):7.1f} {e.max():6.1f} "
                          f"{c.crossings:5d} {dy:7.2f} {c.flag_summary().count:7d} {c.seconds:6.2f}  "
                          f"{'yes' if ok else 'NO'}", flush=True)
    kim, truth, npre = hard_pair(suit, fps, 120.0, yaw_deg=90, shift_mm=shift, prefix_s=2.0,
                                 rng=np.random.default_rng(seed_base + 90 + 120))
    a = match(suit, kim, joints=VISIBLE, fps=120.0)
    b = match(suit[::2], kim[::2], joints=VISIBLE, fps=60.0)
    n = min(len(b.kimono_to_suit), len(a.kimono_to_suit[::2]))
    d = np.abs(a.kimono_to_suit[::2][:n] / 2.0 - b.kimono_to_suit[:n])
    print(f"rate policy: the 90° pair at 120 fps and decimated to 60 fps: map difference median {np.median(d):.3f}, "
          f"max {d.max():.2f} frames at 60 fps; energies {a.energy.total:.0f} / {b.energy.total:.0f}")


#: The five shared pairs (first = suit take), ``../shared/data``: one list, scripts/shared_pairs.py.
PAIRS = {f"{Path(s).parent.name} {Path(s).stem.rsplit('_', 1)[-1]}->{Path(k).stem.rsplit('_', 1)[-1]}": (s, k)
         for s, k in FILES.values()}


def pairs_table() -> None:
    """The five shared pairs against the whole-body oracle (hidden truth of the second take)."""
    from matching import match
    from matching.posture_map import posture_map
    from wasou_ik.evaluation.match_oracle import PLACEMENTS, agreement, copy_error, copy_table, oracle, placement_of
    from wasou_ik.rig import load_rig
    from wasou_ik.steps import load_side, suit_as_matched

    rig = load_rig()
    vis = list(rig.visible)
    vis_idx = np.array([rig.joints.index(j) for j in vis])
    hid_idx = np.array([rig.joints.index(j) for j in rig.hidden])
    ref = vis.index(rig.reference)
    pct = lambda x: f"{100 * x:.1f}" if np.isfinite(x) else "-"  # noqa: E731
    print()
    print("five shared pairs vs the whole-body oracle (slope-constrained DTW, pace 1/2-2, on all joints placed as the "
          "IK places the suit pose: turned by the yaw, heads together); frames at the matching rate")
    print(f"{'':20} {'':6} {'':6} {'':13} {'issue: >0.5 s off':>28} {'no counterpart':>20} "
          f"{'far and worse than the oracle':>30}  copy error, hidden joints (mm)")
    print(f"{'pair':20} {'frames':>6} {'yaw':>6} {'med':>6} {'p95':>6} {'far %':>7} {'flagged %':>9} "
          f"{'others fl. %':>12} {'unmatched %':>11} {'flagged %':>9} {'worse %':>7} {'flagged %':>9} "
          f"{'others fl. %':>12}  {'map':>5} " + " ".join(f"{k:>6}" for k in PLACEMENTS)
          + f" {'vis map':>7}  {'world/shape far from head %':>27}  flags (plateau/jump/low conf./disagree)"
          + "  oracle held % / slowest pace % / span %  vis map far %")
    tot = {k: 0 for k in ("far", "far_fl", "near", "near_fl", "worse", "worse_fl", "nw", "nw_fl")}
    for name, (sp, kp) in PAIRS.items():
        suit = load_side(shared_data() / sp, rig)  # as evaluate reads them (a leading T-pose dropped)
        second = load_side(shared_data() / kp, rig)
        rate = RATE
        k_m = second.resample(rate)
        c = match(suit.select(vis).positions, second.select(vis).positions, joints=tuple(vis), fps=suit.fps,
                  kimono_fps=second.fps, up_axis=suit.up_axis, reference=rig.reference,
                  mirror_pairs=rig.lateral_pairs(vis))
        suit = suit_as_matched(suit, c, rig)  # its mirror image when the second take mirrors it
        s_m = suit.resample(rate)
        k_own = k_m.frames * (second.fps / rate)
        tau = c.suit_time(k_own) * (rate / suit.fps) - s_m.first_frame
        flagged = c.flagged(k_own)
        pl = placement_of(c, tuple(rig.joints))
        table = copy_table(s_m.positions, k_m.positions, hid_idx, pl)
        orcs = {kind: oracle(s_m.positions, k_m.positions, pl.up, rate, replace(pl, kind=kind)) for kind in PLACEMENTS}
        orc = orcs[PLACEMENTS[0]]
        if orc.note:
            print(f"  ({name}: match oracle: {orc.note})")
        a = agreement(tau, orc, flagged, rate, table)
        far = np.abs(tau - orc.tau) > 0.5 * rate
        near = ~far & ~orc.unmatched
        e_orc, e_map = copy_error(s_m.positions, k_m.positions, orc.tau, hid_idx, pl), \
            copy_error(s_m.positions, k_m.positions, tau, hid_idx, pl)
        spread = np.max([copy_error(s_m.positions, k_m.positions, orc.tau + d, hid_idx, pl)
                         for d in range(-2, 3)], axis=0) - e_orc
        worse = far & (e_map - e_orc > spread)
        nw = ~worse & ~orc.unmatched
        for key, m in (("far", far), ("near", near), ("worse", worse), ("nw", nw)):
            tot[key] += int(m.sum())
            tot[key + "_fl"] += int((m & flagged).sum())
        from matching.alignment import turn
        vm = posture_map(k_m.positions[:, vis_idx], turn(s_m.positions[:, vis_idx], pl.yaw_deg, pl.up), ref)
        copies = [float(copy_error(s_m.positions, k_m.positions, o.tau, hid_idx, pl).mean()) for o in orcs.values()]
        vis_copy = float(copy_error(s_m.positions, k_m.positions, vm, hid_idx, pl).mean())
        # the oracle's own DTW on the visible joints alone: how far a map that sees no hidden joint must stay
        vis_far = float(np.mean(np.abs(vm - orc.tau) > 0.5 * rate))
        apart = [100 * float(np.mean(np.abs(orcs[k].tau - orc.tau) > 0.5 * rate)) for k in PLACEMENTS[1:]]
        k = c.flag_summary().by_kind
        print(f"{name:20} {len(tau):6d} {c.yaw_deg:6.1f} {a.median_frames:6.1f} {a.p95_frames:6.1f} "
              f"{pct(a.far_fraction):>7} {pct(a.far_flagged):>9} {pct(a.near_flagged):>12} "
              f"{pct(a.unmatched_fraction):>11} {pct(a.unmatched_flagged):>9} {pct(a.worse_fraction):>7} "
              f"{pct(a.worse_flagged):>9} {pct(a.not_worse_flagged):>12}  {a.copy_mm:5.0f} "
              + " ".join(f"{e:6.0f}" for e in copies) + f" {vis_copy:7.0f}  "
              + f"{'/'.join(f'{x:.0f}' for x in apart):>27}  "
              f"{k['plateau']}/{k['jump']}/{k['low_confidence']}/{k.get('disagree', 0)}"
              f"  {pct(a.oracle_held_fraction)} / {pct(a.oracle_slowest_fraction)} / {pct(a.oracle_span_fraction)}"
              f"  {pct(vis_far):>8}", flush=True)
    sh = lambda a, b: f"{100 * tot[a] / max(tot[b], 1):.1f}"  # noqa: E731
    print(f"{'all five (pooled)':20} {'':6} {'':6} {'':6} {'':6} {'':7} {sh('far_fl', 'far'):>9} {sh('near_fl', 'near'):>12} "
          f"{'':11} {'':9} {'':7} {sh('worse_fl', 'worse'):>9} {sh('nw_fl', 'nw'):>12}")


def oracle_ik_table() -> None:
    """Each candidate oracle's map as the IK's time map: default ``evaluate`` with the matching's map replaced.

    This judges an oracle by what the IK makes of its pairing (occluded MPJPE, mm), beside the copy
    error (hidden joints of the placed suit pose). The replacement is done here, by wrapping
    :func:`wasou_ik.steps.match_takes` for the run: the oracle knows the hidden truth, so the
    library has no option for it.
    """
    import wasou_ik.steps as steps
    from wasou_ik.evaluation.evaluate import evaluate_pair
    from wasou_ik.evaluation.match_oracle import PLACEMENTS, oracle, placement_of
    from wasou_ik.rig import load_rig

    rig = load_rig()
    original = steps.match_takes
    kinds = ("matching",) + PLACEMENTS
    print()
    print("candidate oracles as the IK's time map (default evaluate; occluded MPJPE mm / copy mm)")
    print(f"{'pair':20} " + " ".join(f"{k:>15}" for k in kinds))
    for name, (sp, kp) in PAIRS.items():
        suit = steps.load_side(shared_data() / sp, rig)
        second = steps.load_side(shared_data() / kp, rig)
        s_m, k_m = suit.resample(RATE), second.resample(RATE)
        cells = []
        for kind in kinds:
            def match_takes(s, k, r, **kw):
                corr = original(s, k, r, **kw)
                if kind == "matching":
                    return corr
                pl = replace(placement_of(corr, tuple(rig.joints)), kind=kind)
                tau = oracle(s_m.positions, k_m.positions, pl.up, RATE, pl).tau
                own = np.interp(corr.kimono_frames.astype(float), k_m.frames * (second.fps / RATE),
                                (tau + s_m.first_frame) * (suit.fps / RATE))
                return replace(corr, kimono_to_suit=own)
            steps.match_takes = match_takes
            try:
                ev, _, _ = evaluate_pair(suit, second, rig)
            finally:
                steps.match_takes = original
            cells.append(f"{ev.ik.occluded_mpjpe_mm:6.1f} / {ev.baselines['copy'].occluded_mpjpe_mm:5.0f}")
        print(f"{name:20} " + " ".join(f"{c:>15}" for c in cells), flush=True)


def plain_chain_moves(g, choice: np.ndarray, max_rounds: int = 50) -> np.ndarray:
    """The chain moves before session 4: every joint re-solved every round, its look-ups rebuilt each time."""
    from matching import decode
    from matching.dp import solve_chain

    choice = np.asarray(choice).copy()
    J, nm = g.n_joints, g.n_suit
    for _ in range(max_rounds):
        changed = False
        for j in range(J):
            lab, un, sigma, a1, a2 = decode._chain_of(g, j, choice)
            nodes = np.arange(nm) * J + j
            current = decode._chain_energy(lab, un, choice[nodes], sigma, a1, a2)
            res = solve_chain(lab, un, a1=a1, a2=a2, sigma=sigma)
            if res.energy < current - 1e-9 * max(1.0, abs(current)):
                choice[nodes] = np.argmax((lab == res.labels[:, None]) & g.real[nodes], axis=1)
                changed = True
        if not changed:
            break
    return choice


def chains_table(repeats: int = 5) -> None:
    """Paper case: the chain moves (matching.decode.monotone_chains) against :func:`plain_chain_moves` on the
    same graphs, alternating in one process (same labels asserted); medians of ``repeats``."""
    import matching.api as api
    from matching import decode

    suit, kim, _ = paper_case()
    grabbed = {}
    original = api.monotone_chains
    api.monotone_chains = lambda g, c: (grabbed.update(g=g, c=c), original(g, c))[1]
    print()
    print("chain moves on the paper case: shipped / plain loop (same process, alternating)")
    try:
        for preset in ("paper", "default k200", "default"):
            api.match(suit, kim, joints=VISIBLE, fps=RATE, params=preset_params(preset))
            g, c = grabbed["g"], grabbed["c"]
            t_new, t_old = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                new = decode.monotone_chains(g, c)[0]
                t_new.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                old = plain_chain_moves(g, c)
                t_old.append(time.perf_counter() - t0)
                assert np.array_equal(new, old)
            a, b = float(np.median(t_new)), float(np.median(t_old))
            print(f"{preset:14} {a:6.3f} s / {b:6.3f} s = {a / b:.2f}", flush=True)
    finally:
        api.monotone_chains = original


def curve(sweeps: tuple[int, ...] = (1, 2, 5, 10, 20, 50, 100, 200)) -> None:
    """TRW-S convergence on the paper case: bound, energy after ICM and gap against the sweeps run.

    Each row is a fresh ``match`` with ``iterations = n`` (``bound_every = 0``: no early stop).
    """
    from matching import match

    suit, kim, w = paper_case()
    print(f"{'preset':8} {'sweeps':>6} {'sec':>7} {'bound':>12} {'energy':>12} {'gap %':>7} {'med err':>7}")
    for preset in ("default", "paper"):
        for n in sweeps:
            p = preset_params(preset).with_(k=200, iterations=n, bound_every=0)
            t0 = time.perf_counter()
            c = match(suit, kim, joints=VISIBLE, fps=RATE, params=p)
            sec = time.perf_counter() - t0
            e = c.energy.total
            print(f"{preset:8} {n:6d} {sec:7.2f} {c.lower_bound:12.0f} {e:12.0f} {100 * (e - c.lower_bound) / e:7.2f} "
                  f"{warp_error(c.kimono_to_suit, w)['median']:7.3f}", flush=True)


if __name__ == "__main__":
    main()
