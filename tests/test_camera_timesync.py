"""Mocap ↔ video frame mapping: exact NTSC rates, the studio's 2:1, no drift over 100k frames."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from wasou_ik.camera.timesync import TimeSync
from wasou_ik.errors import InputError


def test_studio_rates_are_exactly_two_to_one():
    sync = TimeSync.from_fps(119.88, 59.94, offset=7)
    assert sync.mocap_rate == Fraction(120000, 1001)
    assert sync.video_rate == Fraction(60000, 1001)
    assert sync.ratio == Fraction(1, 2)


def test_no_drift_over_100k_frames():
    sync = TimeSync.from_fps(119.88, 59.94, offset=-3)
    m = np.arange(0, 200_001)
    v, exact = sync.video_frames(m)
    assert np.array_equal(exact, m % 2 == 0)
    assert np.array_equal(v[exact], m[exact] // 2 - 3)
    assert v[-1] == 100_000 - 3
    # odd frames fall exactly half-way between two video frames
    assert sync.video_time(199_999) == Fraction(199_999, 2) - 3
    # the other way: video frame 99 997 (after the -3 offset) shows mocap frame 200 000 exactly
    mm, ok = sync.mocap_frames(np.array([99_997, 99_998]))
    assert mm.tolist() == [200_000, 200_002] and ok.all()


def test_pairs_exact_keep_every_second_mocap_frame():
    sync = TimeSync.from_fps(119.88, 59.94, offset=2)
    assert sync.pairs(np.arange(10, 16)) == [(10, 7), (12, 8), (14, 9)]
    # video frames before 0 are dropped
    assert sync.pairs(np.arange(0, 4)) == [(0, 2), (2, 3)]
    assert TimeSync.from_fps(119.88, 59.94, offset=-1).pairs(np.arange(0, 6)) == [(2, 0), (4, 1)]


def test_mixed_ntsc_and_integer_rates_nearest():
    # 120 fps mocap (integer) against 59.94 fps video: the ratio is 500/1001, not 1/2
    sync = TimeSync.from_fps(120, 59.94)
    assert sync.ratio == Fraction(60000, 1001) / 120 == Fraction(500, 1001)
    pairs = sync.pairs(np.arange(0, 4001), nearest=True)
    v = np.array([p[1] for p in pairs])
    m = np.array([p[0] for p in pairs])
    assert np.array_equal(v, np.arange(v[0], v[-1] + 1))  # every video frame once
    # each chosen mocap frame is the nearest in time: |m - v * 1001/500| <= 1/2
    assert np.all(np.abs(m - v * 1001 / 500) <= 0.5)
    # 120 vs 59.94 drifts by 1 mocap frame per 500 video frames: after 33 s a naive 2:1 is 4 frames off
    assert m[-1] - 2 * v[-1] == 4
    assert sync.pairs(np.arange(0, 4001))[:2] == [(0, 0), (1001, 500)]  # exact coincidences only


def test_offset_must_be_whole_frames():
    with pytest.raises(InputError, match="whole number"):
        TimeSync.from_fps(119.88, 59.94, offset=1.5)


def test_bad_rate_is_input_error():
    with pytest.raises(InputError, match="positive"):
        TimeSync.from_fps(0, 59.94)
