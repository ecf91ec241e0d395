"""The library API (the README's ten lines) on generated data with a hidden ground truth."""

from __future__ import annotations

import numpy as np
import pytest

import wasou_ik
from wasou_ik.errors import InputError
from wasou_ik.synthetic import make_pair, performance_centre_mm


@pytest.fixture(scope="module")
def pair():
    return make_pair(seed=2, seconds=1.5)


def test_match_reconstruct_project(pair):
    rig = wasou_ik.load_rig("paper25")
    suit, kimono = pair.suit.resample(59.94), pair.kimono.resample(59.94)
    corr = wasou_ik.match_takes(suit, kimono, rig)
    true_map = np.interp(kimono.frames * 2.0, np.arange(pair.kimono.n_frames), pair.true_suit_frame) / 2.0
    err = np.abs(corr.suit_time(kimono.frames) - true_map)
    assert np.median(err) < 1.0
    rec = wasou_ik.reconstruct(suit, kimono, corr, rig, d_mm=5.0)
    assert rec.n_frames == kimono.n_frames and rec.joints == rig.joints
    ok = rec.status == 0
    assert ok.mean() >= 0.99 and np.nanmax(rec.visible_error_mm[ok]) <= 5.0 + 1e-6
    truth = pair.kimono_truth.resample(59.94)
    hidden = [rig.index(j) for j in rig.hidden]
    mpjpe = np.nanmean(np.linalg.norm(rec.positions[:, hidden] - truth.positions[:, hidden], axis=2))
    assert mpjpe < 40.0

    from wasou_ik.camera.synthetic import synthetic_camera

    cam = synthetic_camera(performance_centre_mm(kimono), 4500.0, (1280, 720), fov_deg=50.0)
    labels = wasou_ik.project(rec, cam, rig, video_fps=59.94).labels
    assert list(labels.mocap_frames) == list(rec.frames)  # same rate: one video frame per mocap frame
    assert (labels.v[:, rig.index("head")] == 2).all() and (labels.v[:, rig.index("hip")] == 1).all()
    half = wasou_ik.project(rec, cam, rig, video_fps=59.94 / 2, offset_frames=3).labels
    assert np.all(np.diff(half.mocap_frames) == 2) and half.video_frames[0] - 3 == half.mocap_frames[0] // 2


def test_match_takes_at_their_own_rates(pair):
    """Takes at 119.88 and 59.94 fps go to the matcher as they are: it matches at its one rate
    (MatchParams.rate, 59.94) and the correspondence speaks each take's own frames."""
    kimono = pair.kimono.resample(59.94)
    corr = wasou_ik.match_takes(pair.suit, kimono)
    assert corr.match_fps == pytest.approx(60000 / 1001) and corr.kimono_fps == pytest.approx(60000 / 1001)
    assert corr.fps == pytest.approx(120000 / 1001)
    true_map = np.interp(kimono.frames * 2.0, np.arange(pair.kimono.n_frames), pair.true_suit_frame)
    assert np.median(np.abs(corr.suit_time(kimono.frames) - true_map)) < 2.0  # suit frames at 119.88
    with pytest.raises(InputError, match="rate"):
        wasou_ik.match_takes(pair.suit, kimono, fps=-1.0)


def test_evaluate_against_the_hidden_truth(pair):
    ev = wasou_ik.evaluate(pair.suit, pair.kimono_truth, "paper25")
    d = ev.to_dict()
    assert d["ratio_to_copy"] < 1.0
    assert "copy" in d["baselines"]
