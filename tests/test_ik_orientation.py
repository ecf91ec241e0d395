"""Re-orientation of the reference onto the visible joints: known rigid rotations are recovered."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ik_toy import make_actor, smooth_motion
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.orientation import align_to_visible
from wasou_ik.ik.reference import reference_poses


@pytest.fixture(scope="module")
def toy():
    actor, fk = make_actor()
    rig = actor.rig
    q = smooth_motion(actor.model, 40, np.random.default_rng(5))
    head = rig.joints.index(rig.reference)
    own_head = batch_positions_mm(fk, q)[:, head]
    ref = reference_poses(fk, q_layout(actor.model), q, 0, np.arange(40.0), own_head, head)
    return actor, fk, rig, ref


def _rotated_targets(rig, ref, rot):
    vis = [rig.joints.index(j) for j in rig.visible]
    h = ref.positions_mm[:, rig.joints.index(rig.reference)][:, None, :]
    return h + rot.apply((ref.positions_mm[:, vis] - h).reshape(-1, 3)).reshape(len(ref.q), len(vis), 3)


def test_known_rigid_rotation_is_recovered_for_every_joint(toy):
    """Targets = the reference turned 40° about a tilted axis through the head: lean + facing are
    undone exactly (ρ = 1; one-frame window, since the yaw part of a fixed rotation changes as the
    body axis moves), for hidden joints too, and the configuration reproduces the positions."""
    _actor, fk, rig, ref = toy
    rot = Rotation.from_rotvec(np.radians(40.0) * np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93]))
    tg = _rotated_targets(rig, ref, rot)
    out = align_to_visible(ref, tg, rig.joints, rig.visible, fps=30.0, reference_joint=rig.reference,
                           feet=rig.feet, window_s=1 / 30.0)
    h = ref.positions_mm[:, rig.joints.index(rig.reference)][:, None, :]
    want = h + rot.apply((ref.positions_mm - h).reshape(-1, 3)).reshape(ref.positions_mm.shape)
    np.testing.assert_allclose(out.positions_mm, want, atol=1e-6)
    np.testing.assert_allclose(batch_positions_mm(fk, out.q), want, atol=1e-4)
    np.testing.assert_allclose(out.q[:, 7:], ref.q[:, 7:])  # joint angles untouched


def test_non_rigid_limb_differences_are_mostly_left_to_the_ik(toy):
    """Limbs displaced independently (no common rotation) explain little by one yaw: ρ³ shrinks it."""
    _actor, _fk, rig, ref = toy
    tg = _rotated_targets(rig, ref, Rotation.identity())
    rng = np.random.default_rng(3)
    limbs = [i for i, j in enumerate(rig.visible) if j != rig.reference and "ankle" not in j]
    tg[:, limbs, :2] += rng.normal(0.0, 200.0, size=(len(limbs), 2))
    gated = align_to_visible(ref, tg, rig.joints, rig.visible, fps=30.0, reference_joint=rig.reference, feet=rig.feet)
    raw = align_to_visible(ref, tg, rig.joints, rig.visible, fps=30.0, reference_joint=rig.reference,
                           feet=rig.feet, power=0.0)

    def angle(r):
        rel = Rotation.from_quat(r.q[:, 3:7]) * Rotation.from_quat(ref.q[:, 3:7]).inv()
        return np.degrees(rel.magnitude())

    assert np.median(angle(raw)) > 5.0
    assert np.median(angle(gated)) < 0.5 * np.median(angle(raw))


def test_frames_without_feet_or_head_keep_the_copy_pose(toy):
    _actor, _fk, rig, ref = toy
    tg = _rotated_targets(rig, ref, Rotation.from_euler("z", 30, degrees=True))
    tg[3, list(rig.visible).index("left_ankle")] = np.nan
    tg[7, list(rig.visible).index(rig.reference)] = np.nan
    out = align_to_visible(ref, tg, rig.joints, rig.visible, fps=30.0, reference_joint=rig.reference, feet=rig.feet)
    for i in (3, 7):
        np.testing.assert_array_equal(out.q[i], ref.q[i])
        np.testing.assert_array_equal(out.positions_mm[i], ref.positions_mm[i])
    assert not np.allclose(out.q[5], ref.q[5])
