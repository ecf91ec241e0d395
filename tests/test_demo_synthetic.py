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


def test_kimono_is_the_suit_act_at_the_warped_time_plus_the_offset(pair):
    """With the style difference removed (head and ankles are barely styled at the root), the kimono
    root is exactly the suit root path at the warped time, shifted by the known offset."""
    from wasou_ik.synthetic import root_path

    rate = pair.suit.fps
    hip_k = pair.kimono_truth.joint("hip")
    want, _ = root_path(pair.true_suit_frame / rate, 2.0)
    np.testing.assert_allclose(hip_k, want + pair.offset_mm, atol=1e-9)
    assert np.allclose(pair.offset_mm, [420.0, -180.0, 0.0])
    hip_s = pair.suit.joint("hip")
    want_s, _ = root_path(np.arange(pair.suit.n_frames) / rate, 2.0)
    np.testing.assert_allclose(hip_s, want_s, atol=1e-9)
