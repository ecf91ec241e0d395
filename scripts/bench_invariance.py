#!/usr/bin/env python
"""Benchmark: the same pair recorded at another rate or in another place gives the same figures.

A studio records at its own rate (the paper's: suit 119.88 fps, kimono video 59.94 fps) and puts the
actor wherever the room allows; neither may change what the IK reconstructs. For each of the five
shared pairs ``wasou-ik evaluate``'s path runs, in one process, on:

* **native**: the two takes as recorded (the baseline);
* **second at R** / **suit at R** / **both at R**: one or both takes resampled
  (:meth:`wasou_ik.take.Take.resample`) to the other usual rate (120 fps for a 60 fps take, 60 for
  a 120 fps one); upsampling interpolates (it adds no information), downsampling drops samples;
* **turned 90° / 180°**: the second take turned about the vertical and shifted (2 m, −1.5 m) in the
  floor plane: nothing may change (the matching recovers the turn, :mod:`matching.alignment`).

It prints the occluded MPJPE of each (mm) and its ratio to the native run, then the largest
departure from 1 per variant over the pairs. Resampling changes the frames themselves (the
hidden truth is resampled with them), so a rate variant is expected within a few per cent, not
to the bit; a rigid placement is expected to the bit.

Usage::

    python scripts/bench_invariance.py [--data ../shared/data] [--pairs walk sword dance dribble slowwalk]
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

from matching.alignment import turn  # noqa: E402
from wasou_ik import steps  # noqa: E402
from wasou_ik.evaluation.evaluate import evaluate_pair  # noqa: E402
from wasou_ik.rig import load_rig  # noqa: E402
from wasou_ik.take import Take  # noqa: E402

from shared_pairs import FILES as PAIRS  # noqa: E402  (scripts/shared_pairs.py: the five shared pairs)

#: The floor-plane shift (mm) of the turned variants.
SHIFT_MM = np.array([2000.0, -1500.0, 0.0])


def other_rate(fps: float) -> float:
    """The other usual mocap rate: 120 fps for a take below 90 fps, else 60."""
    return 120.0 if fps < 90.0 else 60.0


def placed(take: Take, yaw_deg: float) -> Take:
    """``take`` turned by ``yaw_deg`` about the vertical (z up) and shifted by :data:`SHIFT_MM`."""
    return dataclasses.replace(take, positions=turn(take.positions, yaw_deg) + SHIFT_MM)


def variants(suit: Take, second: Take) -> dict[str, tuple[Take, Take]]:
    """Every variant of one pair, by name (module docstring)."""
    rs, rk = other_rate(suit.fps), other_rate(second.fps)
    return {
        "native": (suit, second),
        f"second at {rk:.0f}": (suit, second.resample(rk)),
        f"suit at {rs:.0f}": (suit.resample(rs), second),
        "both at other": (suit.resample(rs), second.resample(rk)),
        "turned 90": (suit, placed(second, 90.0)),
        "turned 180": (suit, placed(second, 180.0)),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--pairs", nargs="+", choices=sorted(PAIRS), default=list(PAIRS))
    args = ap.parse_args()
    rig = load_rig()
    data = Path(args.data)
    ratios: dict[str, list[float]] = {}
    print(f"{'pair':<9} {'variant':<16} {'suit fps':>8} {'2nd fps':>7} {'frames':>6} {'occluded':>9} {'x native':>9} "
          f"{'sec':>5}")
    for name in args.pairs:
        s_path, k_path = PAIRS[name]
        suit, second = steps.load_side(data / s_path, rig), steps.load_side(data / k_path, rig)
        native = float("nan")
        for label, (s, k) in variants(suit, second).items():
            t0 = time.perf_counter()
            mm = evaluate_pair(s, k, rig)[0].ik.occluded_mpjpe_mm
            native = mm if label == "native" else native
            key = "second at other" if label.startswith("second at") else "suit at other" if label.startswith(
                "suit at") else label
            ratios.setdefault(key, []).append(mm / native)
            print(f"{name:<9} {label:<16} {s.fps:>8.2f} {k.fps:>7.2f} {k.n_frames:>6} {mm:>8.2f}mm {mm / native:>9.4f} "
                  f"{time.perf_counter() - t0:>5.0f}", flush=True)
    print()
    print(f"{'variant':<16} " + " ".join(f"{n:>9}" for n in args.pairs) + f" {'worst':>9}")
    for key, rs in ratios.items():
        if key == "native":
            continue
        worst = max(rs, key=lambda r: abs(r - 1.0))
        print(f"{key:<16} " + " ".join(f"{r:>9.4f}" for r in rs) + f" {worst:>9.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
