"""Every file the project writes reads back through ``load_take`` and ``inspect`` with no options.

Known answer: the reconstruction itself (``reconstruction.npz`` as written by ``evaluate --out``,
reloaded by its own reader): the CSV, C3D and BVH written beside it must give the same joints,
frame numbers and positions (exactly for NPZ and CSV; float32 for C3D; the BVH re-runs the
actor's forward kinematics from the joint angles).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from wasou_ik.cli import main
from wasou_ik.ik.export import read_npz
from wasou_ik.io import load_take


@pytest.fixture(scope="module")
def evaluated(shared_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("ev") / "out"
    code = main(["evaluate", str(shared_data / "cmu_131/131_01.bvh"), str(shared_data / "cmu_131/131_02.bvh"),
                 "--suit-frames", "0:400", "--second-frames", "150:270", "--out", str(out)])
    assert code == 0
    return out, read_npz(out / "reconstruction.npz")


@pytest.mark.parametrize("suffix,tol", [("npz", 0.0), ("csv", 0.0), ("c3d", 2e-3), ("bvh", 0.01)])
def test_reconstruction_reads_back_with_no_options(evaluated, capsys, suffix, tol):
    out, rec = evaluated
    assert rec.frames[0] == 150 and rec.n_frames == 120
    path = out / f"reconstruction.{suffix}"
    take = load_take(path)
    assert take.joints == rec.joints
    assert take.first_frame == 150 and take.n_frames == rec.n_frames and take.fps == pytest.approx(rec.fps)
    assert take.meta.unit == ("m" if suffix == "bvh" else "mm")
    np.testing.assert_allclose(take.positions, rec.positions, atol=tol, rtol=0)
    assert main(["inspect", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["frames"] == 120 and info["first_frame"] == 150 and info["joints"] == list(rec.joints)
    assert info["joints_missing"] == []
