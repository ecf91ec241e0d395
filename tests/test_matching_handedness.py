"""The mirror test (matching.handedness): a second take performed to the other side.

Known answers: a mirror image of a mirror image is the take itself; the body-frame features do not
move when a take is turned and shifted; a take is nearer its own mirror image's mirror image than
the mirror image. On the shared pairs the dance's second take (005_20) is the mirror image of the
first (copy baseline 214 mm as recorded against 62 mm mirrored); the other four are not.
"""

import dataclasses

import numpy as np
import pytest

from matching import Correspondence, MatchingInputError, match
from matching.alignment import turn
from matching.handedness import Handedness, body_features, mirror_image, mirror_test
from matching.rate import resample
from matching_data import VISIBLE, real_visible, real_visible_native

PAIRS = (("left_wrist", "right_wrist"), ("left_ankle", "right_ankle"))
COLS = [(VISIBLE.index(a), VISIBLE.index(b)) for a, b in PAIRS]
HEAD = VISIBLE.index("head")


@pytest.fixture(scope="module")
def walk(shared_data):
    return real_visible_native(str(shared_data / "cmu_131" / "131_01.bvh"), 260, 800)


def test_mirror_image_is_an_involution_that_exchanges_the_pairs():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(7, 5, 3)) * 300
    m = mirror_image(x, COLS)
    np.testing.assert_array_equal(mirror_image(m, COLS), x)
    lw, rw = VISIBLE.index("left_wrist"), VISIBLE.index("right_wrist")
    np.testing.assert_array_equal(m[:, lw], x[:, rw] * [-1, 1, 1])  # x reflected (up z), sides exchanged
    np.testing.assert_array_equal(m[:, HEAD], x[:, HEAD] * [-1, 1, 1])
    # a reflection is no turn: the mirror image of an asymmetric point set is no rotation of it
    assert np.linalg.det(np.diag([-1.0, 1.0, 1.0])) < 0
    # about another vertical axis (y up) the first horizontal axis is z
    np.testing.assert_array_equal(mirror_image(x, COLS, up=1)[:, HEAD], x[:, HEAD] * [1, 1, -1])


def test_body_features_ignore_where_the_take_stands_and_faces(walk):
    pos, _ = walk
    a = body_features(pos, COLS, reference=HEAD)
    b = body_features(turn(pos, 137.0) + np.array([2500.0, -800.0, 40.0]), COLS, reference=HEAD)
    ok = np.isfinite(a).all(axis=1)
    assert ok.mean() > 0.8
    np.testing.assert_allclose(b[ok], a[ok], atol=1e-6)


def test_a_take_and_its_mirror_image_are_told_apart(shared_data):
    """A warped, turned, noisy copy of the dance's first take (an asymmetric act) and its mirror image."""
    from matching.warp import hard_pair

    s = np.array(real_visible(str(shared_data / "cmu_dance" / "005_19.bvh")))
    kim, _, _ = hard_pair(s, 59.94, 59.94, yaw_deg=60.0, shift_mm=(900.0, -300.0, 0.0), noise_mm=5.0,
                          rng=np.random.default_rng(3))
    same = mirror_test(s, kim, COLS, reference=HEAD)
    other = mirror_test(s, mirror_image(kim, COLS), COLS, reference=HEAD)
    assert not same.mirrored and same.ratio > 1.5 and not same.unsure
    assert other.mirrored and other.ratio < 0.67 and not other.unsure
    assert other.note.startswith("the kimono take mirrors the suit take") and same.note == ""
    assert other.blocks == 8 and other.frames > 0.4 * len(kim)  # 10 % of each joint's samples are missing


def test_a_gait_is_nearly_its_own_mirror_image_so_the_test_is_unsure(walk):
    """The second half of the walk against the first: a left step mirrored is a right step, so the
    test cannot tell the sides (ratio about 1) and says so instead of guessing."""
    pos, fps = walk
    s, _ = resample(pos, fps, 0, 59.94)
    half = len(s) // 2
    h = mirror_test(s[:half], turn(s[half:], 60.0), COLS, reference=HEAD)
    assert 0.8 < h.ratio < 1.25 and h.unsure and not h.mirrored
    assert h.note.startswith("handedness unsure") and "matched as recorded" in h.note


