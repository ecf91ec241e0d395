"""Reference poses: rotation interpolation and head alignment against independent answers."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from ik_toy import make_actor, smooth_motion
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.reference import interpolate_q, reference_poses


@pytest.fixture(scope="module")
def toy():
    actor, fk = make_actor()
    return actor, fk, q_layout(actor.model)


def test_layout_reads_xyz_triplets(toy):
    actor, _fk, layout = toy
    assert layout.nq == actor.nq == 7 + 3 * len(layout.triplets)
    knee = next(t for t in layout.triplets if t.joint == "right_knee")
    assert knee.axes == "xyz"
    assert [actor.q_index(f"right_knee_r{a}") for a in "xyz"] == list(knee.q_index)


def test_integer_times_copy_frames(toy):
    actor, _fk, layout = toy
    q = smooth_motion(actor.model, 10, np.random.default_rng(0))
    out = interpolate_q(q, 100, np.arange(100, 110, dtype=float), layout)
    np.testing.assert_allclose(out, q, atol=1e-12)


def test_midpoints_are_slerp_of_each_joint(toy):
    """Half-way rotations equal scipy's Slerp of the two frames' rotations (an independent slerp)."""
    actor, _fk, layout = toy
    rng = np.random.default_rng(1)
    q = smooth_motion(actor.model, 2, rng, amp=0.8, fps=2.0)  # far apart: slerp ≠ lerp
    out = interpolate_q(q, 0, np.array([0.3]), layout)[0]
    for t in layout.triplets:
        cols = list(t.q_index)
        r = Rotation.from_euler("XYZ", q[:, cols])
        want = Slerp([0, 1], r)([0.3]).as_matrix()[0]
        got = Rotation.from_euler("XYZ", out[cols]).as_matrix()
        np.testing.assert_allclose(got, want, atol=1e-9)
        # the branch nearest the linear blend: angles stay between / near the two frames
        assert np.all(np.abs(out[cols] - (0.7 * q[0, cols] + 0.3 * q[1, cols])) < 0.5)
    root = Slerp([0, 1], Rotation.from_quat(q[:, 3:7]))([0.3]).as_matrix()[0]
    np.testing.assert_allclose(Rotation.from_quat(out[3:7]).as_matrix(), root, atol=1e-9)
    np.testing.assert_allclose(out[0:3], 0.7 * q[0, 0:3] + 0.3 * q[1, 0:3])


def test_head_lands_on_kimono_head_or_offset(toy):
    actor, fk, layout = toy
    q = smooth_motion(actor.model, 5, np.random.default_rng(2))
    head = actor.rig.joints.index("head")
    target = batch_positions_mm(fk, q)[:, head] + np.array([300.0, -20.0, 5.0])
    target[2] = np.nan  # kimono head missing in one frame: the global offset aligns it
    offset = np.array([1.0, 2.0, 3.0])
    ref = reference_poses(fk, layout, q, 0, np.arange(5.0), target, head, offset_mm=offset)
    ok = [0, 1, 3, 4]
    np.testing.assert_allclose(ref.positions_mm[ok, head], target[ok], atol=1e-9)
    np.testing.assert_allclose(batch_positions_mm(fk, ref.q)[ok, head], target[ok], atol=1e-6)
    np.testing.assert_allclose(ref.positions_mm[2], batch_positions_mm(fk, q[2:3])[0] + offset, atol=1e-6)
    assert ref.aligned_by_offset.tolist() == [False, False, True, False, False]
