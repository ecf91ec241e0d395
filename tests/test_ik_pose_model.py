"""The pose model (wasou_ik.ik.pose_model) against relations known by construction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wasou_ik.errors import InputError
from matching.body_frame import from_body, heading_rotations, to_body
from wasou_ik.ik.pose_model import PoseModelSettings, fit_pose_model

JOINTS = ("hip", "knee_l", "head", "left_wrist", "right_wrist", "left_ankle", "right_ankle", "elbow_r")
VISIBLE = ("head", "left_wrist", "right_wrist", "left_ankle", "right_ankle")
HIDDEN = ("hip", "knee_l", "elbow_r")


def _actor(n: int, rng: np.random.Generator, a: np.ndarray, b: np.ndarray, noise_mm: float = 0.0,
           bend: float = 0.0, wrist_lift_mm: float = 0.0):
    """A synthetic actor whose hidden joints are ``y = A φ + b`` in the body frame (+ noise).

    The visible body-frame coordinates are drawn so that the left-right sum has no forward
    component: the heading computed from the data is then exactly the yaw ``ψ`` used to place the
    body in the world, so the relation holds in the frame the model builds.
    """
    lw = np.stack([rng.normal(250, 60, n), rng.normal(0, 150, n), rng.normal(-600, 120, n) + wrist_lift_mm], 1)
    rw = np.stack([rng.normal(-250, 60, n), rng.normal(0, 150, n), rng.normal(-600, 120, n)], 1)
    la = np.stack([rng.normal(120, 30, n), rng.normal(0, 200, n), rng.normal(-1550, 40, n)], 1)
    ra = np.stack([rng.normal(-120, 30, n), np.zeros(n), rng.normal(-1550, 40, n)], 1)
    ra[:, 1] = la[:, 1] + lw[:, 1] - rw[:, 1]  # Σ (left − right) has y = 0: heading along x
    head_z = rng.normal(1650, 30, n)
    phi = np.concatenate([lw, rw, la, ra, head_z[:, None]], axis=1)  # (n, 13)
    y = phi @ a + b + noise_mm * rng.standard_normal((n, 9))
    y += bend * ((lw[:, 2:3] + 600.0) / 120.0) ** 2  # a curved relation: linear only near the training poses
    psi = rng.uniform(-np.pi, np.pi, n)
    c, s = np.cos(psi), np.sin(psi)
    rot = np.zeros((n, 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    head = np.stack([rng.uniform(-2000, 2000, n), rng.uniform(-2000, 2000, n), head_z], 1)
    body = {"left_wrist": lw, "right_wrist": rw, "left_ankle": la, "right_ankle": ra,
            "hip": y[:, 0:3], "knee_l": y[:, 3:6], "elbow_r": y[:, 6:9]}
    pos = np.zeros((n, len(JOINTS), 3))
    pos[:, JOINTS.index("head")] = head
    for name, x in body.items():
        pos[:, JOINTS.index(name)] = from_body(x[:, None, :], head, rot)[:, 0]
    return pos


def _relation(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    a = 0.3 * rng.standard_normal((13, 9))
    b = rng.normal(0, 200, 9)
    return a, b


def test_body_frame_round_trip_and_heading():
    rng = np.random.default_rng(0)
    head = rng.normal(0, 500, (4, 3))
    left = head[:, None, :] + np.array([[[0.0, 300, -900]]])   # left is +y: heading x̂ = +y
    right = head[:, None, :] + np.array([[[0.0, -300, -900]]])
    rot = heading_rotations(head, left, right)
    np.testing.assert_allclose(rot[:, :, 0], np.tile([0.0, 1, 0], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(rot[:, :, 1], np.tile([-1.0, 0, 0], (4, 1)), atol=1e-12)  # forward = z × x
    pts = rng.normal(0, 500, (4, 6, 3))
    np.testing.assert_allclose(from_body(to_body(pts, head, rot), head, rot), pts, atol=1e-9)
    left[1] = np.nan
    assert np.isnan(heading_rotations(head, left, right)[1]).all()


def test_recovers_a_known_linear_relation_exactly():
    rng = np.random.default_rng(1)
    a, b = _relation(rng)
    train = _actor(600, rng, a, b)
    test = _actor(300, rng, a, b)
    model = fit_pose_model(train, 60.0, JOINTS, VISIBLE, "head", PoseModelSettings(lag_sets=((),)))
    pred = model.predict(test, 60.0)
    truth = test[:, [JOINTS.index(h) for h in model.hidden]]
    err = np.linalg.norm(pred.mean_mm - truth, axis=2)
    # noise-free relation, other headings and places: recovered up to the ridge shrinkage
    assert model.hidden == HIDDEN
    assert err.max() < 2.0, err.max()
    assert model.ridge == min(PoseModelSettings().ridges)


def test_sigma_is_the_noise_of_the_relation():
    rng = np.random.default_rng(2)
    a, b = _relation(rng)
    noise = 6.0  # mm per axis: RMS 3-D error 6 √3 = 10.4 mm
    model = fit_pose_model(_actor(1500, rng, a, b, noise), 60.0, JOINTS, VISIBLE, "head",
                           PoseModelSettings(lag_sets=((),)))
    np.testing.assert_allclose(model.sigma_mm, noise * np.sqrt(3), rtol=0.08)
    test = _actor(1000, rng, a, b, noise)
    pred = model.predict(test, 60.0)
    err = np.linalg.norm(pred.mean_mm - test[:, [JOINTS.index(h) for h in HIDDEN]], axis=2)
    # 3-D Gaussian error, σ = RMS: P(‖e‖ < 2σ) = P(χ₃ < 2√3) = 0.992
    assert 0.975 < np.mean(err < 2 * pred.sigma_mm) <= 1.0
    np.testing.assert_allclose(np.sqrt(np.mean(err**2, axis=0)), noise * np.sqrt(3), rtol=0.1)


def test_a_short_suit_take_keeps_the_lag_sets_it_can_afford():
    """150 frames: enough for the 13 features without lags (8 per feature: 104), not for the lagged
    set's 28 (224); the model is learned without lags instead of not at all (a 3-s suit take at 60 fps
    lost its pose model before), and a take too short for every set names each one's need."""
    rng = np.random.default_rng(11)
    a, b = _relation(rng)
    model = fit_pose_model(_actor(150, rng, a, b), 60.0, JOINTS, VISIBLE, "head")
    assert model.features.lags_s == ()
    assert {c.lags_s for c in model.cv} == {()}  # the lagged set was not scored
    test = _actor(200, rng, a, b)
    err = np.linalg.norm(model.predict(test, 60.0).mean_mm - test[:, [JOINTS.index(h) for h in HIDDEN]], axis=2)
    assert err.max() < 2.0, err.max()
    with pytest.raises(InputError, match=r"too few complete frames to learn the pose model from \(lags \(\): 90 "
                                         r"complete frames for 13 features, at least 104 needed; lags \(0\.1,\): 90 "
                                         r"complete frames for 28 features, at least 224 needed\)"):
        fit_pose_model(_actor(90, rng, a, b), 60.0, JOINTS, VISIBLE, "head")