def test_no_pair_or_too_few_frames_is_not_tested(walk):
    pos, _ = walk
    assert not mirror_test(pos, pos, []).tested
    h = mirror_test(pos, pos[:4], COLS, reference=HEAD)
    assert not h.tested and not h.mirrored and not h.unsure and h.note == ""


def test_handedness_survives_the_correspondence_file(walk, tmp_path):
    pos, fps = walk
    kim = mirror_image(pos[::2], COLS)
    c = match(pos, kim, joints=VISIBLE, fps=fps, kimono_fps=fps / 2, mirror_pairs=PAIRS, reference="head")
    assert c.mirrored and c.summary()["handedness"]["mirrored"] is True
    assert "mirror image of the suit take" in c.summary_line()
    c.save(tmp_path / "c.npz")
    back = Correspondence.load(tmp_path / "c.npz")
    assert back.mirrored and back.handedness.ratio == pytest.approx(c.handedness.ratio)
    assert back.handedness == dataclasses.replace(c.handedness)
    assert not Handedness.from_dict(Handedness.not_tested().as_dict()).tested


def test_bad_mirror_pairs_name_the_field(walk):
    pos, fps = walk
    with pytest.raises(MatchingInputError, match="mirror_pairs"):
        match(pos, pos, joints=VISIBLE, fps=fps, mirror_pairs=(("left_wrist", "left_knee"),))
    with pytest.raises(MatchingInputError, match="mirror_pairs"):
        match(pos, pos, joints=VISIBLE, fps=fps, mirror_pairs=(("left_wrist", "left_wrist"),))


SHARED = {"walk": ("cmu_131/131_01.bvh", "cmu_131/131_02.bvh", False),
          "sword": ("cmu_sword/002_08.bvh", "cmu_sword/002_09.bvh", False),
          "dance": ("cmu_dance/005_19.bvh", "cmu_dance/005_20.bvh", True),
          "dribble": ("cmu_dribble/006_02.bvh", "cmu_dribble/006_03.bvh", False),
          "slowwalk": ("cmu_slowwalk/007_04.bvh", "cmu_slowwalk/007_05.bvh", False)}


@pytest.mark.parametrize("name", list(SHARED))
def test_shared_pairs_handedness(shared_data, name):
    """The dance's second take is the first one's mirror image; the sword is unsure (and kept as recorded)."""
    a, b, mirrored = SHARED[name]
    h = mirror_test(real_visible(str(shared_data / a)), real_visible(str(shared_data / b)), COLS, reference=HEAD)
    assert h.mirrored == mirrored
    if mirrored:
        assert h.ratio < 0.6 and h.t < -5
    else:
        assert h.ratio > 1.05
        assert h.unsure == (name == "sword")


def test_a_studio_can_set_the_side_and_the_test_is_reported_beside_it(walk):
    """``MatchParams.mirror``: "mirrored" / "recorded" decide, the test still runs and a disagreement is said;
    "off" runs no test; anything else is refused naming the field."""
    from matching import MatchParams

    pos, fps = walk
    kim = mirror_image(pos[::2], COLS)
    kw = dict(joints=VISIBLE, fps=fps, kimono_fps=fps / 2, mirror_pairs=PAIRS, reference="head")
    tested = match(pos, kim, **kw)
    forced = match(pos, kim, params=MatchParams.default().with_(mirror="mirrored"), **kw)
    wrong = match(pos, kim, params=MatchParams.default().with_(mirror="recorded"), **kw)
    off = match(pos, kim, params=MatchParams.default().with_(mirror="off"), **kw)
    assert tested.mirrored and tested.handedness.setting == "test"
    assert forced.mirrored and forced.handedness.ratio == pytest.approx(tested.handedness.ratio)
    np.testing.assert_array_equal(forced.kimono_to_suit, tested.kimono_to_suit)  # the same map
    assert "set by the take file (mirror = 'mirrored')" in forced.notes[0] and "disagrees" not in forced.notes[0]
    assert not wrong.mirrored and "the test disagrees" in wrong.notes[0]
    assert not off.mirrored and not off.handedness.tested and not any("mirror" in n for n in off.notes)
    assert MatchParams.paper().mirror == "off"
    back = Handedness.from_dict(forced.handedness.as_dict())
    assert back.setting == "mirrored" and back.mirrored
    with pytest.raises(MatchingInputError, match="mirror"):
        MatchParams.default().with_(mirror="yes")
