"""The pose model fused into the IK on a real pair: nothing reads the truth, σ reaches the outputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wasou_ik import steps
from wasou_ik.evaluation import evaluate_pair
from wasou_ik.evaluation.evaluate import prepare_pair
from wasou_ik.ik.export import read_npz, write_csv, write_npz
from wasou_ik.io.csv_format import read_csv
from wasou_ik.rig import load_rig

SLOWWALK = ("cmu_slowwalk/007_04.bvh", "cmu_slowwalk/007_05.bvh")


@pytest.fixture(scope="module")
def pair(shared_data):
    rig = load_rig()
    suit = steps.load_side(shared_data / SLOWWALK[0], rig)
    second = steps.load_side(shared_data / SLOWWALK[1], rig).crop(40, 160)
    return rig, suit, second


def test_reconstruction_is_identical_without_the_hidden_truth(pair):
    rig, suit, second = pair
    blind = second.masked(list(rig.hidden))
    assert np.isnan(blind.positions[:, [rig.index(j) for j in rig.hidden]]).all()
    ev, rec, ctx = evaluate_pair(suit, second, rig)
    ctx_blind = prepare_pair(suit, blind, rig)
    rec_blind = steps.solve_ik(ctx_blind.ik)
    np.testing.assert_array_equal(ctx_blind.ik.prior.mean_mm, ctx.ik.prior.mean_mm)
    np.testing.assert_array_equal(rec_blind.positions, rec.positions)
    np.testing.assert_array_equal(rec_blind.sigma_mm, rec.sigma_mm)
    # the fused IK beats the matched pose alone and the pose model alone on this crop
    matched = steps.solve_ik(ctx.ik, prior=False)
    hid = [rig.index(j) for j in rig.hidden]
    err = lambda pos: float(np.nanmean(np.linalg.norm(pos[:, hid] - ctx.truth_mm[:, hid], axis=2)))  # noqa: E731
    assert err(rec.positions) < 0.9 * err(matched.positions)
    assert ev.prior is not None and err(rec.positions) < ev.prior.occluded_mpjpe_mm
    assert ev.ik.within_d_fraction == 1.0
    assert matched.sigma_mm is None
    d = ev.to_dict()
    assert d["prior"]["occluded_mpjpe_mm"] == pytest.approx(ev.prior.occluded_mpjpe_mm)
    assert d["prior"]["ratio_to_copy"] == pytest.approx(ev.prior.occluded_mpjpe_mm / ev.baselines["copy"].occluded_mpjpe_mm)
    json.dumps(d)


def test_sigma_is_zero_on_measured_joints_and_reaches_the_files(pair, tmp_path):
    rig, suit, second = pair
    ctx = prepare_pair(suit, second, rig)
    rec = steps.solve_ik(ctx.ik)
    vis = [rig.index(j) for j in rig.visible]
    hid = [rig.index(j) for j in rig.hidden]
    assert rec.sigma_mm.shape == (rec.n_frames, len(rig.joints))
    assert (rec.sigma_mm[:, vis] == 0).all()
    assert (rec.sigma_mm[:, hid] > 0).all() and np.isfinite(rec.sigma_mm[:, hid]).all()
    # the fused part is below either prior's own σ: the pose model's (σ^pm) and the matched pose's
    # (κ √(misfit² + median misfit²)); the reported σ adds the solution's distance from the pose
    # model's prediction in quadrature
    from wasou_ik.ik.prior_term import PRIOR_TAU, matched_sigma_mm

    pr = ctx.ik.prior
    tau = pr.take_tau(PRIOR_TAU)  # the take's τ = τ_0 / √r (it weighs the solve, not σ)
    assert 1.0 <= pr.disagreement and tau == pytest.approx(PRIOR_TAU / np.sqrt(pr.disagreement))
    fused = pr.fused_sigma_mm()
    assert (fused < pr.sigma_mm).all() and (fused < matched_sigma_mm(pr.misfit_mm)[:, None]).all()
    moved = np.linalg.norm(np.asarray(rec.positions)[:, hid] - pr.mean_mm, axis=2)
    np.testing.assert_allclose(rec.sigma_mm[:, hid], np.sqrt(fused**2 + moved**2), rtol=1e-12)
    assert (rec.sigma_mm[:, hid] >= moved).all()
    back = read_npz(write_npz(rec, tmp_path / "r.npz"))
    np.testing.assert_array_equal(back.sigma_mm, rec.sigma_mm)
    pts = read_csv(write_csv(rec, tmp_path / "r.csv"))
    assert pts.names == rig.joints
    np.testing.assert_allclose(pts.positions, rec.positions, atol=1e-9)
    np.testing.assert_allclose(np.stack([pts.meta["csv_sigma_mm"][j] for j in rig.joints], axis=1), rec.sigma_mm)
