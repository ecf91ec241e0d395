"""The per-frame IK on a frame of a shared pair that once hit IPOPT's iteration limit (skipped
without ``../shared/data``)."""

import numpy as np

from wasou_ik.ik.result import OK, within_d


def test_sword_frame_210_converges_in_one_ipopt_solve(shared_data):
    """Sword pair frame 210 (its reference's angles jump by up to 2.0 rad): with the bound in mm²
    IPOPT stalled 300 iterations in inertia corrections before a retry from the reference solved it
    (302 iterations in all); with the bound in σ² units (ik/problem.py) one solve takes 16."""
    from wasou_ik import steps
    from wasou_ik.evaluation import prepare_pair
    from wasou_ik.ik.per_frame import FrameSolver
    from wasou_ik.io import load_take
    from wasou_ik.rig import load_rig

    rig = load_rig()
    suit = load_take(shared_data / "cmu_sword/002_08.bvh", rig=rig)
    second = load_take(shared_data / "cmu_sword/002_09.bvh", rig=rig)
    ctx = prepare_pair(suit, second, rig)
    problem = steps.ik_problem(ctx.ik, prior=True)
    solver = FrameSolver(ctx.fk, ctx.layout, rig.joints, rig.visible, steps.posture_weights(rig))
    frames = solver.frames(problem.subset(np.arange(211)))
    sols = [next(frames) for _ in range(211)]
    r = sols[210]
    assert r.status == OK and r.ipopt_status == "Solve_Succeeded"
    assert r.iterations <= 30
    assert within_d(r.error_mm, problem.d_mm)
    assert max(s.iterations for s in sols) <= 30