def test_prediction_ignores_hidden_joints_and_follows_the_body():
    rng = np.random.default_rng(3)
    a, b = _relation(rng)
    model = fit_pose_model(_actor(500, rng, a, b, 3.0), 60.0, JOINTS, VISIBLE, "head")
    test = _actor(100, rng, a, b)
    masked = test.copy()
    masked[:, [JOINTS.index(h) for h in HIDDEN]] = np.nan
    p1, p2 = model.predict(test, 60.0), model.predict(masked, 60.0)
    np.testing.assert_array_equal(p1.mean_mm, p2.mean_mm)
    np.testing.assert_array_equal(p1.sigma_mm, p2.sigma_mm)
    # a rigid turn and shift of the whole take about the vertical turns and shifts the prediction
    c, s = np.cos(0.7), np.sin(0.7)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    moved = test @ rz.T + np.array([300.0, -800.0, 0.0])
    p3 = model.predict(moved, 60.0)
    np.testing.assert_allclose(p3.mean_mm, p1.mean_mm @ rz.T + np.array([300.0, -800.0, 0.0]), atol=1e-6)
    np.testing.assert_allclose(p3.sigma_mm, p1.sigma_mm, rtol=1e-9)
    # a missing visible joint gives NaN for that frame, not a guess
    masked[5, JOINTS.index("left_wrist")] = np.nan
    p4 = model.predict(masked, 60.0)
    assert np.isnan(p4.mean_mm[5]).all() and np.isnan(p4.sigma_mm[5]).all()
    assert np.isfinite(p4.mean_mm[4]).all()


