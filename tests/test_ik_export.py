"""Reconstruction outputs reload: NPZ, CSV, C3D (ezc3d) and BVH (through the project's reader)."""

import numpy as np
import pytest

from ik_toy import make_actor, smooth_motion
from wasou_ik.errors import InputError
from wasou_ik.ik.export import read_csv, read_npz, write_bvh, write_c3d, write_csv, write_npz
from wasou_ik.io.c3d import read_c3d
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.result import NO_TARGETS, OK, PARTIAL, Reconstruction


@pytest.fixture(scope="module")
def rec_actor():
    actor, fk = make_actor()
    q = smooth_motion(actor.model, 8, np.random.default_rng(4), fps=60.0)
    pos = batch_positions_mm(fk, q)
    status = np.array([OK, OK, PARTIAL, NO_TARGETS, OK, OK, OK, OK])
    q[3] = np.nan
    pos[3] = np.nan
    err = np.abs(np.random.default_rng(0).normal(0, 1, (8, 5)))
    err[3] = np.nan
    err[2, 1] = np.nan
    rec = Reconstruction(joints=actor.rig.joints, positions=pos, frames=np.arange(40, 48), fps=60.0, q=q,
                         status=status, visible_joints=actor.rig.visible, visible_error_mm=err, d_mm=5.0)
    return rec, actor


def test_npz_round_trip(tmp_path, rec_actor):
    rec, _ = rec_actor
    path = write_npz(rec, tmp_path / "r.npz")
    back = read_npz(path)
    assert back.joints == rec.joints and back.fps == 60.0 and back.d_mm == 5.0
    np.testing.assert_array_equal(back.positions, rec.positions)
    np.testing.assert_array_equal(back.frames, rec.frames)
    np.testing.assert_array_equal(back.status, rec.status)
    np.testing.assert_array_equal(back.visible_error_mm, rec.visible_error_mm)
    with np.load(path) as z:
        assert {"joints", "positions", "frames", "fps", "status", "visible_error_mm"} <= set(z.files)
        assert z["positions"].shape == (8, 25, 3)


def test_csv_round_trip(tmp_path, rec_actor):
    rec, _ = rec_actor
    joints, frames, pos, status = read_csv(write_csv(rec, tmp_path / "r.csv"))
    assert joints == rec.joints and frames.tolist() == list(range(40, 48))
    assert status[3] == "no_targets" and status[2] == "partial"
    np.testing.assert_array_equal(pos, rec.positions)  # repr() keeps every bit; NaN as empty cells


def test_c3d_round_trip(tmp_path, rec_actor):
    rec, _ = rec_actor
    pts = read_c3d(write_c3d(rec, tmp_path / "r.c3d"))  # the one C3D reader (io.c3d)
    assert pts.names == rec.joints and pts.fps == 60.0 and pts.unit == "mm" and pts.first_frame == int(rec.frames[0])
    assert np.isnan(pts.positions[3]).all()
    np.testing.assert_allclose(pts.positions, rec.positions, atol=1e-3)  # float32 storage


def test_bvh_reloads_through_the_project_reader(tmp_path, rec_actor):
    from wasou_ik.io import load_take

    rec, actor = rec_actor
    path = write_bvh(rec, actor, tmp_path / "r.bvh")
    take = load_take(path, rig=actor.rig)  # the unit is stated in the file
    assert take.n_frames == 8 and abs(take.fps - 60.0) < 1e-6
    got = take.select(list(rec.joints)).positions
    ok = [0, 1, 2, 4, 5, 6, 7]
    np.testing.assert_allclose(got[ok], rec.positions[ok], atol=0.1)
    np.testing.assert_allclose(got[3], rec.positions[2], atol=0.1)  # BVH holds the previous pose


def test_bad_npz_is_named(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, joints=np.array(["a"]))
    with pytest.raises(InputError, match="bad.npz: positions"):
        read_npz(bad)
