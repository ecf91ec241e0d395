#!/usr/bin/env python
"""Accuracy of the hidden joints on the five shared pairs (issue 10), every method in one run.

For each pair (the first take plays the suit, the second the kimono take with its hidden joints
kept only as ground truth; takes loaded as ``wasou-ik evaluate`` does, leading T-pose cropped):

* **copy**: the matched suit pose, head-aligned (paper §7.1 alone);
* **matched IK**: the IK with the matched-pose posture term only (the IK before issue 10);
* **pose model**: the pose model of the actor learned on the suit take, alone (no matching, no IK);
* **fused**: the IK with both priors (the default), at the ``τ`` chosen leave-one-pair-out.

Columns: occluded MPJPE (mm) overall and per joint group (legs, arms, torso), ratio to copy, and
for the IK the share of frames with every visible joint within d, the frames the IK flags
(``ik_flagged``: partial, infeasible, unsolved) and those with a doubtful reference (the
matching's flags, ``doubtful_ref``), and for the fused IK the σ calibration: the share of
hidden-joint errors below 2σ.

**Speed**, matched IK against fused IK (shipped ``τ``) on the same frames: the two are solved
alternately :data:`TIMING_REPEATS` times per pair and each keeps the smallest of its per-frame
medians (the least disturbed by other processes on a shared machine); printed with the mean
IPOPT iterations per frame and the ratio.

**Leave-one-pair-out.** The two numbers set on these pairs, ``τ`` (``τ_0`` of the pose-model
term's scale: each take runs at ``τ_0 / √r``, ``r`` its two priors' disagreement, printed per pair)
and ``κ`` (the matched pose's σ per mm of visible-limb misfit, the frame's and the take's median in
quadrature), are chosen for each pair on the other four only (:func:`held_out`): ``τ`` minimises their mean ratio to copy; ``κ`` minimises the
largest distance of their 2σ coverages from :data:`COVERAGE_AIM` (the 85-99 % band is asked of
every pair, so the choice must suit each, not their mean), with their IK run at the held-out
pair's ``τ`` (``κ`` calibrates the σ of the IK that runs at that ``τ``: a larger ``τ`` leans on
the matched pose more, and its errors grow). The table prints the held-out choice
next to each pair's figures; the shipped defaults (``PRIOR_TAU``, ``MATCH_SIGMA_PER_MM``) are
printed with the all-pairs choice.

**Held-out direction** (``--reverse``): each pair with its roles exchanged, the second take playing
the suit take and the first the kimono take. Nothing was chosen on these ten takes in this order,
so the fused rows run at the shipped ``τ_0`` and ``κ`` (no leave-one-pair-out choice is made on
them): a check that the figures and the σ carry over to a suit take that is not the one the
defaults were set with (a shorter suit take than the kimono take, a different performance as
the model's data).

Usage::

    python scripts/bench_accuracy.py [--data ../shared/data] [--pairs walk,sword,...] [--taus 3,4,4.5,5,6]
                                     [--no-timing] [--reverse]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik import steps  # noqa: E402
from wasou_ik.evaluation.evaluate import prepare_pair  # noqa: E402
from wasou_ik.ik.prior_term import MATCH_SIGMA_PER_MM, PRIOR_TAU, PosePrior  # noqa: E402
from wasou_ik.rig import load_rig  # noqa: E402

from shared_pairs import FILES as PAIRS  # noqa: E402  (scripts/shared_pairs.py: the five shared pairs)

#: Aim of the 2σ coverage when choosing κ (the centre of the 85-99 % band of issue 10).
COVERAGE_AIM = 0.92
KAPPAS = (0.1, 0.125, 0.15, 0.175, 0.2, 0.25, 0.3, 0.4, 0.5)

GROUPS = ("legs", "arms", "torso")

#: Alternate matched / fused solves per pair for the speed comparison.
TIMING_REPEATS = 3


def held_out(names: list[str], candidates: Sequence[float], score: Callable[[list[str], float], float]) -> dict[str, float]:
    """Leave-one-pair-out choice: for each pair the candidate minimising ``score(other pairs, c)``
    (all pairs when there is only one); the first candidate wins a tie."""
    out = {}
    for n in names:
        pool = [m for m in names if m != n] or list(names)
        out[n] = min(candidates, key=lambda c: score(pool, c))
    return out


def held_out_kappa(names: list[str], held_tau: dict[str, float], kappas: Sequence[float],
                   coverage: Callable[[str, float, float], float]) -> dict[str, float]:
    """Leave-one-pair-out κ: for pair ``n`` the κ whose worst distance from :data:`COVERAGE_AIM`
    over the other pairs is smallest, their coverage ``coverage(pair, τ, κ)`` taken at ``n``'s own
    held-out ``τ`` (κ calibrates the IK that runs at that τ)."""
    out = {}
    for n in names:
        pool = [m for m in names if m != n] or list(names)
        out[n] = min(kappas, key=lambda k: max(abs(coverage(m, held_tau[n], k) - COVERAGE_AIM) for m in pool))
    return out


def paired_timing(ik, tau: float, repeats: int = TIMING_REPEATS) -> tuple[float, float, float, float]:
    """``(matched ms, fused ms, matched iterations, fused iterations)``: per-frame median wall time
    (smallest over ``repeats`` alternate solves) and mean IPOPT iterations per frame."""
    best = {False: float("inf"), True: float("inf")}
    iters = {}
    for _ in range(repeats):
        for prior in (False, True):
            rec = steps.solve_ik(ik, prior=prior, prior_tau=tau)
            best[prior] = min(best[prior], 1e3 * float(np.median(rec.seconds)))
            iters[prior] = float(np.mean(rec.iterations))
    return best[False], best[True], iters[False], iters[True]


def joint_group(joint: str) -> str:
    """legs (pelvis, knee, toes), arms (clavicle, shoulder, elbow) or torso (hip, spine, neck, head top)."""
    if any(k in joint for k in ("pelvis", "knee", "toe", "ankle")):
        return "legs"
    if any(k in joint for k in ("clavicle", "shoulder", "elbow", "wrist")):
        return "arms"
    return "torso"


@dataclass
class Row:
    """Errors of one method on one pair: ``(F, H)`` hidden-joint errors and optional extras."""

    err: np.ndarray
    within: float = float("nan")
    flagged: int = 0
    doubtful: int = 0
    hidden_mm: np.ndarray | None = None  # the solution's hidden joints (fused rows: for their σ)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--pairs", default=",".join(PAIRS))
    ap.add_argument("--taus", default="3,4,4.5,5,6", help="grid of the pose-model term's scale τ_0 (a take's τ = τ_0 / √r)")
    ap.add_argument("--no-timing", action="store_true", help="skip the matched/fused speed comparison")
    ap.add_argument("--reverse", action="store_true",
                    help="exchange each pair's takes (the second plays the suit take); fused at the shipped τ_0 and κ")
    args = ap.parse_args()
    names = [n for n in args.pairs.split(",") if n]
    taus = [float(t) for t in args.taus.split(",")]
    if args.reverse and PRIOR_TAU not in taus:
        taus.append(PRIOR_TAU)
    rig = load_rig()
    hidden = list(rig.hidden)
    hcols = [rig.index(j) for j in hidden]
    groups = {g: [k for k, j in enumerate(hidden) if joint_group(j) == g] for g in GROUPS}
    res: dict[str, dict[str, Row]] = {}
    fused_by_tau: dict[str, dict[float, Row]] = {}
    priors: dict[str, PosePrior] = {}
    timing: dict[str, tuple[float, float, float, float]] = {}
    t_all = time.perf_counter()
    for name in names:
        s_path, k_path = PAIRS[name][::-1] if args.reverse else PAIRS[name]
        suit = steps.load_side(Path(args.data) / s_path, rig)
        second = steps.load_side(Path(args.data) / k_path, rig)
        ctx = prepare_pair(suit, second, rig)
        truth = ctx.truth_mm[:, hcols]
        ik = ctx.ik

        def err(pos: np.ndarray) -> np.ndarray:
            return np.linalg.norm(pos[:, hcols] - ctx.truth_mm[:, hcols], axis=2)

        rows = {"copy": Row(err(ctx.copy_poses.positions_mm))}
        matched = steps.solve_ik(ik, prior=False)
        rows["matched IK"] = Row(err(matched.positions), float(matched.within_bound().mean()),
                                 int(matched.ik_flagged.sum()), int(matched.match_doubtful.sum()))
        rows["pose model"] = Row(np.linalg.norm(ik.prior.mean_mm - truth, axis=2))
        fused_by_tau[name] = {}
        priors[name] = ik.prior
        for tau in taus:
            rec = steps.solve_ik(ik, prior_tau=tau)
            fused_by_tau[name][tau] = Row(err(rec.positions), float(rec.within_bound().mean()),
                                          int(rec.ik_flagged.sum()), int(rec.match_doubtful.sum()),
                                          np.asarray(rec.positions)[:, hcols])
        res[name] = rows
        if not args.no_timing:
            timing[name] = paired_timing(ik, PRIOR_TAU)
        print(f"# {name}: {second.n_frames} frames at {second.fps:g} fps; pose model: "
              f"λ {ik.prior.model.ridge:g}, heading λ {ik.prior.model.ridge_heading:g}, "
              f"lags {ik.prior.model.features.lags_s}, suit CV {min(c.mpjpe_mm for c in ik.prior.model.cv):.1f} mm; "
              f"disagreement r {ik.prior.disagreement:.2f} (τ at the shipped τ_0: {ik.prior.take_tau(PRIOR_TAU):.2f})",
              flush=True)

    def ratio(name: str, e: np.ndarray) -> float:
        return float(np.nanmean(e) / np.nanmean(res[name]["copy"].err))

    def coverage(name: str, tau: float, kappa: float) -> float:
        row = fused_by_tau[name][tau]
        sig = priors[name].output_sigma_mm(row.hidden_mm, kappa)  # what the reconstruction reports
        e = row.err
        ok = np.isfinite(e) & np.isfinite(sig)
        return float(np.mean(e[ok] < 2 * sig[ok]))

    def tau_score(pool: list[str], t: float) -> float:
        return float(np.mean([ratio(n, fused_by_tau[n][t].err) for n in pool]))

    if args.reverse:  # held out as a whole: the shipped values, chosen on the pairs in their own order
        held_tau = {n: PRIOR_TAU for n in names}
        held_kappa = {n: MATCH_SIGMA_PER_MM for n in names}
    else:
        held_tau = held_out(names, taus, tau_score)
        held_kappa = held_out_kappa(names, held_tau, KAPPAS, coverage)
    for n in names:
        res[n]["fused"] = fused_by_tau[n][held_tau[n]]

    held = ("the shipped τ_0 and κ (pairs reversed: the second take plays the suit take)" if args.reverse else
            "the held-out τ and κ (leave-one-pair-out)")
    print(f"\nOccluded MPJPE (mm) and ratio to copy; fused at {held}; σ coverage = share of hidden-joint "
          f"errors below 2σ. One run, {time.perf_counter() - t_all:.0f} s.\n")
    head = f"{'pair':9s} {'method':11s} {'all':>6s} {'ratio':>6s} " + " ".join(f"{g:>6s} {'/copy':>5s}" for g in GROUPS)
    print(head + f" {'within d':>8s} {'IKflag':>6s} {'doubt':>5s} {'τ':>4s} {'κ':>5s} {'<2σ':>6s}")
    ratios: dict[str, list[float]] = {m: [] for m in ("copy", "matched IK", "pose model", "fused")}
    worst_group = []
    for n in names:
        cp = res[n]["copy"].err
        for m in ("copy", "matched IK", "pose model", "fused"):
            r = res[n][m]
            g_txt = []
            for g in GROUPS:
                eg, cg = np.nanmean(r.err[:, groups[g]]), np.nanmean(cp[:, groups[g]])
                g_txt.append(f"{eg:6.1f} {eg / cg:5.2f}")
                if m == "fused":
                    worst_group.append((eg / cg, n, g))
            q = ratio(n, r.err)
            ratios[m].append(q)
            extra = ""
            if m in ("matched IK", "fused"):
                extra = f" {100 * r.within:7.2f}% {r.flagged:6d} {r.doubtful:5d}"
            if m == "fused":
                extra += f" {held_tau[n]:4g} {held_kappa[n]:5g} {100 * coverage(n, held_tau[n], held_kappa[n]):5.1f}%"
            print(f"{n:9s} {m:11s} {np.nanmean(r.err):6.1f} {q:6.3f} " + " ".join(g_txt) + extra)
    print("\nmean ratio to copy: " + ", ".join(f"{m} {np.mean(v):.3f}" for m, v in ratios.items()))
    w = max(worst_group)
    print(f"worst fused joint group against copy: {w[1]} {w[2]} {w[0]:.2f}")
    all_tau = min(taus, key=lambda t: tau_score(names, t))
    all_kappa = min(KAPPAS, key=lambda k: max(abs(coverage(n, all_tau, k) - COVERAGE_AIM) for n in names))
    print(f"{'choice on these reversed pairs' if args.reverse else 'all-pairs choice'}: τ {all_tau:g} (shipped PRIOR_TAU {PRIOR_TAU:g}), κ {all_kappa:g} "
          f"(shipped MATCH_SIGMA_PER_MM {MATCH_SIGMA_PER_MM:g})")
    if PRIOR_TAU in taus:
        print(f"σ coverage (<2σ) at the shipped τ {PRIOR_TAU:g}, κ {MATCH_SIGMA_PER_MM:g} (what evaluate and run use): "
              + ", ".join(f"{n} {100 * coverage(n, PRIOR_TAU, MATCH_SIGMA_PER_MM):.1f} %" for n in names))
    print("per τ (mean ratio over the pairs): " + ", ".join(
        f"{t:g}: {np.mean([ratio(n, fused_by_tau[n][t].err) for n in names]):.3f}" for t in taus))
    if args.no_timing:
        return 0
    print(f"\nIK speed, matched IK against fused (τ {PRIOR_TAU:g}), the same frames solved alternately "
          f"{TIMING_REPEATS}×, smallest per-frame median (ms) and mean IPOPT iterations per frame:")
    for n in names:
        mm, mf, im, itf = timing[n]
        print(f"  {n:9s} matched {mm:5.2f} ms ({im:5.2f} it)  fused {mf:5.2f} ms ({itf:5.2f} it)  ratio {mf / mm:.2f}")
    rat = [timing[n][1] / timing[n][0] for n in names]
    print(f"  median ratio fused / matched over the pairs: {np.median(rat):.2f} (max {max(rat):.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
