#!/usr/bin/env python
"""Clips of the second take: does the reconstruction hold when the kimono take shows only part of the act?

A studio trims its takes its own way: the kimono take may start after the act began, or stop
before it ends, while the suit take shows all of it. For each of the five shared pairs (the first
take plays the suit take) and each clip of the second take (``--clips``, fractions of its frames:
the middle 30-70 %, the first and the second half, everything after the first 20 %), ``wasou-ik
evaluate``'s path runs twice:

* **whole take**: the second take in full, its occluded error taken on the clip's frames only;
* **clip**: the clip alone, as if it were the recorded kimono take.

It prints per pair and clip the two errors (occluded MPJPE, mm) and their ratio (1: the clip is
reconstructed as well as inside the whole take), the pose model alone and the copy baseline on the
clip, the share of the clip's frames whose time map the matching flags doubtful, and the yaw of
the rigid alignment found for the whole take and for the clip; then the median and the largest
ratio. Nothing is tuned here. Usage::

    python scripts/bench_clips.py [--pairs walk sword dance dribble slowwalk] [--data ../shared/data]
                                  [--clips 0.3:0.7 0:0.5 0.5:1 0.2:1]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wasou_ik import steps  # noqa: E402
from wasou_ik.evaluation.evaluate import evaluate_pair  # noqa: E402
from wasou_ik.evaluation.metrics import occluded_mpjpe  # noqa: E402
from wasou_ik.rig import load_rig  # noqa: E402
from wasou_ik.take import Take  # noqa: E402

from shared_pairs import FILES as PAIRS  # noqa: E402  (scripts/shared_pairs.py: the five shared pairs)


def clip_of(take: Take, lo: float, hi: float) -> Take:
    """Frames ``⌊lo · F⌋ ≤ i < ⌊hi · F⌋`` of ``take`` (``F`` its frame count), in its own frame numbers."""
    n = take.n_frames
    return take.crop(take.first_frame + int(lo * n), take.first_frame + int(hi * n))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", nargs="+", choices=sorted(PAIRS), default=list(PAIRS))
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--clips", nargs="+", default=["0.3:0.7", "0:0.5", "0.5:1", "0.2:1"],
                    help="clips as LO:HI fractions of the second take's frames")
    args = ap.parse_args()
    clips = []
    for c in args.clips:
        try:
            lo, hi = (float(x) for x in c.split(":"))
        except ValueError:
            lo = hi = float("nan")
        if not 0.0 <= lo < hi <= 1.0:
            ap.error(f"--clips: {c!r} is not LO:HI with 0 <= LO < HI <= 1")
        clips.append((lo, hi))
    rig = load_rig()
    t0 = time.perf_counter()
    print(f"{'pair':9s} {'clip':>9s} {'frames':>6s} {'whole take':>10s} {'clip':>6s} {'ratio':>6s} {'pose model':>10s} "
          f"{'copy':>6s} {'doubtful %':>10s} {'yaw whole / clip':>17s}")
    ratios = []
    for name in args.pairs:
        s_path, k_path = PAIRS[name]
        suit = steps.load_side(Path(args.data) / s_path, rig)
        second = steps.load_side(Path(args.data) / k_path, rig)
        with warnings.catch_warnings():  # the oracle's notes on short clips; evaluate reports them itself
            warnings.simplefilter("ignore")
            _, rec, ctx = evaluate_pair(suit, second, rig)
        for lo, hi in clips:
            part = clip_of(second, lo, hi)
            i0 = part.first_frame - second.first_frame
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ev, _, ctx_c = evaluate_pair(suit, part, rig)
            e_clip = ev.ik.occluded_mpjpe_mm
            rows = slice(i0, i0 + part.n_frames)  # the whole take's run on the clip's frames
            e_whole = occluded_mpjpe(np.asarray(rec.positions)[rows], ctx.truth_mm[rows], rig.joints, rig.hidden)
            ratios.append(e_clip / e_whole)
            doubt = float(ctx_c.correspondence.flagged(part.frames).mean())
            print(f"{name:9s} {f'{lo:g}-{hi:g}':>9s} {part.n_frames:6d} {e_whole:10.1f} {e_clip:6.1f} {e_clip / e_whole:6.3f} "
                  f"{ev.prior.occluded_mpjpe_mm if ev.prior else float('nan'):10.1f} "
                  f"{ev.baselines['copy'].occluded_mpjpe_mm:6.1f} {100 * doubt:10.0f} "
                  f"{ctx.correspondence.yaw_deg:8.1f} / {ctx_c.correspondence.yaw_deg:5.1f}", flush=True)
    print(f"\nclip against whole take (occluded MPJPE on the same frames): median ratio {np.median(ratios):.3f}, "
          f"largest {max(ratios):.3f}, {sum(r > 1.1 for r in ratios)} of {len(ratios)} above 1.1; "
          f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
