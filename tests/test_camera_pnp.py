"""Projection and camera pose on real 3D points: the Plug-in-Gait markers of a real C3D trial.

A known camera (placed with ``synthetic_camera`` 4.5 m from the walk, HD, with lens distortion)
projects the 34 markers of all 315 frames of ``c3d_pig/PiG_Motion-FlatFoot-Full.c3d`` (10 710
points); PnP from those pixels with 0.5 px Gaussian noise and one wrong click (a 30 px slip) must
recover the camera within 1 mm (centre and translation) and 0.1 deg, and flag exactly the wrong
click. (Over 30 noise seeds the worst centre error was 0.47 mm and the worst rotation error
0.006 deg: the depth of a camera 4.5 m away is the weakest direction; with 40 frames it reached
1.8 mm, so the test uses the whole trial.) The projection itself is checked
against a second, hand-written pin-hole implementation (the test's own, not the library's).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from wasou_ik.camera import Camera, project_points, solve_extrinsics, synthetic_camera
from wasou_ik.camera.chessboard import board_points
from wasou_ik.errors import InputError, WasouError

#: Mild barrel distortion of a studio HD lens (k1, k2, p1, p2, k3).
STUDIO_DIST = np.array([-0.12, 0.06, 0.0005, -0.0003, 0.0])


def load_markers(path: Path) -> tuple[list[str], np.ndarray]:
    """Marker labels and (F, M, 3) mm positions (NaN where the residual says missing)."""
    ezc3d = pytest.importorskip("ezc3d")
    c3d = ezc3d.c3d(str(path))
    labels = list(c3d["parameters"]["POINT"]["LABELS"]["value"])
    pts = np.transpose(c3d["data"]["points"][:3], (2, 1, 0)).astype(np.float64)
    resid = c3d["data"]["meta_points"]["residuals"][0].T
    pts[resid < 0] = np.nan
    n = labels.index("RTOE") + 1  # the marker set; later labels are model outputs (angles, origins)
    return labels[:n], pts[:, :n]


@pytest.fixture(scope="module")
def markers(shared_data: Path) -> np.ndarray:
    path = shared_data / "c3d_pig" / "PiG_Motion-FlatFoot-Full.c3d"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    _, pts = load_markers(path)
    x = pts.reshape(-1, 3)
    return x[np.isfinite(x).all(axis=1)]


@pytest.fixture(scope="module")
def camera(markers: np.ndarray) -> Camera:
    return synthetic_camera(markers.mean(axis=0), 4500.0, (1920, 1080), 60.0, azimuth_deg=60.0,
                            elevation_deg=10.0, up_axis="z", dist_coeffs=STUDIO_DIST)


def rotation_error_deg(a: Camera, b: Camera) -> float:
    return float(np.degrees(np.linalg.norm(cv2.Rodrigues(a.rotation @ b.rotation.T)[0])))


def test_synthetic_camera_looks_at_the_target(markers, camera):
    target = markers.mean(axis=0)
    p = project_points(target, camera)
    # no distortion at the principal point: the target lands on it
    np.testing.assert_allclose(p.xy, camera.camera_matrix[:2, 2], atol=1e-6)
    assert p.depth_mm == pytest.approx(4500.0)
    assert np.linalg.norm(camera.centre_mm - target) == pytest.approx(4500.0)
    # elevation 10 deg above a z-up ground: the centre is 4500 sin 10deg above the target
    assert camera.centre_mm[2] - target[2] == pytest.approx(4500.0 * np.sin(np.radians(10.0)))
    # world up (+z) points up in the image (pixel v decreases)
    above = project_points(target + [0, 0, 500.0], camera)
    assert above.xy[1] < p.xy[1] - 100


def test_projection_matches_a_second_pinhole_implementation(markers, camera):
    p = project_points(markers, camera)
    assert p.visible.all()
    # hand-written: X_c = R X + t, x = X_c/Z_c, radial + tangential distortion, K
    k1, k2, p1, p2, k3 = STUDIO_DIST
    xc = markers @ camera.rotation.T + camera.tvec
    x, y = xc[:, 0] / xc[:, 2], xc[:, 1] / xc[:, 2]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    K = camera.camera_matrix
    uv = np.stack([K[0, 0] * xd + K[0, 2], K[1, 1] * yd + K[1, 2]], axis=1)
    np.testing.assert_allclose(p.xy, uv, atol=1e-6)
    np.testing.assert_allclose(p.depth_mm, xc[:, 2])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pnp_round_trip_with_noise_and_one_wrong_click(markers, camera, seed):
    rng = np.random.default_rng(seed)
    clean = project_points(markers, camera).xy
    clicked = clean + rng.normal(0.0, 0.5, clean.shape)
    wrong = int(rng.integers(len(markers)))
    clicked[wrong] += [24.0, -18.0]  # a 30 px slip
    start = Camera(camera.image_size, camera.camera_matrix, camera.dist_coeffs)  # intrinsics only
    res = solve_extrinsics(markers, clicked, start)
    assert res.outlier_indices == (wrong,)
    assert res.errors_px[wrong] == pytest.approx(30.0, abs=3.0)
    assert np.all(np.delete(res.errors_px, wrong) < 2.5)  # 5 sigma of the 0.5 px noise
    assert res.rms_px == pytest.approx(0.5 * np.sqrt(2), rel=0.15)  # 2D noise RMS = sigma sqrt(2)
    assert rotation_error_deg(res.camera, camera) < 0.1
    assert np.linalg.norm(res.camera.centre_mm - camera.centre_mm) < 1.0
    assert np.linalg.norm(res.tvec - camera.tvec) < 1.0
    assert res.camera.per_point_error_px == pytest.approx(tuple(res.errors_px))


def test_pnp_without_ransac_would_be_pulled_by_the_wrong_click(markers, camera):
    """The flagging has teeth: a plain least-squares fit with the wrong click is visibly worse."""
    clean = project_points(markers[:60], camera).xy
    clicked = clean.copy()
    clicked[7] += [150.0, 0.0]
    ok, rvec, tvec = cv2.solvePnP(markers[:60], clicked, camera.camera_matrix, camera.dist_coeffs)
    naive = camera.with_pose(rvec, tvec)
    robust = solve_extrinsics(markers[:60], clicked, Camera(camera.image_size, camera.camera_matrix, camera.dist_coeffs))
    assert np.linalg.norm(naive.centre_mm - camera.centre_mm) > 10 * np.linalg.norm(robust.camera.centre_mm - camera.centre_mm)
    assert robust.outlier_indices == (7,)


def test_coplanar_four_points_are_enough():
    board = board_points((9, 6), 38.6).astype(np.float64)
    cam = Camera((640, 480), [[533.0, 0, 320], [0, 533.0, 240], [0, 0, 1]], [-0.28, 0.03, 0, 0, 0.15],
                 rvec=[0.1, -0.2, 0.05], tvec=[-150.0, -100.0, 500.0])
    corners = [0, 8, 45, 53]
    xy = project_points(board[corners], cam).xy
    res = solve_extrinsics(board[corners], xy, Camera(cam.image_size, cam.camera_matrix, cam.dist_coeffs))
    np.testing.assert_allclose(res.rvec, cam.rvec, atol=1e-6)
    np.testing.assert_allclose(res.tvec, cam.tvec, atol=1e-4)


def test_points_behind_the_camera_outside_the_image_or_missing(camera, markers):
    target = markers.mean(axis=0)
    behind = 2 * camera.centre_mm - target  # mirror of the target through the camera centre
    aside = camera.centre_mm + 4000 * camera.rotation[0] + 100 * camera.rotation[2]  # far right, barely in front
    pts = np.array([target, behind, aside, [np.nan, np.nan, np.nan]])
    p = project_points(pts, camera)
    assert p.in_front.tolist() == [True, False, True, False]
    assert p.in_image.tolist() == [True, False, False, False]
    assert p.visible.tolist() == [True, False, False, False]
    assert np.isnan(p.xy[1]).all() and np.isnan(p.xy[3]).all()
    assert p.depth_mm[1] == pytest.approx(-4500.0)


def test_distortion_fold_back_is_not_in_the_image():
    """k1 < 0 alone folds the image back: a ray at radius 2.05 lands near the centre, mirrored."""
    cam = Camera((640, 480), [[533.0, 0, 320], [0, 533.0, 240], [0, 0, 1]], [-0.28, 0, 0, 0, 0],
                 rvec=[0.0, 0.0, 0.0], tvec=[0.0, 0.0, 0.0])
    ray = np.array([[2050.0, 0.0, 1000.0]])
    raw = cv2.projectPoints(ray, np.zeros(3), np.zeros(3), cam.camera_matrix, cam.dist_coeffs)[0].reshape(2)
    assert 0 <= raw[0] < 640 and 0 <= raw[1] < 480  # OpenCV alone would call it inside
    p = project_points(ray, cam)
    assert p.in_front[0] and not p.in_image[0] and not p.visible[0]


def test_projection_keeps_frame_joint_shape(camera, markers):
    fj = markers[:50].reshape(5, 10, 3)
    p = project_points(fj, camera)
    assert p.xy.shape == (5, 10, 2) and p.visible.shape == (5, 10)
    np.testing.assert_array_equal(p.xy.reshape(-1, 2), project_points(markers[:50], camera).xy)


def test_projection_needs_a_posed_camera():
    cam = Camera((640, 480), np.diag([500.0, 500.0, 1.0]))
    with pytest.raises(InputError, match="no extrinsics"):
        project_points(np.zeros((1, 3)), cam)


@pytest.mark.parametrize("n, coplanar, message", [
    (3, False, "at least 4"),
    (5, False, "need at least 6"),
    (0, False, "at least 4"),
])
def test_too_few_pairs(camera, markers, n, coplanar, message):
    xy = project_points(markers[:n], camera).xy
    with pytest.raises(InputError, match=message):
        solve_extrinsics(markers[:n], xy, camera)


def test_collinear_and_bad_shapes(camera, markers):
    line = np.outer(np.arange(8.0), [100.0, 50.0, 10.0]) + markers[0]
    with pytest.raises(InputError, match="collinear"):
        solve_extrinsics(line, project_points(line, camera).xy, camera)
    with pytest.raises(InputError, match="10 3D points but 9 2D"):
        solve_extrinsics(markers[:10], np.zeros((9, 2)), camera)
    bad = markers[:10].copy()
    bad[3] = np.nan
    with pytest.raises(InputError, match="finite"):
        solve_extrinsics(bad, np.zeros((10, 2)), camera)


def test_no_consistent_pose_is_an_error(camera, markers):
    rng = np.random.default_rng(0)
    noise = rng.uniform(0, 1000, (30, 2))
    with pytest.raises(WasouError, match="no camera pose"):
        solve_extrinsics(markers[:30], noise, camera, threshold_px=0.5)


def test_pnp_round_trip_on_cmu_joints(shared_data):
    """The same round trip on the 25 paper joints of the real CMU take 131_01 (via wasou_ik.io)."""
    path = shared_data / "cmu_131" / "131_01.bvh"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    from wasou_ik.io import load_take

    take = load_take(path)
    x = take.positions[::3].reshape(-1, 3)  # every 3rd frame: 332 frames x 25 joints
    x = x[np.isfinite(x).all(axis=1)]
    cam = synthetic_camera(x.mean(axis=0), 5000.0, (1920, 1080), 60.0, azimuth_deg=45.0, elevation_deg=10.0,
                           dist_coeffs=STUDIO_DIST)
    proj = project_points(x, cam)
    assert proj.visible.all()
    rng = np.random.default_rng(11)
    clicked = proj.xy + rng.normal(0.0, 0.5, proj.xy.shape)
    clicked[1234] += [0.0, 30.0]
    res = solve_extrinsics(x, clicked, Camera(cam.image_size, cam.camera_matrix, cam.dist_coeffs))
    assert res.outlier_indices == (1234,)
    assert rotation_error_deg(res.camera, cam) < 0.1
    assert np.linalg.norm(res.camera.centre_mm - cam.centre_mm) < 1.0
    assert np.linalg.norm(res.tvec - cam.tvec) < 1.0
