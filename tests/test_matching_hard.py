"""Hard generated pairs from the real take ``cmu_131/131_01`` (issue 11): turned, shifted, standing prefix, two rates.

Suit = the visible joints of ``131_01``, file frames 260:800 at the file's 120 fps (the walk).
Kimono = :func:`matching.warp.hard_pair`: the same walk with a ±20 % speed warp, 2 s of standing
in the pose of suit frame 0 before it, turned 0/30/90/180° about the vertical, moved 0.7 m, 2 mm
noise, 10 % of the samples missing, at 120 fps or at 60 fps. Errors are in frames at the
matching rate (59.94 fps), over the kimono frames after the prefix (in the prefix every suit
moment of the still start is as good as another).
"""

import numpy as np
import pytest

from matching import MatchParams, match
from matching.handedness import mirror_image
from matching.warp import hard_pair
from matching_data import VISIBLE, real_visible_native

SHIFT = np.array([700.0, 0.0, 0.0])
RATE = MatchParams().rate
#: The visible left/right pairs: the mirror test's (matching.handedness).
PAIRS = (("left_wrist", "right_wrist"), ("left_ankle", "right_ankle"))
PAIR_COLS = [(VISIBLE.index(a), VISIBLE.index(b)) for a, b in PAIRS]


@pytest.fixture(scope="module")
def suit(shared_data):
    return real_visible_native(str(shared_data / "cmu_131" / "131_01.bvh"), 260, 800)


def _case(suit, yaw, kfps):
    pos, fps = suit
    kim, truth, npre = hard_pair(pos, fps, kfps, yaw_deg=yaw, shift_mm=SHIFT, prefix_s=2.0,
                                 rng=np.random.default_rng(int(yaw) + int(kfps)))
    return pos, fps, kim, truth, npre


CASES = [(s, y, k) for s in ("trws", "dp") for y in (0, 30, 90, 180) for k in (120.0, 60.0)]


@pytest.mark.parametrize("solver,yaw,kfps", CASES)
def test_hard_pair(suit, solver, yaw, kfps):
    pos, fps, kim, truth, npre = _case(suit, yaw, kfps)
    corr = match(pos, kim, joints=VISIBLE, fps=fps, kimono_fps=kfps, solver=solver, reference="head",
                 mirror_pairs=PAIRS)
    assert not corr.mirrored and corr.handedness.ratio > 1.0 and not corr.handedness.unsure
    assert corr.fps == fps and corr.kimono_fps == kfps and corr.match_fps == pytest.approx(RATE)
    err = np.abs(corr.kimono_to_suit - truth)[npre:] * RATE / fps
    assert np.median(err) <= 0.5
    assert np.mean(err <= 2.0) >= 0.99
    assert corr.crossings == 0
    assert abs((corr.yaw_deg - yaw + 180) % 360 - 180) <= 3.0
    assert np.allclose(corr.offset_mm, SHIFT, atol=10.0)
    # the alignment maps the kimono back onto the suit: residual at the true times is the noise
    i = np.arange(npre, len(truth), 7)
    back = corr.to_suit_space(kim[i])
    lo = np.floor(truth[i]).astype(int)
    f = (truth[i] - lo)[:, None, None]
    ref = pos[lo] * (1 - f) + pos[np.minimum(lo + 1, len(pos) - 1)] * f
    assert np.nanmedian(np.linalg.norm(back - ref, axis=2)) < 6.0


@pytest.mark.parametrize("yaw,kfps", [(0, 120.0), (30, 60.0), (180, 120.0)])
def test_mirrored_hard_pair_is_matched_against_the_suit_mirror_image(suit, yaw, kfps):
    """The same hard pair performed to the other side (its mirror image, left and right exchanged):
    the mirror test finds it, and the map is as good as the unmirrored pair's, with the turn -yaw
    (a reflection M turns the other way: M R(ψ) = R(-ψ) M). Without the test the map fails."""
    pos, fps, kim, truth, npre = _case(suit, yaw, kfps)
    kim_m = mirror_image(kim, PAIR_COLS)
    corr = match(pos, kim_m, joints=VISIBLE, fps=fps, kimono_fps=kfps, reference="head", mirror_pairs=PAIRS)
    assert corr.mirrored and corr.handedness.ratio < 0.8 and not corr.handedness.unsure
    assert any("mirrors the suit take" in n for n in corr.notes)
    err = np.abs(corr.kimono_to_suit - truth)[npre:] * RATE / fps
    assert np.median(err) <= 0.5
    assert np.mean(err <= 2.0) >= 0.99
    assert corr.crossings == 0
    assert abs((corr.yaw_deg + yaw + 180) % 360 - 180) <= 3.0
    # the alignment maps the kimono onto the suit's mirror image: residual at the true times is the noise
    i = np.arange(npre, len(truth), 7)
    back = corr.to_suit_space(kim_m[i])
    lo = np.floor(truth[i]).astype(int)
    f = (truth[i] - lo)[:, None, None]
    pm = corr.suit_as_matched(pos, PAIR_COLS)
    ref = pm[lo] * (1 - f) + pm[np.minimum(lo + 1, len(pos) - 1)] * f
    assert np.nanmedian(np.linalg.norm(back - ref, axis=2)) < 6.0
    off = match(pos, kim_m, joints=VISIBLE, fps=fps, kimono_fps=kfps, reference="head", mirror_pairs=PAIRS,
                params=MatchParams.default().with_(mirror="off"))
    assert not off.mirrored and not off.handedness.tested
    e_off = np.abs(off.kimono_to_suit - truth)[npre:] * RATE / fps
    assert np.mean(e_off <= 2.0) < 0.9  # matched to the wrong side, the map does not hold


def test_rate_policy_same_map_at_120_and_60_fps(suit):
    """The same pair given at 120 fps and decimated to 60 fps: maps agree within 1 frame (median, at 60 fps)."""
    pos, fps, kim, truth, npre = _case(suit, 90, 120.0)
    a = match(pos, kim, joints=VISIBLE, fps=120.0)
    b = match(pos[::2], kim[::2], joints=VISIBLE, fps=60.0)
    n = min(len(b.kimono_to_suit), len(a.kimono_to_suit[::2]))
    d = np.abs(a.kimono_to_suit[::2][:n] / 2.0 - b.kimono_to_suit[:n])
    assert np.median(d) <= 1.0
    assert np.mean(d <= 2.0) >= 0.97
    assert a.match_fps == b.match_fps == pytest.approx(RATE)
    assert a.yaw_deg == pytest.approx(b.yaw_deg, abs=1.0)


def test_weights_mean_the_same_at_any_input_rate(suit):
    """Without the rate policy, 120 fps input would run the 59.94-fps weights on twice the nodes; with it the
    matching's own rate is the same and the energies of the two inputs are within a few per cent."""
    pos, fps, kim, truth, npre = _case(suit, 0, 120.0)
    a = match(pos, kim, joints=VISIBLE, fps=120.0)
    b = match(pos[::2], kim[::2], joints=VISIBLE, fps=60.0)
    assert a.energy.total == pytest.approx(b.energy.total, rel=0.1)
