"""The two branches of a nearly straight hinge: same joints, and the fitted motion keeps the
continuous one (a known answer: a motion whose stretch was put on the other branch by hand)."""

import numpy as np
import pytest

from actor_synthetic import smooth_motion
from wasou_ik import steps
from wasou_ik.actor import load_actor
from wasou_ik.actor.hinges import continuous_branches, hinge_flips, other_branch, pure_hinges
from wasou_ik.actor.initial_pose import _euler_ids, hinge_axis
from wasou_ik.actor.suit_fit import fit_suit
from wasou_ik.rig import load_rig


@pytest.fixture(scope="module")
def actor():
    return load_actor()


def flip_of(actor, hinge):
    return next(f for f in hinge_flips(actor) if f.hinge == hinge)


def knee_through_straight(actor, frames=80, seed=4):
    """Smooth motion whose right knee bends 30° → 0° (frame 40) → 30° about its hinge axis."""
    qs = smooth_motion(actor, frames, seed=seed)
    ids = _euler_ids(actor, "right_knee")
    ax = hinge_axis(actor, "right_knee")
    for n in range(frames):
        qs[n, ids] = 0.0
        qs[n, ids[ax]] = np.radians(30.0) * abs(n - 40) / 40
    return qs


def test_every_knee_and_elbow_has_a_second_branch(actor):
    assert sorted(f.hinge for f in hinge_flips(actor)) == ["left_elbow", "left_knee", "right_elbow", "right_knee"]


def test_the_other_branch_puts_every_joint_in_the_same_place_and_exists_only_near_straight(actor):
    qs = knee_through_straight(actor)
    flip = flip_of(actor, "right_knee")
    for n in (36, 40, 44):  # knee at 3°, 0°, 3°
        alt = other_branch(actor, flip, qs[n])
        assert alt is not None
        np.testing.assert_allclose(actor.positions_mm(alt[0]), actor.positions_mm(qs[n]), atol=1e-9)
        # the thigh is turned half about its own bone: its rotation differs by π
        p = _euler_ids(actor, "right_pelvis")
        assert not np.allclose(alt[0][p], qs[n][p])
    assert other_branch(actor, flip, qs[0]) is None  # 30°: −30° is beyond the knee's −10° limit


def test_a_stretch_on_the_other_branch_is_put_back_exactly(actor):
    truth = knee_through_straight(actor)
    flip = flip_of(actor, "right_knee")
    q = truth.copy()
    for n in range(35, 46):  # a restart came out on the other branch and the warm start carried it
        q[n] = other_branch(actor, flip, truth[n])[0]
    got = continuous_branches(actor, q)
    assert set(got.flipped) == {"right_knee"}
    np.testing.assert_array_equal(got.flipped["right_knee"], np.arange(35, 46))
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    np.testing.assert_allclose(wrap(got.q[:, 7:] - truth[:, 7:]), 0.0, atol=1e-9)
    # the continuous input is left as it is, to the bit
    same = continuous_branches(actor, truth)
    assert same.n_flipped == 0
    np.testing.assert_array_equal(same.q, truth)


def test_a_frame_without_fit_cuts_the_path_and_ties_go_to_the_rest_side(actor):
    truth = knee_through_straight(actor)[30:51]  # every frame within ±10°: both branches everywhere
    flip = flip_of(actor, "right_knee")
    q = np.array([other_branch(actor, flip, r)[0] for r in truth])
    q[10] = np.nan
    got = continuous_branches(actor, q)
    # no continuity reason either way: each path takes the branch nearer the rest pose (the truth)
    np.testing.assert_array_equal(got.flipped["right_knee"], np.r_[0:10, 11:21])
    assert np.isnan(got.q[10]).all()


def hip_steps_deg(actor, fit, joint="right_pelvis"):
    """Geodesic rotation of ``joint`` between consecutive frames of a fit (degrees)."""
    from wasou_ik.actor.euler import euler_xyz_matrices

    r = euler_xyz_matrices(fit.q[:, _euler_ids(actor, joint)])
    return np.degrees(np.arccos(np.clip((np.einsum("nij,nij->n", r[1:], r[:-1]) - 1) / 2, -1, 1)))