def test_novel_poses_get_a_larger_sigma():
    rng = np.random.default_rng(4)
    a, b = _relation(rng)
    # a curved relation: the linear model's error grows away from the training poses, and so must σ
    train = _actor(800, rng, a, b, 3.0, bend=20.0)
    model = fit_pose_model(train, 60.0, JOINTS, VISIBLE, "head", PoseModelSettings(lag_sets=((),)))
    assert model.novelty_fit[1] > 0
    near, far = _actor(200, rng, a, b, bend=20.0), _actor(200, rng, a, b, bend=20.0, wrist_lift_mm=500.0)
    p_near, p_far = model.predict(near, 60.0), model.predict(far, 60.0)
    e_far = np.linalg.norm(p_far.mean_mm - far[:, [JOINTS.index(h) for h in HIDDEN]], axis=2)
    # (in 13 feature dimensions one far coordinate moves the k-NN distance less than the error: σ
    # grows, but by less than the error does)
    assert np.median(p_far.sigma_mm) > 1.4 * np.median(p_near.sigma_mm)
    assert np.median(e_far) > 2.0 * np.median(model.sigma_mm)  # the far poses really are worse


def test_bad_inputs_name_the_problem():
    rng = np.random.default_rng(5)
    a, b = _relation(rng)
    pos = _actor(40, rng, a, b)
    with pytest.raises(InputError, match="complete frames"):
        fit_pose_model(pos[:20], 60.0, JOINTS, VISIBLE, "head")
    with pytest.raises(InputError, match="left/right"):
        fit_pose_model(pos, 60.0, JOINTS, ("head", "left_wrist"), "head")
    model = fit_pose_model(_actor(300, rng, a, b), 60.0, JOINTS, VISIBLE, "head")
    with pytest.raises(InputError, match="positions"):
        model.predict(pos[:, :3], 60.0)


