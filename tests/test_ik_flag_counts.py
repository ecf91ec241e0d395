"""The two frame counts of a reconstruction: frames the IK flags, frames with a doubtful reference."""

import numpy as np

from wasou_ik.ik.result import (DOUBTFUL_REFERENCE, FILLED, INFEASIBLE, NO_TARGETS, OK, PARTIAL, SOLVER_FAILED,
                                Reconstruction)
from wasou_ik.steps import mark_doubtful


def _rec(status, err):
    n = len(status)
    return Reconstruction(joints=("a", "b"), positions=np.zeros((n, 2, 3)), frames=np.arange(n), fps=60.0,
                          q=np.zeros((n, 7)), status=np.asarray(status), visible_joints=("a", "b"),
                          visible_error_mm=np.asarray(err, float), d_mm=5.0)


def test_ik_flags_and_doubtful_references_are_counted_apart():
    nan = np.nan
    err = [[1, 1], [1, nan], [9, 1], [nan, nan], [1, 1], [1, 1], [20, 1]]
    rec = _rec([OK, PARTIAL, INFEASIBLE, NO_TARGETS, FILLED, OK, SOLVER_FAILED], err)
    # the matching flags frames 0 (ok), 1 (partial), 2 (infeasible) and 4 (filled)
    out = mark_doubtful(rec, np.array([1, 1, 1, 0, 1, 0, 0], bool))
    assert out.status.tolist() == [DOUBTFUL_REFERENCE, DOUBTFUL_REFERENCE, INFEASIBLE, NO_TARGETS,
                                   DOUBTFUL_REFERENCE, OK, SOLVER_FAILED]
    # the partial frame stays an IK flag after its status became doubtful_ref
    assert out.ik_flagged.tolist() == [False, True, True, True, False, False, True]
    assert out.match_doubtful.tolist() == [True, True, False, False, True, False, False]
    assert int(out.flagged.sum()) == 6
