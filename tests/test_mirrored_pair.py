"""A second take performed to the other side: the shared dance pair (cmu_dance 005_19 -> 005_20).

Its second take is the first one's mirror image (matching.handedness). Matched and copied as
recorded, its left limbs take the suit's left limbs' poses while doing what the suit's right limbs
did: copy baseline 214 mm, IK 66.9 mm (main before session 14). Against the suit take's mirror
image the copy baseline is 62 mm and the IK 40.8 mm, and every output says so.
"""

import numpy as np
import pytest

from matching import MatchParams
from wasou_ik import steps
from wasou_ik.evaluation.evaluate import evaluate_pair, prepare_pair
from wasou_ik.rig import load_rig


@pytest.fixture(scope="module")
def dance(shared_data):
    rig = load_rig()
    suit = steps.load_side(shared_data / "cmu_dance" / "005_19.bvh", rig)
    second = steps.load_side(shared_data / "cmu_dance" / "005_20.bvh", rig)
    return rig, suit, second


def test_mirrored_second_take_is_matched_copied_and_learned_from_the_mirror_image(dance):
    rig, suit, second = dance
    ev, rec, ctx = evaluate_pair(suit, second, rig)
    corr = ctx.correspondence
    assert corr.mirrored and not corr.handedness.unsure
    assert any("mirrors the suit take" in w for w in ev.warnings)
    assert ev.to_dict()["warnings"] == list(ev.warnings)
    assert ev.ik.occluded_mpjpe_mm < 45.0
    assert ev.baselines["copy"].occluded_mpjpe_mm < 70.0
    assert ev.ik.within_d_fraction >= 0.99
    # the context's suit take is the mirror image: its left wrist is the recorded right wrist, reflected
    lw, rw = suit.index("left_wrist"), suit.index("right_wrist")
    np.testing.assert_allclose(ctx.suit.positions[:, lw], suit.positions[:, rw] * [-1.0, 1.0, 1.0])
    # the API's one path (reconstruct with the recorded suit take) gives the same reconstruction
    kimono, _ = steps.hide_occluded(second, rig)
    again = steps.reconstruct(suit, kimono, corr, rig)
    np.testing.assert_allclose(again.positions, rec.positions, atol=1e-6)


def test_without_the_mirror_test_the_dance_is_matched_to_the_wrong_side(dance):
    rig, suit, second = dance
    ctx = prepare_pair(suit, second, rig, match_params=MatchParams.default().with_(mirror="off"))
    ev, _, _ = evaluate_pair(suit, second, rig, ctx=ctx)
    assert not ctx.correspondence.mirrored and not ctx.correspondence.handedness.tested
    assert ev.baselines["copy"].occluded_mpjpe_mm > 180.0
    assert ev.ik.occluded_mpjpe_mm > 60.0
