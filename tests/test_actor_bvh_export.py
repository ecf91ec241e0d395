"""BVH export of a fitted motion reloads through the project's BVH reader to the same joints."""

import numpy as np
import pytest

from actor_synthetic import smooth_motion, take_from_motion
from wasou_ik.actor import fit_suit, generate_urdf_for_take, load_actor
from wasou_ik.actor.bvh_export import bvh_text, write_bvh
from wasou_ik.errors import InputError
from wasou_ik.io import load_take
from wasou_ik.rig import load_rig
from wasou_ik.take import Take

RIG = load_rig("paper25")


@pytest.mark.parametrize("up", ["y", "z"])
def test_synthetic_round_trip(tmp_path, up):
    actor = load_actor()
    take = take_from_motion(actor, smooth_motion(actor, 25, seed=2, amplitude=1.0))
    fit = fit_suit(actor, take)
    path = write_bvh(tmp_path / "fit.bvh", actor, fit, up_axis=up)
    back = load_take(path, rig=RIG, up_axis=up)  # the unit (m) is stated in the file
    assert back.joints == RIG.joints and back.fps == pytest.approx(120.0) and back.n_frames == 25
    assert np.abs(back.positions - fit.positions_mm(actor)).max() < 1e-3
    assert np.abs(back.positions - take.positions).max() < 2e-3


def test_cmu_131_01_fit_exports_and_reloads_within_0_1_mm(shared_data, tmp_path):
    take = load_take(shared_data / "cmu_131" / "131_01.bvh", rig=RIG).crop(300, 420)
    actor = load_actor(text=generate_urdf_for_take(take, RIG), rig=RIG)
    fit = fit_suit(actor, take)
    assert np.nanmax(fit.residual_mm) < 0.01  # sub-millimetre (in fact sub-micrometre) on a skeleton take
    path = write_bvh(tmp_path / "131_01_fit.bvh", actor, fit)
    back = load_take(path)  # no options: the rig's names and the stated unit
    assert np.abs(back.positions - fit.positions_mm(actor)).max() <= 0.1
    assert np.abs(back.positions - take.positions).max() <= 0.1


def test_unfitted_frames_are_refused_or_held():
    actor = load_actor()
    take = take_from_motion(actor, smooth_motion(actor, 6, seed=4))
    pos = np.array(take.positions)
    pos[3] = np.nan
    fit = fit_suit(actor, Take(take.joints, pos, take.fps, source="gap.bvh"))
    with pytest.raises(InputError, match="1 frames were not fitted .first: frame 3"):
        bvh_text(actor, fit)
    text = bvh_text(actor, fit, hold_missing=True)
    rows = text.split("Frame Time:")[1].strip().splitlines()[1:]
    assert rows[3] == rows[2]


def test_export_refuses_urdf_without_the_euler_chain():
    actor = load_actor()
    text = actor.urdf_text.replace('name="neck_ry"', 'name="neck_pitch"')
    odd = load_actor(text=text, rig=RIG)
    fit = fit_suit(odd, take_from_motion(odd, smooth_motion(odd, 2)))
    with pytest.raises(InputError, match="neck_ry"):
        bvh_text(odd, fit)


@pytest.mark.parametrize("unit,hip_height", [("m", 1.0), ("cm", 100.0), ("mm", 1000.0)])
def test_unit_option_is_stated_and_read_back(tmp_path, unit, hip_height):
    """Default metres: one BVH unit is one Blender unit (1 m) at Blender's default import scale."""
    actor = load_actor()
    take = take_from_motion(actor, smooth_motion(actor, 5, seed=3))
    fit = fit_suit(actor, take)
    path = write_bvh(tmp_path / f"fit_{unit}.bvh", actor, fit, unit=unit)
    text = path.read_text()
    assert text.startswith(f"HIERARCHY # unit: {unit}\n")
    rows = text.split("Frame Time:")[1].strip().splitlines()[1:]
    root_height = float(rows[0].split()[1])  # Y-up: the root's Yposition channel
    assert 0.8 * hip_height < root_height < 1.2 * hip_height
    back = load_take(path)
    assert back.meta.unit == unit and back.meta.map == "identity"
    assert np.abs(back.positions - fit.positions_mm(actor)).max() < 1e-3
    if unit == "m":
        assert write_bvh(tmp_path / "default.bvh", actor, fit).read_text() == text
    bvhio = pytest.importorskip("bvhio")  # a second reader passes over the comment
    root = bvhio.readAsHierarchy(str(path))
    root.loadPose(0)
    hip = np.array(root.PositionWorld, dtype=float)
    np.testing.assert_allclose(hip * 1000.0 / hip_height, fit.positions_mm(actor)[0, RIG.index("hip")][[0, 2, 1]]
                               * [1, 1, -1], atol=1e-2)
