#!/usr/bin/env python
"""How much of the occluded error is the matching and how much the IK? (issue 5, research tool)

For one take pair, the same IK (per-frame, default posture weights, d = 5 mm) and the same copy
baseline (the head-aligned suit pose at the matched time, §7.1) are run on three correspondences
``s(k)`` (fractional suit frame for every second-take frame ``k``):

(a) **oracle**: from the hidden ground truth. The cost of pairing second frame ``k`` with suit
    frame ``n`` is ``c(k, n) = Σ_{j ∈ J} ‖(X^2_j(k) − X^2_re(k)) − (X^s_j(n) − X^s_re(n))‖``
    over *all* joints, head-relative (head-aligned). A DTW over ``c`` (monotone, steps
    (1,0), (0,1), (1,1)) gives the path; ``s(k)`` is the mean suit frame of the path at ``k``,
    smoothed by a 9-frame moving average and made monotone. This is "how good could it be"
    with a perfect time match; it uses the truth and is NOT part of the library.
(a'') **oracle_f**: per second frame the suit frame of least ``c(k, n)`` (not monotone).
(a') **oracle_l**: the same on pelvis-local poses (origin hip, axes from the pelvis line and the
    lower spine), i.e. invariant to where the actor faces: the same moment of the motion.
(b) **DTW on visible joints**: the same DTW on the visible joints only (head, wrists, ankles),
    positions relative to each take's mean visible position (the issue's "quick" reference).
(c) **ours**: ``matching.match`` with the default preset, as ``wasou-ik evaluate`` runs it.

Usage::

    python scripts/diagnose_matching_ik.py --pair sword
    python scripts/diagnose_matching_ik.py --pair walk [--weights spine=20,...]

Measured (2026-12-13, default weights; IK with the re-orientation of :mod:`wasou_ik.ik.orientation`,
in brackets without it, ``--no-align``)::

    sword 08->09   copy mm   IK mm           |  walk 01->02   copy mm   IK mm
    oracle           143.1    76.7 (90.4)    |  oracle           90.6    45.5 (49.8)
    oracle_f         132.3    68.9 (75.7)    |  oracle_f         70.7    42.8 (45.0)
    dtw (visible)    155.6    88.0 (102.4)   |  dtw (visible)   108.9    51.1 (52.6)
    ours             200.0    92.7 (117.6)   |  ours            106.6    49.1 (50.3)

i.e. on the sword a perfect time match would take ~16 mm (17 %) off the IK error and the
re-orientation took 25 mm; on the walk our matching is as good as a visible-joint DTW and the
oracle gains only 4 mm.

Prints, per correspondence: copy and IK occluded MPJPE (mm), their ratio, knee/elbow errors and
the mean |s(k) − s_oracle(k)| in suit frames. ``--no-align`` starts the IK from the copy pose
(the behaviour before :mod:`wasou_ik.ik.orientation`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik.evaluation import figures, prepare_pair  # noqa: E402
from wasou_ik.ik.orientation import align_to_visible  # noqa: E402
from wasou_ik.ik.per_frame import FrameSolver, solve_frames  # noqa: E402
from wasou_ik.ik.posture import PostureWeights  # noqa: E402
from wasou_ik.ik.reference import reference_poses  # noqa: E402
from wasou_ik.rig import load_rig  # noqa: E402
from shared_pairs import PAIRS, load_pair  # noqa: E402  (scripts/shared_pairs.py)



def dtw_path(cost: np.ndarray) -> np.ndarray:
    """Minimum-cost monotone path through ``cost`` (K, N); rows of (k, n).

    Subsequence DTW: the path covers every row ``k`` (second-take frames) but may start and end at
    any column (the suit take may hold more of the performance than the second take)."""
    k, n = cost.shape
    acc = np.full((k, n), np.inf)
    acc[0] = cost[0]
    for i in range(1, k):
        diag = np.concatenate([[np.inf], acc[i - 1, :-1]])
        best = np.minimum(acc[i - 1], diag) + cost[i]
        # horizontal moves (0, 1) within the row: running minimum of best[j] − Σ cost up to j
        row = np.empty(n)
        row[0] = best[0]
        for j in range(1, n):
            row[j] = min(best[j], row[j - 1] + cost[i, j])
        acc[i] = row
    i, j = k - 1, int(np.argmin(acc[k - 1]))
    path = [(i, j)]
    while i > 0:
        cands = []
        if i > 0 and j > 0:
            cands.append((acc[i - 1, j - 1], i - 1, j - 1))
        if i > 0:
            cands.append((acc[i - 1, j], i - 1, j))
        if j > 0:
            cands.append((acc[i, j - 1], i, j - 1))
        if not cands:
            break
        _, i, j = min(cands)
        path.append((i, j))
    return np.array(path[::-1])


def path_to_times(path: np.ndarray, k: int, smooth: int = 9) -> np.ndarray:
    """Mean suit index per row ``k`` of a DTW path, moving-average smoothed, monotone."""
    s = np.zeros(k)
    cnt = np.zeros(k)
    np.add.at(s, path[:, 0], path[:, 1])
    np.add.at(cnt, path[:, 0], 1)
    s = s / cnt
    if smooth > 1:
        pad = smooth // 2
        sp = np.pad(s, pad, mode="edge")
        s = np.convolve(sp, np.ones(smooth) / smooth, mode="valid")
    return np.maximum.accumulate(s)


def pelvis_local(pos: np.ndarray, joints: tuple[str, ...]) -> np.ndarray:
    """Positions (K, J, 3) in each frame's pelvis frame: origin at the hip, ``x`` along
    right→left pelvis, ``z`` towards the lower spine (orthonormalised), ``y = z × x``."""
    hip = pos[:, joints.index("hip")]
    x = pos[:, joints.index("left_pelvis")] - pos[:, joints.index("right_pelvis")]
    z = pos[:, joints.index("lower_spine")] - hip
    x = x / np.linalg.norm(x, axis=1, keepdims=True)
    z = z - np.sum(z * x, axis=1, keepdims=True) * x
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    y = np.cross(z, x)
    basis = np.stack([x, y, z], axis=2)  # columns
    return np.einsum("kjc,kcd->kjd", pos - hip[:, None, :], basis)


def pairwise_cost(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``c(k, n) = Σ_j ‖a[k, j] − b[n, j]‖`` for (K, J, 3) and (N, J, 3), NaN joints skipped."""
    out = np.zeros((len(a), len(b)))
    for j in range(a.shape[1]):
        d = np.linalg.norm(a[:, None, j] - b[None, :, j], axis=2)
        out += np.nan_to_num(d, nan=0.0)
    return out


