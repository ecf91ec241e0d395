"""Benchmark: reading a BVH take with vectorised forward kinematics vs a per-frame loop.

``load_take`` parses the file and runs FK once per joint over all frames at once (batched
``(F, 3, 3)`` products). The baseline, measured in the same run on the same parsed motion, is
the textbook loop: frame by frame, joint by joint, rotations from the Euler strings with
``scipy.spatial.transform.Rotation``. Both must agree to 1e-9 file units. Prints medians of
``--repeat`` runs and their ratio; the target is well under a second for the 1247-frame take.

    python scripts/bench_bvh_read.py [--file ../shared/data/cmu_131/131_02.bvh] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from wasou_ik.io import load_take
from wasou_ik.io.bvh import forward_kinematics, read_bvh

DEFAULT = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "cmu_131" / "131_02.bvh"


def baseline_fk(hier, values: np.ndarray) -> np.ndarray:
    """Per-frame, per-joint FK with scipy rotations (the obvious implementation)."""
    out = np.zeros((values.shape[0], len(hier.names), 3))
    for f in range(values.shape[0]):
        glob = {}
        for j in range(len(hier.names)):
            chans = hier.channels[j]
            vals = values[f, hier.channel_start[j]: hier.channel_start[j] + len(chans)]
            t = np.array(hier.offsets[j], dtype=float)
            axes, ang = "", []
            for c, v in zip(chans, vals):
                if c.lower().endswith("position"):
                    t["XYZ".index(c[0].upper())] += v
                else:
                    axes += c[0].upper()
                    ang.append(v)
            local = Rotation.from_euler(axes, ang, degrees=True) if axes else Rotation.identity()
            p = hier.parents[j]
            if p < 0:
                out[f, j], glob[j] = t, local
            else:
                out[f, j], glob[j] = out[f, p] + glob[p].apply(t), glob[p] * local
    return out


def _median_time(fn, repeat: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", type=Path, default=DEFAULT)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    motion = read_bvh(args.file)
    n_f, n_j = motion.values.shape[0], len(motion.hierarchy.names)
    t_load, take = _median_time(lambda: load_take(args.file), args.repeat)
    t_parse, _ = _median_time(lambda: read_bvh(args.file), args.repeat)
    t_fk, fast = _median_time(lambda: forward_kinematics(motion.hierarchy, motion.values), args.repeat)
    t_base, slow = _median_time(lambda: baseline_fk(motion.hierarchy, motion.values), max(1, args.repeat // 2))
    err = float(np.max(np.abs(fast - slow)))
    print(f"file {args.file.name}: {n_f} frames x {n_j} joints (End Sites included)")
    print(f"load_take (parse + FK + map + checks)  median {t_load * 1e3:8.1f} ms")
    print(f"  parse only                           median {t_parse * 1e3:8.1f} ms")
    print(f"FK vectorised over frames              median {t_fk * 1e3:8.1f} ms")
    print(f"FK per-frame loop (scipy), baseline    median {t_base * 1e3:8.1f} ms")
    print(f"speed-up FK: {t_base / t_fk:.0f}x; max |difference| {err:.2e} file units; "
          f"load_take {'under' if t_load < 1.0 else 'OVER'} 1 s")


if __name__ == "__main__":
    main()
