"""The matching's alignment, flags and oracle reach the IK, ``evaluate --json`` and ``summary.json``.

Real pair ``cmu_slowwalk 007_04 -> 007_05`` (the shortest of the five). Known answers: turning the
second take by 90° about the vertical must be found by the matching (the untouched pair's yaw
plus 90°) and must not change the reconstruction, since the reference pose is turned with it;
the oracle agrees with the matching on this pair (median 4 frames, none 0.5 s off; bench_matching).
"""

import numpy as np
import pytest

from matching.alignment import turn
from wasou_ik.evaluation.evaluate import evaluate_pair
from wasou_ik.ik.result import DOUBTFUL_REFERENCE, OK, PARTIAL, STATUS_LEGEND
from wasou_ik.io import load_take
from wasou_ik.rig import load_rig
from wasou_ik.steps import mark_doubtful


@pytest.fixture(scope="module")
def pair(shared_data):
    rig = load_rig()
    suit = load_take(shared_data / "cmu_slowwalk" / "007_04.bvh", rig=rig).with_up_axis("z")
    second = load_take(shared_data / "cmu_slowwalk" / "007_05.bvh", rig=rig).with_up_axis("z")
    return rig, suit, second


def test_turned_second_take_is_found_and_reconstructed_alike(pair):
    from dataclasses import replace

    rig, suit, second = pair
    ev, rec, ctx = evaluate_pair(suit, second, rig)
    turned = replace(second, positions=turn(second.positions, 90.0) + np.array([400.0, -900.0, 0.0]))
    ev_t, rec_t, ctx_t = evaluate_pair(suit, turned, rig)
    y0, y1 = ctx.correspondence.yaw_deg, ctx_t.correspondence.yaw_deg
    assert abs((y1 - y0 - 90.0 + 180) % 360 - 180) < 1.0
    assert ev_t.ik.occluded_mpjpe_mm == pytest.approx(ev.ik.occluded_mpjpe_mm, rel=0.05)
    d = ev.to_dict()
    # slope-constrained oracle (session 6): median 4.4, p95 14.8 frames (unconstrained: 3.3 / 5.9)
    assert d["match_oracle"]["median_frames"] <= 6.0 and d["match_oracle"]["p95_frames"] <= 20.0
    assert d["match_oracle"]["far_fraction"] == 0.0
    assert set(d["match_flags"]) == {"count", "ranges", "by_kind"}
    flagged = ctx.correspondence.flagged(second.frames)
    assert d["match_flags"]["count"] == int(flagged.sum())
    # flagged frames solved within d carry the doubtful status; the others never do
    assert not np.isin(rec.status[flagged], (OK, PARTIAL)).any()
    assert not (rec.status[~flagged] == DOUBTFUL_REFERENCE).any()
    assert d["status_counts"].get("doubtful_ref", 0) == int((rec.status == DOUBTFUL_REFERENCE).sum())


def test_mark_doubtful_keeps_worse_statuses(pair):
    from dataclasses import replace

    from wasou_ik.ik.result import INFEASIBLE, NO_TARGETS

    rig, suit, second = pair
    _, rec, _ = evaluate_pair(suit.crop(0, 60), second.crop(0, 60), rig)
    status = np.zeros(rec.n_frames, int)
    status[:5] = [OK, PARTIAL, INFEASIBLE, NO_TARGETS, OK]
    doubtful = np.zeros(rec.n_frames, bool)
    doubtful[:4] = True
    out = mark_doubtful(replace(rec, status=status), doubtful)
    assert out.status[:5].tolist() == [DOUBTFUL_REFERENCE, DOUBTFUL_REFERENCE, INFEASIBLE, NO_TARGETS, OK]
    assert (out.status[5:] == OK).all() and out.flagged[:4].all()
    assert STATUS_LEGEND[DOUBTFUL_REFERENCE] == "doubtful_ref"
