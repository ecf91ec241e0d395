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


def test_foot_weights_favour_the_foot_nearer_its_floor():
    """Heights above each foot's 1 % floor 0/0/50/50 (left) and 0/0/100/100 mm (right), median 25 mm:
    frame 2 weighs 1/(1 + 2) against 1/(1 + 4), i.e. 5/8 : 3/8; a kimono take 300 mm higher gives the
    same weights (each take has its own floor); a missing ankle gives the midpoint."""
    from wasou_ik.ik.orientation import foot_weights

    feet = np.zeros((4, 2, 3))
    feet[:, 0, 2] = [0.0, 0.0, 50.0, 50.0]
    feet[:, 1, 2] = [0.0, 0.0, 100.0, 100.0]
    kim = feet + np.array([10.0, -20.0, 300.0])
    w = foot_weights(feet, kim)
    np.testing.assert_allclose(w[:2], 0.5)
    np.testing.assert_allclose(w[2], [0.625, 0.375])
    kim[3, 1] = np.nan
    w = foot_weights(feet, kim)
    np.testing.assert_allclose(w[3], [0.5, 0.5])


def _leaning_suit(trunk_per_axis: float, n: int = 150, fps: float = 30.0):
    """A suit take on paper25 columns (others NaN) whose body axis (head → feet) leans by ``φ`` about
    y and whose trunk axis (hip → head) by ``trunk_per_axis · φ``; ``φ`` a 1 Hz swing with jitter."""
    from wasou_ik.rig import load_rig

    rig = load_rig("paper25")
    j = list(rig.joints)
    t = np.arange(n) / fps
    phi = 0.2 * np.sin(2 * np.pi * t) + np.random.default_rng(0).normal(0.0, 0.02, n)
    x = np.full((n, len(j), 3), np.nan)
    head = np.array([0.0, 0.0, 1700.0])

    def at(angle, v):
        return head + Rotation.from_rotvec(np.outer(angle, [0.0, 1.0, 0.0])).apply(v)

    x[:, j.index("head")] = head
    x[:, j.index("left_ankle")] = at(phi, [0.0, 120.0, -1700.0])
    x[:, j.index("right_ankle")] = at(phi, [0.0, -120.0, -1700.0])
    x[:, j.index("left_wrist")] = at(phi, [0.0, 300.0, -700.0])
    x[:, j.index("right_wrist")] = at(phi, [0.0, -300.0, -700.0])
    x[:, j.index("hip")] = at(trunk_per_axis * phi, [0.0, 0.0, -700.0])
    return x, rig


@pytest.mark.parametrize("per_axis, want", [(0.5, 0.5), (0.8, 0.8), (1.5, 1.0), (-0.3, 0.0)])
def test_trunk_share_is_the_suit_takes_trunk_lean_per_axis_lean(per_axis, want):
    from wasou_ik.ik.orientation import trunk_share

    x, rig = _leaning_suit(per_axis)
    got = trunk_share(x, 30.0, tuple(rig.joints), tuple(rig.visible), rig.reference, rig.feet, rig.root)
    assert got == pytest.approx(want, abs=1e-9)


def test_split_turns_the_legs_fully_and_the_trunk_by_its_share(toy):
    """Share 0.5: the legs (hip socket → toes) come out as in the rigid re-orientation, every other
    joint turns about the head by ``R_t`` with ``R_t⁻¹ R`` half the lean (the angle between the
    head → feet axes), and the configuration reproduces the positions."""
    from wasou_ik.ik.orientation import TrunkSplit, trunk_legs

    actor, fk, rig, ref = toy
    rot = Rotation.from_rotvec(np.radians(25.0) * np.array([0.8, 0.3, 0.2]) / np.linalg.norm([0.8, 0.3, 0.2]))
    tg = _rotated_targets(rig, ref, rot)
    tg[:, list(rig.visible).index("left_ankle")] += [60.0, -40.0, 30.0]  # a lean the rotation does not explain
    kw = dict(fps=30.0, reference_joint=rig.reference, feet=rig.feet, window_s=1 / 30.0, floor_weights=False)
    rigid = align_to_visible(ref, tg, rig.joints, rig.visible, **kw)
    split = TrunkSplit(share=0.5, legs=trunk_legs(rig), fk=fk, layout=q_layout(actor.model))
    out = align_to_visible(ref, tg, rig.joints, rig.visible, split=split, **kw)
    np.testing.assert_allclose(batch_positions_mm(fk, out.q), out.positions_mm, atol=1e-6)
    j = list(rig.joints)
    h = ref.positions_mm[:, j.index(rig.reference)]
    np.testing.assert_allclose(out.positions_mm[:, j.index(rig.reference)], h, atol=1e-6)
    for sock, chain in (("right_pelvis", ["right_knee", "right_ankle", "right_toe_end"]),
                        ("left_pelvis", ["left_knee", "left_ankle", "left_toe_end"])):
        for c in chain:
            np.testing.assert_allclose(out.positions_mm[:, j.index(c)] - out.positions_mm[:, j.index(sock)],
                                       rigid.positions_mm[:, j.index(c)] - rigid.positions_mm[:, j.index(sock)],
                                       atol=1e-5)
    r_ref = Rotation.from_quat(ref.q[:, 3:7])
    r_t = Rotation.from_quat(out.q[:, 3:7]) * r_ref.inv()
    r_full = Rotation.from_quat(rigid.q[:, 3:7]) * r_ref.inv()
    vis = list(rig.visible)

    def axis(p, head, a, b):
        return 0.5 * (p[:, a] + p[:, b]) - head

    u = axis(ref.positions_mm, h, j.index("left_ankle"), j.index("right_ankle"))
    v = axis(tg, tg[:, vis.index(rig.reference)], vis.index("left_ankle"), vis.index("right_ankle"))
    lean = np.arccos(np.sum(u * v, 1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1))
    assert lean.min() > np.radians(1.0)
    np.testing.assert_allclose((r_t.inv() * r_full).magnitude(), 0.5 * lean, atol=1e-9)
    trunk = [k for k, name in enumerate(j) if not any(name.startswith(s) for s in ("right_", "left_"))
             or "clavicle" in name or "shoulder" in name or "elbow" in name or "wrist" in name]
    want = h[:, None] + r_t[np.repeat(np.arange(len(h)), len(trunk))].apply(
        (ref.positions_mm[:, trunk] - h[:, None]).reshape(-1, 3)).reshape(len(h), len(trunk), 3)
    np.testing.assert_allclose(out.positions_mm[:, trunk], want, atol=1e-5)


