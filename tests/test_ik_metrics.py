"""Error figures against hand-computed answers."""

import numpy as np

from wasou_ik.evaluation.baselines import sample_indices
from wasou_ik.evaluation.metrics import figures, jitter_mm

JOINTS = ("a", "b", "c")


def test_figures_known_shift():
    truth = np.zeros((4, 3, 3))
    pred = truth.copy()
    pred[:, 1] += [3.0, 4.0, 0.0]  # hidden b: 5 mm off
    pred[:, 2] += [0.0, 0.0, 12.0]  # hidden c: 12 mm off
    pred[2, 2] = np.nan  # one missing prediction is left out, not counted as 0
    vis_err = np.array([[1.0], [2.0], [6.0], [np.nan]])
    f = figures(pred, truth, JOINTS, ("b", "c"), ("a",), 5.0, vis_err, infeasible_frames=1)
    assert f.per_joint_mm == {"b": 5.0, "c": 12.0}
    assert np.isclose(f.occluded_mpjpe_mm, (4 * 5.0 + 3 * 12.0) / 7)
    assert f.visible_max_mm == 6.0
    assert np.isclose(f.within_d_fraction, 2 / 3)  # frame 3 has no visible joint: not counted
    assert f.frames == 4 and f.infeasible_frames == 1


def test_jitter_of_constant_acceleration():
    t = np.arange(10.0)
    pos = np.zeros((10, 2, 3))
    pos[:, 0, 0] = 0.5 * 3.0 * t**2  # acceleration 3 mm/frame² on one joint, 0 on the other
    assert np.isclose(jitter_mm(pos), 1.5)


def test_sample_indices():
    assert sample_indices(10, 3).tolist() == [0, 4, 9]  # round(4.5) = 4 (banker's rounding)
    assert sample_indices(4, 10).tolist() == [0, 1, 2, 3]
    assert sample_indices(5, 0).size == 0


def test_occluded_mpjpe_is_the_mean_over_samples_not_of_joint_means():
    """The one MPJPE (evaluate, run's summary.json, the README): a joint seen in fewer frames
    weighs by its samples. Joint b 5 mm off in 4 frames, c 40 mm off in the 1 frame it is seen:
    (4·5 + 40) / 5 = 12 mm, where the mean of the per-joint means would say 22.5 mm."""
    from wasou_ik.evaluation.metrics import occluded_mpjpe, per_joint_mm

    truth = np.zeros((4, 3, 3))
    truth[1:, 2] = np.nan
    pred = truth.copy()
    pred[:, 1] += [3.0, 4.0, 0.0]
    pred[0, 2] += [0.0, 0.0, 40.0]
    assert occluded_mpjpe(pred, truth, JOINTS, ("b", "c")) == 12.0
    assert per_joint_mm(pred, truth, JOINTS, ("b", "c")) == {"b": 5.0, "c": 40.0}
    assert figures(pred, truth, JOINTS, ("b", "c"), ("a",), 5.0).occluded_mpjpe_mm == 12.0
