"""The floor term of the IK (wasou_ik.ik.floor): feet lifted to the floor the suit take showed, nothing else moved."""

import numpy as np
import pytest

from ik_toy import make_actor, smooth_motion
from wasou_ik.ik.floor import NO_FLOOR_MM, floor_heights, floor_param
from wasou_ik.ik.kinematics import batch_positions_mm
from wasou_ik.ik.layout import q_layout
from wasou_ik.ik.per_frame import FrameSolver
from wasou_ik.ik.posture import PostureWeights
from wasou_ik.ik.result import OK
from wasou_ik.ik.solution import IKProblem
from wasou_ik.steps import foot_floor_joints

D = 5.0


def test_floor_heights_are_the_low_quantile_of_each_joint():
    z = np.stack([np.arange(101.0), 1000.0 - np.arange(101.0)], axis=1)  # (101 frames, 2 joints)
    pos = np.zeros((101, 2, 3))
    pos[..., 2] = z
    pos[5, 0, 2] = np.nan  # a missing sample is ignored, not read as 0
    got = floor_heights(pos, quantile=0.01)
    assert got[0] == pytest.approx(np.quantile(np.delete(z[:, 0], 5), 0.01))
    assert got[1] == pytest.approx(900.0 + 1.0)
    pos[:, 1] = np.nan
    assert np.isnan(floor_heights(pos)[1])  # never measured: no floor
    np.testing.assert_array_equal(floor_param(np.array([12.0, np.nan]), 2), [12.0, NO_FLOOR_MM])


def test_the_feet_are_found_from_the_rig():
    actor, _ = make_actor()
    assert foot_floor_joints(actor.rig) == ("right_toe_base", "right_toe_end", "left_toe_base", "left_toe_end")


@pytest.fixture(scope="module")
def frames():
    actor, fk = make_actor()
    rig = actor.rig
    layout = q_layout(actor.model)
    solver = FrameSolver(fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
    q = smooth_motion(actor.model, 40, np.random.default_rng(11), fps=60.0)
    x = batch_positions_mm(fk, q)
    vis = [rig.joints.index(j) for j in rig.visible]
    hidden = [j for j in rig.joints if j not in rig.visible]
    return rig, solver, q, x, vis, hidden


def _solve(frames, floor_mm):
    rig, solver, q, x, vis, hidden = frames
    return solver.reconstruct(IKProblem(q, x, x[:, vis], np.arange(len(q)), 60.0, D, floor_mm=floor_mm))


def test_a_toe_below_its_floor_is_lifted_to_it_with_the_visible_joints_within_d(frames):
    rig, solver, q, x, vis, hidden = frames
    toe = rig.joints.index("right_toe_end")
    level = float(np.median(x[:, toe, 2]))  # half the frames have the toe below this floor
    floor = np.full(len(hidden), np.nan)
    floor[hidden.index("right_toe_end")] = level
    free = _solve(frames, None)
    rec = _solve(frames, floor)
    assert (rec.status == OK).all()
    assert np.nanmax(rec.visible_error_mm) <= D + 1e-3
    below = x[:, toe, 2] < level - 5.0
    assert below.sum() >= 10
    # the exact reference with no floor is the reference itself; with the floor the toe comes up to it
    assert np.abs(free.positions[:, toe, 2] - x[:, toe, 2]).max() < 0.1
    assert rec.positions[below, toe, 2].min() >= level - 1.0
    assert np.abs(rec.positions[below, toe, 2] - level).max() < 1.0  # lifted to the floor, not beyond
    # frames well above the floor keep their pose (the hinge is zero there)
    above = x[:, toe, 2] > level + 20.0
    assert above.sum() >= 5
    assert np.abs(rec.positions[above] - free.positions[above]).max() < 0.1


def test_a_floor_far_below_changes_nothing(frames):
    rig, solver, q, x, vis, hidden = frames
    low = np.full(len(hidden), -1.0e4)
    a, b = _solve(frames, None), _solve(frames, low)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_the_floor_follows_a_lower_kimono_take_down_never_up(frames):
    from wasou_ik.ik.floor import floor_shift_mm
    from wasou_ik.steps import foot_floor
    from wasou_ik.take import Take

    rig, solver, q, x, vis, hidden = frames
    suit = Take(joints=rig.joints, positions=x, fps=60.0, source="suit", rig=rig.name)

    def shifted(dz):
        pos = np.array(x)
        pos[..., 2] += dz
        return Take(joints=rig.joints, positions=pos, fps=60.0, source="kimono", rig=rig.name)

    ends = [rig.joints.index(j) for j in ("right_ankle", "left_ankle")]
    assert floor_shift_mm(x[:, ends], x[:, ends] - 100.0) == pytest.approx(-100.0)
    assert floor_shift_mm(x[:, ends], x[:, ends] + 100.0) == 0.0  # never raised
    base = foot_floor(suit, rig)
    feet = np.isfinite(base)
    assert [h for h, f in zip(rig.hidden, feet) if f] == ["right_toe_base", "right_toe_end", "left_toe_base",
                                                          "left_toe_end"]
    np.testing.assert_allclose(foot_floor(suit, rig, shifted(-100.0))[feet], base[feet] - 100.0, atol=1e-9)
    np.testing.assert_array_equal(foot_floor(suit, rig, shifted(+100.0))[feet], base[feet])
    # the kimono take read without its hidden joints (as the pipeline passes it) gives the same floor
    blind = shifted(-100.0)
    pos = np.array(blind.positions)
    pos[:, [rig.joints.index(j) for j in rig.hidden]] = np.nan
    blind = Take(joints=rig.joints, positions=pos, fps=60.0, source="kimono", rig=rig.name)
    np.testing.assert_allclose(foot_floor(suit, rig, blind)[feet], base[feet] - 100.0, atol=1e-9)