def test_heading_stage_learns_the_pelvis_yaw():
    """Hidden joints fixed in a pelvis frame that turns against the visible-joint frame with the feet."""
    rng = np.random.default_rng(6)
    joints = ("left_pelvis", "right_pelvis", "knee_l", "head", "left_wrist", "right_wrist", "left_ankle", "right_ankle")

    def take(n):
        pos = _actor(n, rng, np.zeros((13, 9)), np.zeros(9))
        head = pos[:, JOINTS.index("head")]
        left = pos[:, [JOINTS.index("left_wrist"), JOINTS.index("left_ankle")]]
        right = pos[:, [JOINTS.index("right_wrist"), JOINTS.index("right_ankle")]]
        rot0 = heading_rotations(head, left, right)
        foot = to_body(pos[:, [JOINTS.index("left_ankle")]], head, rot0)[:, 0]
        delta = foot[:, 1] / 400.0  # the pelvis turns with the left foot's stride (±0.5 rad)
        c, s = np.cos(delta), np.sin(delta)
        rz = np.zeros((n, 3, 3))
        rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s, s, c, 1.0
        rot = rot0 @ rz
        body = np.array([[110.0, 0, -700], [-110.0, 0, -700], [100.0, 80, -1150]])
        out = np.zeros((n, len(joints), 3))
        for name in ("head", "left_wrist", "right_wrist", "left_ankle", "right_ankle"):
            out[:, joints.index(name)] = pos[:, JOINTS.index(name)]
        out[:, :3] = from_body(np.broadcast_to(body, (n, 3, 3)), head, rot)
        return out

    train, test = take(800), take(300)
    st = PoseModelSettings(lag_sets=((),))
    plain = fit_pose_model(train, 60.0, joints, VISIBLE, "head", st)
    turned = fit_pose_model(train, 60.0, joints, VISIBLE, "head", st, heading_joints=("left_pelvis", "right_pelvis"))
    truth = test[:, :3]
    e_plain = np.linalg.norm(plain.predict(test, 60.0).mean_mm - truth, axis=2).mean()
    e_turned = np.linalg.norm(turned.predict(test, 60.0).mean_mm - truth, axis=2).mean()
    assert e_turned < 0.3 * e_plain, (e_turned, e_plain)
    assert e_turned < 10.0


def _analytic_head_posterior(model, test: np.ndarray, filled_head: np.ndarray, sigma_mm: float,
                             covariance: bool = False):
    """Second implementation, for the synthetic actor of :func:`_actor` (independent Gaussian body
    coordinates, one linear constraint): the hidden joints given limbs measured exactly and a head
    known only as ``filled_head = head + ε``, ``ε ~ N(0, σ²/3 I)``, by Gaussian conditioning on
    the joint covariance of (φ, ε) written out by hand, and the learned relation's own weights
    (``covariance``: ε's posterior covariance ``S − S Hᵀ (C_φ + H S Hᵀ)⁺ H S`` instead, body frame)."""
    n = len(test)
    # φ = (lw, rw, la, ra, head_z) body coordinates; their prior means and covariance (see _actor)
    mean = np.array([250, 0, -600, -250, 0, -600, 120, 0, -1550, -120, 0, -1550, 1650.0])
    sd = np.array([60, 150, 120, 60, 150, 120, 30, 200, 40, 30, 0, 40, 30.0])
    t = np.eye(13)
    t[10] = 0.0
    t[10, [7, 1, 4]] = [1.0, 1.0, -1.0]  # ra_y = la_y + lw_y − rw_y
    cov_phi = t @ np.diag(sd**2) @ t.T
    h = np.zeros((13, 3))  # φ_obs = φ + H ε_b: the limbs seen from a head moved by ε, head_z moved by ε_z
    for k in range(4):
        h[3 * k:3 * k + 3] = -np.eye(3)
    h[12, 2] = 1.0
    s_eps = sigma_mm**2 / 3.0 * np.eye(3)
    head_col = JOINTS.index("head")
    obs = np.array(test)
    obs[:, head_col] = filled_head
    obs[:, [JOINTS.index(j) for j in HIDDEN]] = np.nan
    head, rot = model.features.frame(obs)
    phi_obs = model.features.compute(obs, 60.0, head, rot)
    cov_obs = cov_phi + h @ s_eps @ h.T
    if covariance:
        return s_eps - s_eps @ h.T @ np.linalg.pinv(cov_obs) @ h @ s_eps
    # cov_obs is singular (ra_y is a combination of three other coordinates, observed or not): its null
    # vector v has Hᵀv = 0, so every least-squares solution gives the same ε (solve() raised
    # "Singular matrix" or not depending on rounding)
    eps = (s_eps @ h.T @ np.linalg.lstsq(cov_obs, (phi_obs - mean).T, rcond=None)[0]).T  # (n, 3) body frame
    phi_hat = phi_obs - eps @ h.T
    lin = model.maps.hidden
    y = lin(phi_hat).reshape(n, len(HIDDEN), 3) - eps[:, None, :]  # relative to the true head's estimate
    return head[:, None, :] + np.einsum("fik,fpk->fpi", rot, y)


