"""The built-in demo data: deterministic, rigid, with a known warp, offset and hidden joints."""

from __future__ import annotations


import numpy as np
import pytest

from wasou_ik.bones import bone_lengths
from wasou_ik.rig import load_rig
from wasou_ik.synthetic import KIMONO_PACE, make_pair, true_warp


@pytest.fixture(scope="module")
def pair():
    return make_pair(seed=0, seconds=2.0)


def test_same_seed_same_takes_bit_for_bit(pair):
    again = make_pair(seed=0, seconds=2.0)
    np.testing.assert_array_equal(pair.suit.positions, again.suit.positions)
    np.testing.assert_array_equal(pair.kimono.positions, again.kimono.positions)
    other = make_pair(seed=1, seconds=2.0)
    assert not np.array_equal(np.nan_to_num(pair.kimono.positions), np.nan_to_num(other.kimono.positions))


def test_rates_are_the_studio_rates(pair):
    assert pair.suit.fps == pytest.approx(120000 / 1001, abs=1e-12)
    assert pair.suit.n_frames == round(2.0 * 120000 / 1001)


def test_the_performance_is_one_rigid_skeleton_of_the_default_actor(pair):
    from wasou_ik.actor.model import load_actor

    rig = load_rig()
    actor = load_actor(None, rig)
    want = actor.bone_lengths_mm()
    for take in (pair.suit, pair.kimono_truth):
        stats = bone_lengths(take, rig)
        for child, st in stats.items():
            assert st.spread_mm < 1e-6, child
            assert st.median_mm == pytest.approx(want[child], abs=1e-6), child


def test_the_body_stands_on_the_floor_and_walks(pair):
    p = pair.suit.positions
    rig = load_rig()
    head = p[:, rig.index("head")]
    ankles = p[:, [rig.index("left_ankle"), rig.index("right_ankle")]]
    assert 1450 < head[:, 2].min() and head[:, 2].max() < 1800
    assert 0 < ankles[..., 2].min() < 150
    hip = p[:, rig.index("hip")]
    assert hip[-1, 0] - hip[0, 0] > 500  # it walks forward


def test_kimono_take_hides_the_occluded_joints_and_keeps_truth(pair):
    rig = load_rig()
    kim, truth = pair.kimono, pair.kimono_truth
    for j in rig.hidden:
        assert not kim.valid[:, kim.index(j)].any(), j
        assert truth.valid[:, truth.index(j)].all(), j
    vis = [kim.index(j) for j in rig.visible]
    noise = kim.positions[:, vis] - truth.positions[:, vis]
    assert np.std(noise) == pytest.approx(1.0, rel=0.1)  # noise_mm = 1


def test_the_warp_is_known_smooth_and_monotone(pair):
    s = pair.true_suit_frame
    assert s[0] == 0.0
    speed = np.diff(s)
    assert np.all(speed > 0)
    assert speed.min() == pytest.approx(KIMONO_PACE * (1 - 0.15), rel=0.02)
    assert speed.max() == pytest.approx(KIMONO_PACE * (1 + 0.15), rel=0.02)
    assert s[-1] <= pair.suit.n_frames - 1
    t = np.array([0.0, 0.3])
    assert true_warp(t, 1.0, 0.0)[1] == pytest.approx(KIMONO_PACE * 0.3)


def test_kimono_is_the_suit_act_at_the_warped_time_turned_and_shifted(pair):
    """Over the floor, the kimono root is exactly the suit root path at the warped time, turned by
    the known ψ about the vertical and shifted by the known offset; its height is the path's but
    for the style's change of leg bend, which keeps the lower foot where the first take had it."""
    from matching.alignment import turn
    from wasou_ik.synthetic import KIMONO_TURN_DEG, root_path

    rig = load_rig()
    rate = pair.suit.fps
    assert pair.turn_deg == KIMONO_TURN_DEG == 30.0
    hip_k = pair.kimono_truth.joint("hip")
    want, _ = root_path(pair.true_suit_frame / rate, 2.0)
    want = turn(want, 30.0) + pair.offset_mm
    np.testing.assert_allclose(hip_k[:, :2], want[:, :2], atol=1e-9)
    assert np.allclose(pair.offset_mm, [420.0, -180.0, 0.0])
    assert 0.0 < np.abs(hip_k[:, 2] - want[:, 2]).max() < 40.0
    hip_s = pair.suit.joint("hip")
    want_s, _ = root_path(np.arange(pair.suit.n_frames) / rate, 2.0)
    np.testing.assert_allclose(hip_s, want_s, atol=1e-9)
    feet = [rig.index(j) for j in ("left_ankle", "left_toe_base", "left_toe_end", "right_ankle", "right_toe_base",
                                   "right_toe_end")]
    plain = make_pair(seed=0, seconds=2.0, style=0.0)  # the same warp and place, the first take's style
    low = pair.kimono_truth.positions[:, feet, 2].min(axis=1)
    np.testing.assert_allclose(low, plain.kimono_truth.positions[:, feet, 2].min(axis=1), atol=1e-9)


def test_the_second_take_differs_in_style_body_wide(pair):
    """The style is a few body-wide factors: both sides alike (the same extra stride on both hips),
    visible joints moved as much as hidden ones, nothing with style 0."""
    from wasou_ik.synthetic import STYLE_RANGE, ActStyle, act_angles

    sty = pair.style
    assert isinstance(sty, ActStyle) and sty != ActStyle()
    for name, limit in STYLE_RANGE.items():
        assert 0.0 < abs(getattr(sty, name)) <= limit, name
    t = np.linspace(0.0, 2.0, 50)
    a, b = act_angles(t, 2.0), act_angles(t, 2.0, sty)
    np.testing.assert_allclose(b[("right_pelvis", "y")], -b[("left_pelvis", "y")], atol=1e-12)  # one stride, both legs
    assert not np.allclose(b[("right_pelvis", "y")], a[("right_pelvis", "y")])
    rig = load_rig()
    plain = make_pair(seed=0, seconds=2.0, style=0.0)
    moved = np.linalg.norm(pair.kimono_truth.positions - plain.kimono_truth.positions, axis=2).mean(axis=0)
    vis = [rig.index(j) for j in rig.visible if j != rig.reference]
    hid = [rig.index(j) for j in rig.hidden]
    assert moved[vis].mean() > 0.8 * moved[hid].mean() > 10.0  # the wrists and ankles show the style
    same = make_pair(seed=0, seconds=2.0, style=0.0, turn_deg=0.0)
    s_rows = np.round(same.true_suit_frame).astype(int)
    exact = np.isclose(same.true_suit_frame, s_rows, atol=1e-9)
    np.testing.assert_allclose(same.kimono_truth.positions[exact] - same.offset_mm, pair.suit.positions[s_rows[exact]],
                               atol=1e-9)
