"""A re-solve of some frames (the re-anchored pose model, wasou_ik.steps.reanchor): each frame
started from a given configuration, and the rows put back into the take's reconstruction.

Known answers on the toy actor: started at its own solution, a frame of the same problem is solved
again to within IPOPT's tolerance; the spliced reconstruction holds the re-solve on exactly those
rows (iterations and seconds summed) and every other row to the bit; a re-solve of other frames is
refused. On the shared slow walk with the head missing for its first 45 frames (bench_gaps's seed 1
gap), the re-anchoring re-solves exactly the filled-head frames, brings their hidden joints nearer the
hidden truth (13.59 -> 13.14 mm: the fill is 10.9 mm off there, the first solve's head 11.2), and
leaves every other frame as the single solve made it. (It is not a gain on every gap: with the left
wrist and ankle missing beside the head, 28-58 and 45-90, the first solve's head is 18.9 mm off
against the fill's 16.3 and those frames lose 1.2 mm; ``bench_gaps`` over 20 seeds is the measure.)
"""

import dataclasses

import numpy as np
import pytest

from ik_toy import toy_take
from wasou_ik.ik.posture import PostureWeights
from wasou_ik.ik.solution import IKProblem
from wasou_ik.ik.solver import make_solver

D = 5.0


@pytest.fixture(scope="module")
def toy():
    t = toy_take(10, 3)
    return t.fk, t.rig, t.layout, t.q, t.x, t.vis


def test_a_frame_started_at_its_solution_is_solved_again_to_the_same_pose(toy):
    fk, rig, layout, q, x, vis = toy
    rng = np.random.default_rng(4)
    targets = x[:, vis] + rng.normal(0.0, 8.0, (len(q), len(vis), 3))  # the reference misses its targets
    prob = IKProblem(q, x, targets, np.arange(len(q)), 60.0, D)
    solver = make_solver("frame", fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
    first = solver.reconstruct(prob)
    rows = np.array([2, 3, 4, 7])
    sub = dataclasses.replace(prob.subset(rows), start_q=first.q[rows])
    np.testing.assert_array_equal(sub.start_q, first.q[rows])
    again = solver.reconstruct(sub)
    assert np.abs(again.positions - first.positions[rows]).max() < 0.05  # the same optimum, mm
    assert np.nanmax(again.visible_error_mm) <= D + 1e-3
    moved = dataclasses.replace(again, positions=again.positions + 1.0)
    both = first.with_rows(rows, moved)
    np.testing.assert_array_equal(both.positions[rows], moved.positions)
    keep = np.setdiff1d(np.arange(len(q)), rows)
    np.testing.assert_array_equal(both.positions[keep], first.positions[keep])
    np.testing.assert_array_equal(both.q[keep], first.q[keep])
    np.testing.assert_array_equal(both.iterations[rows], first.iterations[rows] + again.iterations)
    np.testing.assert_array_equal(both.iterations[keep], first.iterations[keep])
    np.testing.assert_allclose(both.seconds[rows], first.seconds[rows] + again.seconds)
    assert both.ipopt_status[2] == again.ipopt_status[0] and both.ipopt_status[0] == first.ipopt_status[0]
    with pytest.raises(ValueError, match="exactly those frames"):
        first.with_rows(rows + 1, again)


def test_a_nan_start_row_falls_back_to_the_warm_start(toy):
    fk, rig, layout, q, x, vis = toy
    prob = IKProblem(q, x, x[:, vis], np.arange(len(q)), 60.0, D)
    assert prob.start_at(0) is None
    starts = np.full_like(q, np.nan)
    with_nan = dataclasses.replace(prob, start_q=starts)
    assert with_nan.start_at(3) is None
    solver = make_solver("frame", fk, layout, rig.joints, rig.visible, PostureWeights.for_rig(rig))
    np.testing.assert_array_equal(solver.reconstruct(with_nan).positions, solver.reconstruct(prob).positions)


def test_the_reanchoring_resolves_the_filled_head_frames_and_brings_them_nearer_the_truth(shared_data, monkeypatch):
    from wasou_ik import steps
    from wasou_ik.evaluation.evaluate import evaluate_pair, prepare_pair
    from wasou_ik.gap_filling import GapLimits
    from wasou_ik.rig import load_rig
    from wasou_ik.take import Take

    reanchor = steps.reanchor
    rig = load_rig()
    suit = steps.load_side(shared_data / "cmu_slowwalk" / "007_04.bvh", rig)
    second = steps.load_side(shared_data / "cmu_slowwalk" / "007_05.bvh", rig)
    pos = np.array(second.positions)
    pos[0:45, second.index("head")] = np.nan
    dropped = Take(joints=second.joints, positions=pos, fps=second.fps, source="dropped", first_frame=1)
    ctx = prepare_pair(suit, dropped, rig, gaps=GapLimits())
    rows = ctx.ik.prior.filled_origin()
    np.testing.assert_array_equal(np.flatnonzero(rows), np.arange(45))
    from wasou_ik.ik.per_frame import FrameSolver

    solved = []
    plain_solve_frame = FrameSolver.solve_frame

    def counted(self, *args, **kwargs):
        solved.append(1)
        return plain_solve_frame(self, *args, **kwargs)

    monkeypatch.setattr(FrameSolver, "solve_frame", counted)
    ev, rec, _ = evaluate_pair(suit, dropped, rig, ctx=ctx)
    assert len(solved) == ctx.ik.targets_mm.shape[0] + 45  # the take once, the filled-head frames again
    monkeypatch.setattr(steps, "reanchor", lambda ik, rec, *a, **k: (ik, rec))
    ev0, rec0, _ = evaluate_pair(suit, dropped, rig, ctx=ctx)
    keep = ~rows
    np.testing.assert_array_equal(rec.positions[keep], rec0.positions[keep])
    np.testing.assert_array_equal(rec.iterations[keep], rec0.iterations[keep])
    assert np.abs(rec.positions[rows] - rec0.positions[rows]).max() > 1.0
    hid = [rig.index(j) for j in rig.hidden]
    err = np.linalg.norm(rec.positions[:, hid] - second.positions[:, hid], axis=2)[rows].mean()
    err0 = np.linalg.norm(rec0.positions[:, hid] - second.positions[:, hid], axis=2)[rows].mean()
    assert err < err0 - 0.2, (err, err0)  # 13.59 -> 13.14 mm on those 45 frames
    assert ev.ik.occluded_mpjpe_mm < ev0.ik.occluded_mpjpe_mm
    assert rec.within_bound().all()
    # trajectory mode re-solves the whole take (its windows couple the frames), from the same prior
    traj0 = evaluate_pair(suit, dropped, rig, ctx=ctx, mode="trajectory")[1]
    monkeypatch.setattr(steps, "reanchor", reanchor)
    traj = evaluate_pair(suit, dropped, rig, ctx=ctx, mode="trajectory")[1]
    assert (traj.iterations >= traj0.iterations).all() and traj.iterations.sum() > traj0.iterations.sum()
    assert np.abs(traj.positions[rows] - traj0.positions[rows]).max() > 1.0
    assert traj.within_bound().all()
