"""Agreement of the shipped Plug-in-Gait map (markers -> joints, STEP 1) with Vicon's own model.

Both shared C3D files carry, next to the markers, the segment origins Vicon Nexus computed with
Plug-in-Gait. This prints, per rig joint, the distance between the joint the ``plug-in-gait``
map computes from the markers and the corresponding Vicon output (median, 95th percentile,
max, in mm), e.g. the hip joint centre vs L/RFEP, the knee vs L/RFEO, the ankle vs L/RTIO.

    python scripts/pig_agreement.py [--data ../shared/data]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from wasou_ik.io import load_take
from wasou_ik.io.c3d import read_c3d

REFERENCES = [
    ("left_pelvis", "LFEP"), ("right_pelvis", "RFEP"), ("left_knee", "LFEO"), ("right_knee", "RFEO"),
    ("left_ankle", "LTIO"), ("right_ankle", "RTIO"), ("left_toe_base", "LFOO"), ("right_toe_base", "RFOO"),
    ("left_toe_end", "LTOO"), ("right_toe_end", "RTOO"), ("left_shoulder", "LCLO"), ("right_shoulder", "RCLO"),
    ("left_elbow", "LHUO"), ("right_elbow", "RHUO"), ("left_wrist", "LRAO"), ("right_wrist", "RRAO"),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[1].parent / "shared" / "data")
    args = ap.parse_args()
    for name in ("PiG_Motion-FlatFoot-Full.c3d", "FunctionalWalk.c3d"):
        path = args.data / "c3d_pig" / name
        take = load_take(path)
        ref = read_c3d(path)
        print(f"{name}: {take.n_frames} frames at {take.fps:g} Hz")
        print(f"  {'joint':<16}{'Vicon':<7}{'median':>8}{'p95':>8}{'max':>8}  mm")
        for joint, label in REFERENCES:
            if label not in ref.names:
                continue
            err = np.linalg.norm(take.joint(joint) - ref.positions[:, ref.names.index(label)], axis=1)
            err = err[np.isfinite(err)]
            if err.size == 0:
                continue
            print(f"  {joint:<16}{label:<7}{np.median(err):8.2f}{np.percentile(err, 95):8.2f}{err.max():8.2f}")


if __name__ == "__main__":
    main()