def evaluate_times(ctx, s_time: np.ndarray, weights: PostureWeights | None = None, align: bool = True) -> dict:
    """Copy and IK figures for the correspondence ``s_time`` (suit frame numbers per second frame).

    The copy baseline is the head-aligned suit pose; the IK starts from it re-oriented onto the
    visible joints (:func:`wasou_ik.ik.orientation.align_to_visible`) unless ``align`` is false.
    """
    rig = ctx.rig
    ref_i = rig.joints.index(rig.reference)
    kim_head = ctx.targets_mm[:, list(rig.visible).index(rig.reference)]
    ref = reference_poses(ctx.fk, ctx.layout, ctx.q_suit, ctx.suit.first_frame, s_time, kim_head, ref_i,
                          offset_mm=ctx.correspondence.offset_mm)
    copy = ref
    if align:
        ref = align_to_visible(copy, ctx.targets_mm, rig.joints, rig.visible, ctx.second.fps,
                               reference_joint=rig.reference, feet=rig.feet)
    fs = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, weights or PostureWeights.for_rig(rig))
    t0 = time.perf_counter()
    rec = solve_frames(fs, ref.q, ref.positions_mm, ctx.targets_mm, ctx.second.frames, ctx.second.fps, 5.0)
    secs = time.perf_counter() - t0
    vis = [rig.joints.index(j) for j in rig.visible]
    copy_err = np.linalg.norm(copy.positions_mm[:, vis] - ctx.targets_mm, axis=2)
    fc = figures(copy.positions_mm, ctx.truth_mm, rig.joints, rig.hidden, rig.visible, 5.0, copy_err)
    fi = figures(rec.positions, ctx.truth_mm, rig.joints, rig.hidden, rig.visible, 5.0, rec.visible_error_mm)
    return {"copy": fc, "ik": fi, "ratio": fi.occluded_mpjpe_mm / fc.occluded_mpjpe_mm, "seconds": secs,
            "flagged": int(rec.flagged.sum())}


