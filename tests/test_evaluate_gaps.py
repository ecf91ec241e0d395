"""``wasou-ik evaluate`` takes the same gap settings as ``run``'s ``[gaps]`` (same names, same defaults)."""

from __future__ import annotations

import json

import numpy as np

from wasou_ik.cli import main
from wasou_ik.io import load_take, save_take
from wasou_ik.rig import load_rig


def test_evaluate_fills_gaps_like_run(shared_data, capsys, tmp_path):
    """A 30-frame right-wrist gap in a copy of cmu_slowwalk 007_05 (frames 1-200, NPZ): by default
    ``evaluate`` fills it like ``run`` (30 samples, status ``filled``, soft targets);
    with both limits 0 it is left missing (30 ``partial`` frames)."""
    rig = load_rig()
    suit = shared_data / "cmu_slowwalk" / "007_04.bvh"
    second = load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=rig).crop(1, 201)
    pos = np.array(second.positions)
    pos[100:130, second.index("right_wrist")] = np.nan
    path = save_take(second.__class__(joints=second.joints, positions=pos, fps=second.fps, source="gapped",
                                      first_frame=second.first_frame), tmp_path / "gapped.npz")
    args = ["evaluate", str(suit), str(path), "--json"]
    assert main(args) == 0
    filled = json.loads(capsys.readouterr().out)
    g = filled["gaps"]
    assert g["gaps"] == 1 and g["spline_samples"] + g["pattern_samples"] + g["window_samples"] == 30 and g["missing_samples"] == 0
    assert filled["status_counts"]["filled"] == 30 and not filled["status_counts"].get("partial")
    assert main(args + ["--spline-max-frames", "0", "--pattern-max-frames", "0"]) == 0
    bare = json.loads(capsys.readouterr().out)
    assert bare["gaps"] == {} and bare["status_counts"]["partial"] == 30
    assert main(args + ["--spline-max-frames", "-1"]) == 2
    assert "spline-max-frames" in capsys.readouterr().err
