"""The pose-model prior term's weights and σ (wasou_ik.ik.prior_term) on hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.ik.prior_term import (PosePrior, fused_sigma_mm, heading_pair, match_misfit_mm, matched_sigma_mm,
                                    prior_disagreement, prior_inv_scales, prior_residuals, prior_shift_var)


def test_inverse_scales_follow_both_uncertainties():
    mean = np.zeros((3, 2, 3))
    mean[2, 1] = np.nan  # no prediction for one joint of the last frame
    sigma = np.array([[10.0, 20.0], [10.0, 20.0], [10.0, 20.0]])
    misfit = np.array([100.0, 200.0, 400.0])  # median 200
    inv = prior_inv_scales(mean, sigma, misfit, tau=2.0)
    # 1/s = (misfit / median) / (τ σ)
    np.testing.assert_allclose(inv, [[0.5 / 20, 0.5 / 40], [1 / 20, 1 / 40], [2 / 20, 0.0]])
    with pytest.raises(InputError, match="prior_tau"):
        prior_inv_scales(mean, sigma, misfit, tau=0.0)


def test_fused_sigma_is_the_product_of_gaussians():
    sigma = np.array([[30.0, np.nan], [30.0, 30.0], [30.0, 30.0]])
    misfit = np.array([30.0, 40.0, 96.0])  # the take's median misfit 40
    # the matched pose's σ: κ √(misfit² + 40²) = 0.8 × 50 / 56.57 / 104 = 40 / 45.25 / 83.2 mm
    np.testing.assert_allclose(matched_sigma_mm(misfit, 0.8), [40.0, 0.8 * 40.0 * np.sqrt(2.0), 83.2])
    out = fused_sigma_mm(sigma, misfit, kappa=0.8, tau=1.0)
    # 1/√(1/30² + 1/40²) = 24; no pose model: the matched pose's 40; 1/√(1/30² + 1/83.2²) = 28.22
    np.testing.assert_allclose(out[0], [24.0, 40.0])
    assert out[2, 0] == pytest.approx(28.2214, abs=1e-4)
    # the pose model as the objective weighs it, τ σ^pm = 45: 1/√(1/45² + 1/83.2²) = 39.58
    assert fused_sigma_mm(sigma, misfit, kappa=0.8, tau=1.5)[2, 1] == pytest.approx(39.5814, abs=1e-4)
    # a frame that fits well is not certain: with the take's median in quadrature its σ stays
    # above κ × its own misfit (0.8 × 30 = 24 mm), at 40
    assert matched_sigma_mm(np.array([30.0, 40.0, 96.0]), 0.8)[0] > 0.8 * 30.0 + 15.0


def test_disagreement_sets_the_takes_tau():
    # two frames, two hidden joints: the pose model's mean 30 / 40 / 50 / 120 mm from the reference
    mean = np.zeros((2, 2, 3))
    ref = np.zeros((2, 2, 3))
    ref[0, 0, 0], ref[0, 1, 1], ref[1, 0, 2], ref[1, 1] = 30.0, 40.0, 50.0, [np.nan, 0.0, 0.0]
    sigma = np.full((2, 2), 10.0)
    # ratios 3 and 4 (frame 0), 5 (frame 1, joint 0); the missing reference sample is left out
    assert prior_disagreement(mean, sigma, ref) == pytest.approx(4.0)
    # priors closer than the pose model's σ explains: r = 1, no change of τ
    assert prior_disagreement(mean, sigma, ref / 100.0) == 1.0
    assert prior_disagreement(mean, np.full((2, 2), np.nan), ref) == 1.0
    misfit = np.array([100.0, 100.0])
    prior = PosePrior(model=None, mean_mm=mean, sigma_mm=sigma, misfit_mm=misfit, disagreement=4.0)
    assert prior.take_tau(4.5) == pytest.approx(2.25)  # τ_0 / √r
    np.testing.assert_allclose(prior.inv_scales(4.5), prior_inv_scales(mean, sigma, misfit, tau=2.25))
    # the output σ fuses the two priors' own σ: the take's τ weighs the solve, not the uncertainty
    np.testing.assert_allclose(prior.fused_sigma_mm(0.4), fused_sigma_mm(sigma, misfit, 0.4, 1.0))
    np.testing.assert_allclose(prior.fused_sigma_mm(0.4), 1.0 / np.sqrt(1 / 10.0**2 + 1 / (0.4 * 100 * np.sqrt(2)) ** 2))
    np.testing.assert_allclose(prior.inv_scales(4.5), 1.0 / 22.5)  # misfit at its median: 1/(τ σ)
    # the reported σ adds the solution's distance from the pose model's prediction in quadrature
    solved = mean.copy()
    solved[0, 0] += [3.0, 4.0, 0.0]  # 5 mm from the prediction
    out = prior.output_sigma_mm(solved, 0.4)
    base = prior.fused_sigma_mm(0.4)
    assert out[0, 0] == pytest.approx(np.hypot(base[0, 0], 5.0))
    np.testing.assert_allclose(out[[0, 1, 1], [1, 0, 1]], base[[0, 1, 1], [1, 0, 1]])  # on the prediction: fused
    solved[1, 1] = np.nan  # no solution there: the fused σ stays
    assert prior.output_sigma_mm(solved, 0.4)[1, 1] == pytest.approx(base[1, 1])


def test_misfit_and_heading_pair():
    ref = np.zeros((2, 4, 3))
    tg = np.zeros((2, 3, 3))
    tg[0, 1] = [3.0, 4.0, 0.0]  # 5 mm off
    tg[1, 2] = [0.0, 0.0, np.nan]
    mis = match_misfit_mm(ref, tg, [0, 1, 2], 0)  # column 0 is the reference joint: left out
    np.testing.assert_allclose(mis, [2.5, 0.0])
    assert heading_pair(("hip", "left_pelvis", "right_pelvis"), ("hip", "left_pelvis", "right_pelvis"),
                        ("right_pelvis", "left_pelvis", "lower_spine")) == ("left_pelvis", "right_pelvis")
    assert heading_pair(("hip", "spine"), ("spine",), ("spine",)) is None
    assert heading_pair(("Hips", "LeftUpLeg", "RightUpLeg"), ("LeftUpLeg", "RightUpLeg"),
                        ("LeftUpLeg", "RightUpLeg", "Spine")) == ("LeftUpLeg", "RightUpLeg")


def test_coco_keypoint_scores_from_sigma():
    from wasou_ik.camera.coco import KeypointLabels, coco_dataset, keypoint_scores

    np.testing.assert_allclose(keypoint_scores(np.array([0.0, 100.0, np.nan])), [1.0, np.exp(-0.5), 0.0])
    labels = KeypointLabels(np.array([0]), np.array([0]), ("a", "b", "c"),
                            np.array([[[10.0, 10.0], [20.0, 30.0], [np.nan, np.nan]]]), np.array([[2, 1, 0]]))
    ds = coco_dataset(labels, [(0, 1)], (64, 48), sigma_mm=np.array([[0.0, 50.0, 80.0]]))
    ann = ds["annotations"][0]
    np.testing.assert_allclose(ann["keypoint_scores"], [1.0, np.exp(-0.125), 0.0])  # unlabelled joint: 0
    assert ann["keypoint_sigma_mm"] == [0.0, 50.0, None]
    assert "keypoint_scores" not in coco_dataset(labels, [(0, 1)], (64, 48))["annotations"][0]


def _residuals(x, mu, inv_s, gamma):
    import casadi as ca

    xs, ms, ss, gs = ca.SX.sym("x", 3, x.shape[1]), ca.SX.sym("m", 3, x.shape[1]), ca.SX.sym("s", x.shape[1]), ca.SX.sym("g")
    f = ca.Function("r", [xs, ms, ss, gs], [prior_residuals(xs, ms, ss, gs)])
    return np.array(f(x, mu, inv_s, gamma)).ravel()


def test_prior_residuals_let_the_means_share_one_offset():
    """Two joints both 10 mm off along x (s = 10 mm), a common offset of σ_t = 10 mm: minimised
    over it, Q = Σ w‖d − t‖² + ‖t‖²/γ = W‖d̄‖² / (1 + Wγ) = 0.02 · 100 / 3 = 2/3 (t* = 6.67 mm),
    against 2 without it, each residual (d − α d̄)/s = 1/√3 (α = 1 − 1/√3); γ = 0 gives the plain
    residuals bit for bit."""
    x = np.array([[10.0, 10.0], [0.0, 0.0], [0.0, 0.0]])
    mu = np.zeros((3, 2))
    inv_s = np.array([0.1, 0.1])
    np.testing.assert_array_equal(_residuals(x, mu, inv_s, 0.0), [1.0, 0, 0, 1.0, 0, 0])
    r = _residuals(x, mu, inv_s, 100.0)
    assert float(r @ r) == pytest.approx(2.0 / 3.0)
    np.testing.assert_allclose(r, [1 / np.sqrt(3), 0, 0, 1 / np.sqrt(3), 0, 0])
    # one joint off along x, the other along y, unequal weights: the brute-force minimum over t agrees
    x2 = np.array([[10.0, 0.0], [0.0, 5.0], [0.0, 0.0]])
    w, gamma = np.array([0.01, 0.04]), 25.0
    t = np.linalg.solve((w.sum() + 1 / gamma) * np.eye(3), x2 @ w)
    q = float(np.sum(w * np.sum((x2 - t[:, None]) ** 2, axis=0)) + t @ t / gamma)
    r2 = _residuals(x2, mu, np.sqrt(w), gamma)
    assert float(r2 @ r2) == pytest.approx(q)
    assert q == pytest.approx(1.0 + 1.0 - (0.01 * 10.0) ** 2 / 0.05 * 1.25 / 2.25 - (0.04 * 5.0) ** 2 / 0.05 * 1.25 / 2.25)


def test_shift_variance_is_scaled_like_the_prior():
    # γ = v (τ · median misfit / misfit)²; 0 where the origin is measured or unknown
    v = np.array([100.0, 100.0, 0.0, np.nan])
    mis = np.array([50.0, 100.0, 100.0, 100.0])  # median 100
    np.testing.assert_allclose(prior_shift_var(v, mis, tau=2.0), [1600.0, 400.0, 0.0, 0.0])
    prior = PosePrior(model=None, mean_mm=np.zeros((4, 1, 3)), sigma_mm=np.ones((4, 1)), misfit_mm=mis,
                      disagreement=4.0, origin_var_mm2=v)
    np.testing.assert_allclose(prior.shift_vars(4.0), prior_shift_var(v, mis, tau=2.0))  # τ = τ_0 / √r
    assert PosePrior(model=None, mean_mm=np.zeros((4, 1, 3)), sigma_mm=np.ones((4, 1)),
                     misfit_mm=mis).shift_vars() is None


def test_reanchored_prior_is_predicted_from_the_iks_head_on_filled_head_frames_only():
    """Known answers on the linear synthetic actor of test_ik_pose_model (hidden joints exactly
    linear in the body frame): the head filled 80 mm off on frames 10-29 with σ 5 mm; re-anchored
    at the true head those frames' hidden joints are the truth within the input σ (the relation is
    exact), at the fill itself the prior is unchanged to the bit (a fixed point), every frame with a
    measured head keeps its prediction to the bit, and a take without a filled head is returned as is."""
    from test_ik_pose_model import HIDDEN, JOINTS, VISIBLE, _actor, _relation
    from wasou_ik.ik.pose_model import PoseModelSettings, fit_pose_model
    from wasou_ik.ik.prior_term import model_inputs

    rng = np.random.default_rng(8)
    a, b = _relation(rng)
    model = fit_pose_model(_actor(3000, rng, a, b), 60.0, JOINTS, VISIBLE, "head",
                           PoseModelSettings(ridges=(1e-6,), lag_sets=((),)))
    test = _actor(40, rng, a, b)
    head = JOINTS.index("head")
    filled = np.array(test)
    filled[10:30, head] += np.array([40.0, -40.0, 56.6])
    sigma_in = np.zeros((len(test), len(VISIBLE)))
    sigma_in[10:30, VISIBLE.index("head")] = 5.0
    pred = model.predict(filled, 60.0, sigma_in)
    inputs = model_inputs(filled, JOINTS, model.hidden)
    assert np.isnan(inputs[:, [JOINTS.index(h) for h in HIDDEN]]).all()  # the prior keeps no hidden joint
    prior = PosePrior(model=model, mean_mm=pred.mean_mm, sigma_mm=pred.sigma_mm, misfit_mm=np.ones(len(test)),
                      origin_var_mm2=pred.origin_var_mm2, inputs_mm=inputs, fps=60.0, input_sigma_mm=sigma_in)
    np.testing.assert_array_equal(prior.filled_origin(), np.isin(np.arange(len(test)) // 10, (1, 2)))
    truth = test[:, [JOINTS.index(h) for h in HIDDEN]]
    before = np.linalg.norm(prior.mean_mm - truth, axis=2)
    assert before[10:30].mean() > 40.0  # the filled head carries the hidden joints with it
    again = prior.reanchored(test[:, head])
    after = np.linalg.norm(again.mean_mm - truth, axis=2)
    assert after[10:30].max() < 5.0 and after[10:30].mean() < 1.0  # within the input σ of the truth
    keep = np.r_[0:10, 30:40]
    np.testing.assert_array_equal(again.mean_mm[keep], prior.mean_mm[keep])
    np.testing.assert_array_equal(again.sigma_mm[keep], prior.sigma_mm[keep])
    assert again.disagreement == prior.disagreement
    np.testing.assert_array_equal(again.misfit_mm, prior.misfit_mm)
    same = prior.reanchored(filled[:, head])
    np.testing.assert_array_equal(same.mean_mm, prior.mean_mm)
    np.testing.assert_array_equal(same.origin_var_mm2, prior.origin_var_mm2)
    measured = PosePrior(model=model, mean_mm=pred.mean_mm, sigma_mm=pred.sigma_mm, misfit_mm=np.ones(len(test)),
                         inputs_mm=test, fps=60.0, input_sigma_mm=np.zeros_like(sigma_in))
    assert not measured.filled_origin().any() and measured.reanchored(test[:, head]) is measured
    bare = PosePrior(model=model, mean_mm=pred.mean_mm, sigma_mm=pred.sigma_mm, misfit_mm=np.ones(len(test)))
    assert bare.reanchored(test[:, head]) is bare  # inputs not kept: nothing to re-predict