@pytest.mark.parametrize("fps", [60.0, 120.0])
def test_the_slow_walk_fit_turns_its_thighs_continuously_at_either_rate(shared_data, fps):
    """``bench_invariance``'s slow walk with both takes at 120 fps (+10 % before): the frame-by-frame
    fit came out of a restart with the right thigh turned half about its bone on 26 frames; the
    pure hinge alone turned it by 90° from one frame to the next where the knee is within 0.04° of
    straight (the flexion plane of a 0.3 mm offset). Now no hip turns by more than 10° a frame, and
    the fit at 60 and at 120 fps gives the same angles at the same moments."""
    rig = load_rig()
    suit = steps.load_side(shared_data / "cmu_slowwalk" / "007_04.bvh", rig)
    fits = {}
    for rate in (60.0, fps):
        take = suit if rate == suit.fps else suit.resample(rate)
        actor = steps.measure_actor(suit, rig)
        fits[rate] = fit_suit(actor, take)
        for hip in ("right_pelvis", "left_pelvis"):
            assert hip_steps_deg(actor, fits[rate], hip).max() < 10.0
        np.testing.assert_allclose(fits[rate].positions_mm(actor), take.select(list(rig.joints)).positions, atol=1.0)
    step = int(round(fps / 60.0))
    n = min(len(fits[60.0].q), (len(fits[fps].q) + step - 1) // step)
    from wasou_ik.actor.euler import euler_xyz_matrices
    for j in ("right_pelvis", "right_knee", "left_pelvis", "left_knee"):
        ids = _euler_ids(actor, j)
        r1 = euler_xyz_matrices(fits[60.0].q[:n, ids])
        r2 = euler_xyz_matrices(fits[fps].q[::step][:n, ids])
        ang = np.degrees(np.arccos(np.clip((np.einsum("nij,nij->n", r1, r2) - 1) / 2, -1, 1)))
        assert np.percentile(ang, 99) < 1.0, (j, np.percentile(ang, 99))


def pure_hinge_motion(actor, frames=60, seed=7):
    """Smooth motion whose knees and elbows bend 20°-70° about their flexion axis only."""
    qs = smooth_motion(actor, frames, seed=seed)
    for h in ("right_knee", "left_knee", "right_elbow", "left_elbow"):
        ids = _euler_ids(actor, h)
        ax = hinge_axis(actor, h)
        sign = 1.0 if actor.upper[ids[ax]] > -actor.lower[ids[ax]] else -1.0  # the left elbow bends negative
        qs[:, ids] = 0.0
        qs[:, ids[ax]] = sign * np.radians(45.0 + 25.0 * np.sin(0.1 * np.arange(frames) + len(h)))
    return qs


def twisted(actor, qs, flip, phi1, phi2):
    """``qs`` with the thigh / upper arm turned by ``phi1`` about its bone into the hinge's roll and
    the hinge turned by ``phi2`` about the shin / forearm into the child (every joint in place)."""
    from wasou_ik.actor.euler import euler_xyz_angles_near, euler_xyz_matrices
    from wasou_ik.actor.hinges import _axis_rot
    from wasou_ik.actor.initial_pose import rest_offsets

    rest = rest_offsets(actor)
    child = actor.rig.children(flip.hinge)[0]
    a = rest[flip.hinge] / np.linalg.norm(rest[flip.hinge])
    a2 = rest[child] / np.linalg.norm(rest[child])
    out = qs.copy()
    r1, r2 = _axis_rot(a, np.full(len(qs), phi1)), _axis_rot(a2, np.full(len(qs), phi2))
    mats = [euler_xyz_matrices(qs[:, list(flip.ids_p)]) @ r1,
            np.transpose(r1, (0, 2, 1)) @ euler_xyz_matrices(qs[:, list(flip.ids_h)]) @ r2]
    groups = [flip.ids_p, flip.ids_h]
    if flip.ids_c is not None:
        mats.append(np.transpose(r2, (0, 2, 1)) @ euler_xyz_matrices(qs[:, list(flip.ids_c)]))
        groups.append(flip.ids_c)
    for ids, m in zip(groups, mats):
        ang, ok = euler_xyz_angles_near(m, qs[:, list(ids)], actor.lower[list(ids)], actor.upper[list(ids)])
        assert ok.all()
        out[:, list(ids)] = ang
    return out


def test_a_twisted_hinge_is_made_a_pure_flexion_again_exactly(actor):
    """Known answer: a pure-hinge motion with its thigh twist moved into the knee's roll (and the
    knee's roll into the ankle) by hand comes back to the pure hinge, every angle to 1e-9 rad."""
    truth = pure_hinge_motion(actor)
    q = truth.copy()
    for k, flip in enumerate(hinge_flips(actor)):
        q = twisted(actor, q, flip, np.radians(12.0 + 2 * k), np.radians(12.0 + 2 * k))
    moved_sides = max(np.abs(q[:, [i for i in _euler_ids(actor, h) if i != _euler_ids(actor, h)[hinge_axis(actor, h)]]]).max()
                      for h in ("right_knee", "left_knee", "right_elbow", "left_elbow"))
    assert moved_sides > np.radians(5)  # the hinges really were rolled
    np.testing.assert_allclose(np.array([actor.positions_mm(x) for x in q]),
                               np.array([actor.positions_mm(x) for x in truth]), atol=1e-9)
    got = pure_hinges(actor, q)
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    np.testing.assert_allclose(wrap(got[:, 7:] - truth[:, 7:]), 0.0, atol=1e-9)


def test_the_suit_fit_recovers_the_hinge_chains_angles(actor):
    """The fit's knees and elbows are pure flexions, so the hips', knees' and elbows' rotations of a
    pure-hinge motion are recovered, not just the joint positions (the shoulder's own twist
    against its clavicle's is another freedom, not a hinge's)."""
    from actor_synthetic import take_from_motion

    truth = pure_hinge_motion(actor)
    fit = fit_suit(actor, take_from_motion(actor, truth))
    from wasou_ik.actor.euler import euler_xyz_matrices

    for j in ("right_pelvis", "right_knee", "left_pelvis", "left_knee", "right_elbow", "left_elbow"):
        ids = _euler_ids(actor, j)
        r1, r2 = euler_xyz_matrices(fit.q[:, ids]), euler_xyz_matrices(truth[:, ids])
        err = np.arccos(np.clip((np.einsum("nij,nij->n", r1, r2) - 1) / 2, -1, 1)).max()
        assert err < 1e-4, (j, err)  # rotations compared: a hip at 90° has other equal angle triples
