"""The matching's turn reaches the IK reference: a turned kimono take gets a turned reference pose."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ik_toy import make_actor, smooth_motion
from matching.alignment import Rigid
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.reference import reference_poses


@pytest.mark.parametrize("yaw", [30.0, 90.0, 180.0])
def test_reference_pose_is_turned_like_the_kimono(yaw):
    actor, fk = make_actor()
    layout = q_layout(actor.model)
    q = smooth_motion(actor.model, 12, np.random.default_rng(2))
    plain = reference_poses(fk, layout, q, 0, np.arange(12.0), np.full((12, 3), np.nan), 0)
    rigid = Rigid(yaw, np.array([700.0, -300.0, 5.0]))
    turned_truth = rigid.to_kimono(plain.positions_mm)  # the suit poses, turned and moved like the kimono
    ref_i = 3
    out = reference_poses(fk, layout, q, 0, np.arange(12.0), turned_truth[:, ref_i], ref_i,
                          offset_mm=rigid.offset_mm, yaw_deg=yaw)
    np.testing.assert_allclose(out.positions_mm, turned_truth, atol=1e-6)
    # head missing: the offset (after the turn) places the pose
    miss = reference_poses(fk, layout, q, 0, np.arange(12.0), np.full((12, 3), np.nan), ref_i,
                           offset_mm=rigid.offset_mm, yaw_deg=yaw)
    assert miss.aligned_by_offset.all()
    np.testing.assert_allclose(miss.positions_mm, turned_truth, atol=1e-6)
    # the root orientation is turned by the yaw
    r0 = Rotation.from_quat(plain.q[:, 3:7])
    r1 = Rotation.from_quat(out.q[:, 3:7])
    ang = (r1 * r0.inv()).as_rotvec()
    np.testing.assert_allclose(np.degrees(np.linalg.norm(ang, axis=1)), abs((yaw + 180) % 360 - 180), atol=1e-6)