def test_conditioning_on_a_filled_head_is_the_gaussian_posterior():
    """A head known only to σ = 80 mm (a gap fill) and offset by 80 mm: the plain model carries the
    whole offset into the hidden joints (its origin); conditioned on the fill as a noisy
    observation it gives the exact linear-Gaussian posterior of a second, hand-written
    implementation (within 1.5 mm on average: the model's covariance is the suit take's sample
    covariance; the gap halves with four times the frames), which takes half the offset out. σ = 0 leaves every frame bit for bit as it was."""
    rng = np.random.default_rng(8)
    a, b = _relation(rng)
    model = fit_pose_model(_actor(6000, rng, a, b), 60.0, JOINTS, VISIBLE, "head",
                           PoseModelSettings(ridges=(1e-6,), lag_sets=((),)))
    test = _actor(200, rng, a, b)
    truth = test[:, [JOINTS.index(j) for j in HIDDEN]]
    offset = np.array([40.0, -40.0, 56.6])  # 80 mm
    filled = np.array(test)
    filled[:, JOINTS.index("head")] += offset
    sigma_in = np.zeros((len(test), len(VISIBLE)))
    sigma_in[:, VISIBLE.index("head")] = 80.0
    plain = model.predict(filled, 60.0)
    cond = model.predict(filled, 60.0, sigma_in)
    want = _analytic_head_posterior(model, test, filled[:, JOINTS.index("head")], 80.0)
    diff = np.linalg.norm(cond.mean_mm - want, axis=2)
    assert diff.mean() < 1.5 and diff.max() < 6.0, (diff.mean(), diff.max())  # 0.64 / 2.3 mm with 4x the frames
    e_plain = np.linalg.norm(plain.mean_mm - truth, axis=2).mean()
    e_cond = np.linalg.norm(cond.mean_mm - truth, axis=2).mean()
    assert e_plain > 75.0 and e_cond < 0.6 * e_plain, (e_plain, e_cond)
    assert (cond.sigma_mm > plain.sigma_mm).all()  # the remaining uncertainty of the head is added
    same = model.predict(filled, 60.0, np.zeros_like(sigma_in))
    np.testing.assert_array_equal(same.mean_mm, plain.mean_mm)
    np.testing.assert_array_equal(same.sigma_mm, plain.sigma_mm)


def test_conditioning_reports_the_origins_remaining_variance():
    """The head (the body frame's origin) filled with σ = 80 mm: what is left of its uncertainty
    after the conditioning, ``tr(P_e^{head}) / 3`` per axis, is the hand-written posterior's
    (``S − S Hᵀ (C_φ + H S Hᵀ)⁺ H S``: 28.1² against the prior 46.2² mm², the limbs take some of
    it away) within 5 %; a filled wrist leaves the origin exact (0), and no estimate gives ``None``."""
    rng = np.random.default_rng(8)
    a, b = _relation(rng)
    model = fit_pose_model(_actor(6000, rng, a, b), 60.0, JOINTS, VISIBLE, "head",
                           PoseModelSettings(ridges=(1e-6,), lag_sets=((),)))
    test = _actor(50, rng, a, b)
    filled = np.array(test)
    filled[:, JOINTS.index("head")] += np.array([40.0, -40.0, 56.6])
    sigma_in = np.zeros((len(test), len(VISIBLE)))
    sigma_in[:, VISIBLE.index("head")] = 80.0
    got = model.predict(filled, 60.0, sigma_in).origin_var_mm2
    p = _analytic_head_posterior(model, test, filled[:, JOINTS.index("head")], 80.0, covariance=True)
    want = np.trace(p) / 3.0
    assert want == pytest.approx(28.05**2, rel=0.01) and want < 80.0**2 / 3
    np.testing.assert_allclose(got, want, rtol=0.05)
    wrist = np.zeros_like(sigma_in)
    wrist[:, VISIBLE.index("left_wrist")] = 30.0
    np.testing.assert_array_equal(model.predict(test, 60.0, wrist).origin_var_mm2, 0.0)
    assert model.predict(test, 60.0).origin_var_mm2 is None


