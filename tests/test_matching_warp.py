"""Time-warp recovery on a real take (the issue's known-answer test) and global alignment.

Suit = the visible joints of ``cmu_131/131_01`` (walking part, 59.94 fps); kimono = the same take
resampled with a known smooth monotone warp (speed ±20 %), 2 mm noise, 10 % of the samples
dropped, moved by a known rigid offset. The recovered dense map must have median error
≤ 0.5 frame and ≥ 99 % of the kimono frames within 2 frames, for TRW-S and for DP; the offset
must come back within 3 mm.
"""

import numpy as np
import pytest

from matching import Anchor, MatchParams, match
from matching.warp import smooth_warp, warp_take
from matching_data import RATE, VISIBLE, real_visible

OFFSET = np.array([731.0, -254.0, 12.0])


@pytest.fixture(scope="module")
def warped(shared_data):
    suit = real_visible(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)
    w = smooth_warp(len(suit), amplitude=0.2, period=150.0, ratio=1.0, phase=0.5)
    kimono = warp_take(suit, w, noise_mm=2.0, drop=0.1, rng=np.random.default_rng(1)) + OFFSET
    return suit, kimono, w


def test_warp_is_what_the_issue_asks(warped):
    suit, kimono, w = warped
    speed = np.diff(w)
    assert speed.min() == pytest.approx(0.8, abs=0.01) and speed.max() == pytest.approx(1.2, abs=0.01)
    assert 0.08 < np.isnan(kimono[..., 0]).mean() < 0.12


@pytest.fixture(scope="module", params=["trws", "dp"])
def result(request, warped):
    suit, kimono, w = warped
    corr = match(suit, kimono, joints=VISIBLE, fps=RATE, suit_first_frame=130, kimono_first_frame=7,
                 solver=request.param)
    return corr, w


def test_recovers_the_warp(result):
    corr, w = result
    err = np.abs(corr.suit_time(np.arange(7, 7 + len(w))) - (w + 130))
    assert np.median(err) <= 0.5
    assert np.mean(err <= 2.0) >= 0.99


def test_recovers_the_offset_and_reports_the_result(result):
    corr, w = result
    assert np.allclose(corr.offset_mm, OFFSET, atol=3.0)
    assert corr.crossings == 0
    assert np.all(np.diff(corr.kimono_to_suit) >= 0)
    assert corr.lower_bound <= corr.energy.total + 1e-6
    e = corr.energy
    decoded = ["trws_decoded"] if corr.solver == "trws" else []
    assert list(e.as_dict()) == ["data", "continuity", "crossing", "cross_joint", "total", *decoded, "gap"]
    assert e.total == pytest.approx(e.data + e.continuity + e.crossing + e.cross_joint)
    assert e.gap == pytest.approx(e.total - corr.lower_bound)
    assert (e.trws_decoded >= e.total - 1e-6) if corr.solver == "trws" else e.trws_decoded is None
    assert corr.suit_frames[0] == 130 and corr.kimono_frames[0] == 7
    assert corr.iterations >= 1 and corr.seconds > 0


def test_paper_preset_fails_on_a_speed_change(warped):
    """The trap: the paper's weights pull towards equal speed (§9), so it cannot follow ±20 %."""
    suit, kimono, w = warped
    corr = match(suit, kimono - OFFSET, joints=VISIBLE, fps=RATE, params=MatchParams.paper(), solver="dp")
    err = np.abs(corr.kimono_to_suit - w)
    assert np.median(err) > 1.0
    assert np.allclose(corr.offset_mm, 0.0)  # alignment is off in the paper's model


def test_anchor_pins_a_node(warped):
    suit, kimono, w = warped
    s = suit[:120]
    k = kimono[: int(np.searchsorted(w, 119))]
    truth = int(np.argmin(np.abs(w - 60)))
    pin = Anchor("head", 60, truth + 3)  # deliberately 3 frames off the truth: the pin must win
    for solver in ("trws", "dp"):
        corr = match(s, k, joints=VISIBLE, fps=RATE, anchors=[pin], solver=solver)
        assert corr.labels[0, 60] == truth + 3
        assert corr.params.anchors == (("head", 60, truth + 3),)
        assert corr.params.as_dict()["anchors"] == [["head", 60, truth + 3]]


def test_missing_samples_on_both_sides(warped):
    """Suit nodes without a sample keep only their pairwise terms; no label points at a missing sample."""
    suit, kimono, w = warped
    s = np.array(suit)
    s[np.random.default_rng(9).random(s.shape[:2]) < 0.1] = np.nan
    corr = match(s, kimono, joints=VISIBLE, fps=RATE, solver="trws")
    err = np.abs(corr.kimono_to_suit - w)
    assert np.median(err) <= 0.5 and np.mean(err <= 2.0) >= 0.99
    picked = kimono[corr.labels.T, np.arange(len(VISIBLE))[None, :], 0]  # (Nm, J) kimono x at each label
    assert not np.isnan(picked).any()
