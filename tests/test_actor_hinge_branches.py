"""The two branches of a nearly straight hinge: same joints, and the fitted motion keeps the
continuous one (a known answer: a motion whose stretch was put on the other branch by hand)."""

import numpy as np
import pytest

from actor_synthetic import smooth_motion
from wasou_ik import steps
from wasou_ik.actor import load_actor
from wasou_ik.actor.hinge_branches import continuous_branches, hinge_flips, other_branch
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


def test_the_slow_walk_suit_at_120_fps_keeps_its_thigh_untwisted(shared_data):
    """``bench_invariance``'s slow walk with both takes at 120 fps (+10 % before): the frame-by-frame
    fit came out of a restart with the right thigh turned half about its bone on 26 frames."""
    rig = load_rig()
    suit = steps.load_side(shared_data / "cmu_slowwalk" / "007_04.bvh", rig).resample(120.0)
    actor = steps.measure_actor(suit, rig)
    fit = fit_suit(actor, suit)
    ids = _euler_ids(actor, "right_pelvis")
    twist = np.degrees(np.abs((fit.q[:, ids[2]] + np.pi) % (2 * np.pi) - np.pi))
    assert int((twist > 90).sum()) == 0
    np.testing.assert_allclose(fit.positions_mm(actor), suit.select(list(rig.joints)).positions, atol=1.0)
