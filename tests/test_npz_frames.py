"""An NPZ written with frames 200..203 reads back as 200..203, through every reader."""

from __future__ import annotations

import numpy as np

from wasou_ik.io import load_motion
from wasou_ik.ik.export import read_npz, write_npz
from wasou_ik.ik.result import Reconstruction
from wasou_ik.io import load_take
from wasou_ik.rig import load_rig


def test_reconstruction_npz_keeps_its_frame_numbers(tmp_path):
    rig = load_rig()
    j, v = len(rig.joints), len(rig.visible)
    rng = np.random.default_rng(0)
    pos = rng.normal(0.0, 300.0, (4, j, 3)) + [0.0, 0.0, 1000.0]
    rec = Reconstruction(joints=rig.joints, positions=pos, frames=np.arange(200, 204), fps=60.0,
                         q=np.zeros((4, 7)), status=np.zeros(4, np.int64), visible_joints=rig.visible,
                         visible_error_mm=np.zeros((4, v)), d_mm=5.0)
    path = write_npz(rec, tmp_path / "reconstruction.npz")
    assert read_npz(path).frames.tolist() == [200, 201, 202, 203]
    assert load_motion(path).frames.tolist() == [200, 201, 202, 203]
    take = load_take(path)
    assert take.frames.tolist() == [200, 201, 202, 203] and take.first_frame == 200
    np.testing.assert_allclose(take.positions, pos)