def test_a_joint_hanging_from_a_visible_one_is_predicted_from_it():
    """A toe fixed 130 mm in front of the left ankle (in the body frame) with 2 mm noise, under a
    strong ridge: relative to the head the toe's coordinates carry the ankle's whole stride, which
    the ridge shrinks; relative to its ankle there is only the noise. The cross-validation must pick
    the ankle as the toe's origin, the head for the others, and the prediction must follow a rigid
    move of the body."""
    from wasou_ik.ik.pose_model import visible_ancestors

    rng = np.random.default_rng(11)
    joints = JOINTS + ("toe_l",)
    parents = (None, "hip", "hip", "hip", "hip", "knee_l", "hip", "hip", "left_ankle")
    cands = visible_ancestors(joints, parents, VISIBLE)
    assert cands == {"toe_l": ("left_ankle",)}  # hip, knee and elbow hang from no visible joint

    def take(n):
        pos = _actor(n, rng, *_relation(np.random.default_rng(3)))
        head = pos[:, JOINTS.index("head")]
        rot = heading_rotations(head, pos[:, [JOINTS.index("left_wrist"), JOINTS.index("left_ankle")]],
                                pos[:, [JOINTS.index("right_wrist"), JOINTS.index("right_ankle")]])
        off = np.array([0.0, 130.0, -40.0]) + 2.0 * rng.standard_normal((n, 3))
        toe = pos[:, JOINTS.index("left_ankle")] + np.einsum("fik,fk->fi", rot, off)
        return np.concatenate([pos, toe[:, None]], axis=1)

    train, test = take(900), take(300)
    st = PoseModelSettings(ridges=(1.0,), lag_sets=((),))
    model = fit_pose_model(train, 60.0, joints, VISIBLE, "head", st, origin_candidates=cands)
    plain = fit_pose_model(train, 60.0, joints, VISIBLE, "head", replace(st, limb_origins=False),
                           origin_candidates=cands)
    assert model.origins == ("head", "head", "head", "left_ankle")  # hidden order: hip, knee_l, elbow_r, toe_l
    assert plain.origins == ("head",) * 4
    k = model.hidden.index("toe_l")
    e = np.linalg.norm(model.predict(test, 60.0).mean_mm[:, k] - test[:, -1], axis=1)
    e_plain = np.linalg.norm(plain.predict(test, 60.0).mean_mm[:, k] - test[:, -1], axis=1)
    # 2 mm per axis: a 3-D mean of 2·√(8/π) ≈ 3.2 mm (measured 3.16; the head-relative toe 74 mm)
    assert e.mean() < 4.0 and e_plain.mean() > 50.0, (e.mean(), e_plain.mean())
    assert model.sigma_mm[k] < 0.1 * plain.sigma_mm[k]  # 3.5 against 91.5 mm
    # the other joints are the plain model's
    np.testing.assert_allclose(model.predict(test, 60.0).mean_mm[:, :k], plain.predict(test, 60.0).mean_mm[:, :k])
    # a rigid move of the whole body (turn about z, shift) moves the toe with it
    c, s = np.cos(0.7), np.sin(0.7)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    moved = test @ rz.T + np.array([500.0, -300.0, 0.0])
    np.testing.assert_allclose(model.predict(moved, 60.0).mean_mm[:, k],
                               model.predict(test, 60.0).mean_mm[:, k] @ rz.T + np.array([500.0, -300.0, 0.0]),
                               atol=1e-6)