def parse_weights(text: str | None) -> PostureWeights | None:
    """``"spine=20,right_elbow=1,root_rotation=50"`` → :class:`PostureWeights` (``spine`` sets all three)."""
    if not text:
        return None
    kw: dict[str, float] = {}
    for item in text.split(","):
        k, v = item.split("=")
        if k == "spine":
            for s in ("lower_spine", "middle_spine", "upper_spine"):
                kw["angle_" + s] = float(v)
        elif k in ("root_rotation", "position", "visible", "angle_default"):
            kw[k] = float(v)
        else:
            kw["angle_" + k] = float(v)
    return PostureWeights.for_rig(load_rig()).scaled(**kw)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pair", choices=sorted(PAIRS), default="sword")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--weights", help="posture weight overrides, e.g. spine=20,right_elbow=1")
    ap.add_argument("--only", help="comma list of oracle,dtw,ours (default all)")
    ap.add_argument("--no-align", action="store_true", help="IK from the copy pose (no re-orientation)")
    args = ap.parse_args()
    rig, suit, second = load_pair(args.pair, args.data)
    ctx = prepare_pair(suit, second, rig)
    weights = parse_weights(args.weights)
    su, se = ctx.suit.positions, ctx.truth_mm
    ref_i = rig.joints.index(rig.reference)
    vis = [rig.joints.index(j) for j in rig.visible]
    # (a) oracle: all joints, head-relative
    cost = pairwise_cost(se - se[:, ref_i:ref_i + 1], su - su[:, ref_i:ref_i + 1])
    s_oracle = path_to_times(dtw_path(cost), len(se)) + ctx.suit.first_frame
    # (a'') per-frame nearest suit frame under the same cost (no monotonicity, no smoothing)
    s_frame = np.argmin(cost, axis=1).astype(float) + ctx.suit.first_frame
    # (a') oracle on pelvis-local poses (facing-invariant: which moment of the motion, wherever it faces)
    cost_l = pairwise_cost(pelvis_local(se, rig.joints), pelvis_local(su, rig.joints))
    s_local = path_to_times(dtw_path(cost_l), len(se)) + ctx.suit.first_frame
    # (b) DTW on the visible joints, each take centred on its mean visible position
    sv, kv = su[:, vis], ctx.targets_mm
    cost_v = pairwise_cost(kv - np.nanmean(kv, axis=(0, 1)), sv - np.nanmean(sv, axis=(0, 1)))
    s_dtw = path_to_times(dtw_path(cost_v), len(se)) + ctx.suit.first_frame
    s_ours = ctx.copy_poses.suit_time
    cases = {"oracle": s_oracle, "oracle_f": s_frame, "oracle_l": s_local, "dtw": s_dtw, "ours": s_ours}
    only = args.only.split(",") if args.only else list(cases)
    print(f"pair {args.pair}: suit {suit.n_frames} frames, second {second.n_frames} frames at {second.fps:g} fps")
    print(f"{'match':8s} {'|s-s_or|':>8s} {'copy mm':>8s} {'IK mm':>7s} {'ratio':>6s} "
          f"{'knees':>6s} {'elbows':>6s} {'flag':>4s} {'IK s':>5s}")
    for name in only:
        s = cases[name]
        r = evaluate_times(ctx, s, weights, align=not args.no_align)
        pj = r["ik"].per_joint_mm
        knees = 0.5 * (pj["right_knee"] + pj["left_knee"])
        elbows = 0.5 * (pj["right_elbow"] + pj["left_elbow"])
        print(f"{name:8s} {np.mean(np.abs(s - s_oracle)):8.1f} {r['copy'].occluded_mpjpe_mm:8.1f} "
              f"{r['ik'].occluded_mpjpe_mm:7.1f} {r['ratio']:6.3f} {knees:6.1f} {elbows:6.1f} "
              f"{r['flagged']:4d} {r['seconds']:5.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