def test_trunk_legs_are_the_hip_sockets_on_paper25(toy):
    from wasou_ik.ik.orientation import trunk_legs

    assert trunk_legs(toy[2]) == ("right_pelvis", "left_pelvis")


def _brute_share(x, fps, rig, exclude_s=0.5):
    """A second implementation of trunk_share: every frame's nearest neighbour more than
    ``exclude_s`` away, by brute force over all frames."""
    from wasou_ik.ik.orientation import _min_rotvec

    j = list(rig.joints)
    h, hip = x[:, j.index(rig.reference)], x[:, j.index(rig.root)]
    fm = 0.5 * (x[:, j.index(rig.feet[0])] + x[:, j.index(rig.feet[1])])
    vis = [j.index(v) for v in rig.visible if v != rig.reference]
    feat = (x[:, vis] - h[:, None]).reshape(len(x), -1)
    gap = max(1, int(round(exclude_s * fps)))
    d = np.linalg.norm(feat[:, None] - feat[None], axis=2)
    far = np.abs(np.arange(len(x))[:, None] - np.arange(len(x))[None]) > gap
    nn = np.where(far, d, np.inf).argmin(axis=1)
    a = _min_rotvec(fm - h, fm[nn] - h[nn])
    b = _min_rotvec(h - hip, h[nn] - hip[nn])
    return float(np.clip(np.sum(a * b) / np.sum(a * a), 0.0, 1.0))


@pytest.mark.parametrize("fps", [30.0, 120.0, 240.0])
def test_trunk_share_pairs_each_frame_with_its_nearest_far_neighbour_at_any_rate(fps):
    """A slow random motion (neighbours in time are neighbours in pose), a trunk lean that is not a
    fixed share of the body lean (so the pairing decides f): trunk_share equals the brute-force
    nearest neighbour more than 0.5 s away at every rate (a fixed 64 nearest candidates found none
    for most frames once 0.5 s spans more than 31 frames)."""
    from wasou_ik.ik.orientation import trunk_share

    x, rig = _leaning_suit(0.6, n=int(6 * fps), fps=fps)
    rng = np.random.default_rng(int(fps))
    j = list(rig.joints)
    slow = np.cumsum(rng.normal(0.0, 1.0, (len(x), 3)), axis=0) * (30.0 / fps) ** 0.5 * 10.0
    for name in ("left_wrist", "right_wrist"):
        x[:, j.index(name)] += slow
    x[:, j.index("hip")] += np.cumsum(rng.normal(0.0, 1.0, (len(x), 3)), axis=0) * (30.0 / fps) ** 0.5 * 0.5
    got = trunk_share(x, fps, tuple(rig.joints), tuple(rig.visible), rig.reference, rig.feet, rig.root)
    assert 0.0 < got < 1.0
    assert got == pytest.approx(_brute_share(x, fps, rig), abs=1e-12)


def test_trunk_share_of_a_real_suit_take_does_not_depend_on_its_rate(shared_data):
    """cmu_dance 005_19 (the shared pair whose share is neither 0 nor 1): at its own 60 fps and
    resampled to 120 and 240 fps f is 0.71 / 0.71 / 0.70 (a fixed 64 nearest candidates gave 0.28
    at 120 fps, and the dance's IK 73.3 mm against 66.8)."""
    from wasou_ik import steps
    from wasou_ik.ik.orientation import trunk_share
    from wasou_ik.rig import load_rig

    rig = load_rig()
    suit = steps.load_side(shared_data / "cmu_dance" / "005_19.bvh", rig)
    got = []
    for fps in (60.0, 120.0, 240.0):
        s = (suit if fps == 60.0 else suit.resample(fps)).select(list(rig.joints))
        got.append(trunk_share(s.positions, s.fps, tuple(rig.joints), tuple(rig.visible), rig.reference, rig.feet,
                               rig.root))
    assert got[0] == pytest.approx(0.713, abs=0.005)
    assert max(got) - min(got) < 0.02, got
