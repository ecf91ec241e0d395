"""Measuring an actor on a suit take: lengths, rigid groups, bad takes."""

import numpy as np
import pytest

from actor_synthetic import smooth_motion, take_from_motion
from wasou_ik.actor import fit_suit, generate_urdf_for_take, load_actor, measure_offsets
from wasou_ik.actor.template import typical_offsets_mm
from wasou_ik.actor.urdf_writer import urdf_text
from wasou_ik.errors import InputError
from wasou_ik.rig import load_rig
from wasou_ik.take import Take

RIG = load_rig("paper25")


@pytest.fixture(scope="module")
def hidden():
    """A hidden actor with non-template offsets (pelvis and collars asymmetric, one collar zero)."""
    rng = np.random.default_rng(21)
    offsets = {c: o + rng.normal(scale=25.0, size=3) for c, o in typical_offsets_mm(RIG).items()}
    offsets["left_clavicle"] = np.zeros(3)
    actor = load_actor(text=urdf_text(RIG, offsets, name="hidden"), rig=RIG)
    take = take_from_motion(actor, smooth_motion(actor, 40, seed=8))
    return actor, offsets, take


def test_lengths_and_group_shapes_are_recovered(hidden):
    actor, offsets, take = hidden
    m = measure_offsets(take, RIG)
    for child, off in offsets.items():
        assert np.linalg.norm(m.offsets_mm[child]) == pytest.approx(np.linalg.norm(off), abs=1e-9)
        assert m.bones[child].spread_mm < 1e-9
    # the hip's group (two pelvis bones + spine) keeps its shape: pairwise distances
    kids = ["right_pelvis", "left_pelvis", "lower_spine"]
    for a in kids:
        for b in kids:
            assert np.linalg.norm(m.offsets_mm[a] - m.offsets_mm[b]) == pytest.approx(
                np.linalg.norm(offsets[a] - offsets[b]), abs=1e-6)
    assert m.group_residual_mm["hip"] < 1e-9
    assert np.all(m.offsets_mm["left_clavicle"] == 0.0)


def test_measured_urdf_fits_the_take_exactly(hidden):
    _actor, _offsets, take = hidden
    measured = load_actor(text=generate_urdf_for_take(take, RIG), rig=RIG)
    fit = fit_suit(measured, take)
    assert np.nanmax(fit.residual_mm) < 1e-3


def test_too_few_valid_frames(hidden):
    _actor, _offsets, take = hidden
    pos = np.array(take.positions)
    pos[5:, RIG.index("left_toe_end")] = np.nan
    with pytest.raises(InputError, match=r"bone left_toe_base -> left_toe_end: only 5 frames"):
        measure_offsets(Take(take.joints, pos, take.fps, source="short.bvh"), RIG)


def test_non_rigid_bone_is_named_with_its_spread(hidden):
    _actor, _offsets, take = hidden
    pos = np.array(take.positions)
    k, p = RIG.index("right_wrist"), RIG.index("right_elbow")
    pos[::2, k] = pos[::2, p] + 1.5 * (pos[::2, k] - pos[::2, p])  # forearm 50 % longer in half the frames
    with pytest.raises(InputError) as err:
        measure_offsets(Take(take.joints, pos, take.fps, source="stretchy.c3d"), RIG)
    msg = str(err.value)
    assert msg.startswith("stretchy.c3d: bone right_elbow -> right_wrist: length spread (IQR)")
    assert "not one rigid skeleton" in msg


def test_take_missing_rig_joint():
    actor = load_actor()
    take = take_from_motion(actor, smooth_motion(actor, 3)).select(list(RIG.joints[:-1]))
    with pytest.raises(InputError, match=r"lacks rig joints \['head_top'\]"):
        measure_offsets(take, RIG)
