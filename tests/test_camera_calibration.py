"""Intrinsic calibration against the OpenCV project's published calibration of its 13 sample images.

Tolerances (reference: ``chessboard/reference.json``, OpenCV's own test of these images):

* RMS within 0.002 px of 0.196335 (OpenCV's test allows 0.01; OpenCV 5.1 gives 0.19624, and a
  wrong sub-pixel window or missing refinement moves it by > 0.01).
* fx, fy, cx, cy each within 0.25 px (0.05 % of f). OpenCV's test allows an L1 of 10 px; the
  observed drift across OpenCV versions is 0.08 px L1, and the statistical uncertainty of K from
  702 corners at 0.2 px RMS is of that order.
* Distortion compared by what it does: rays through the detected corners (where the boards
  constrain the model) are projected with both coefficient sets and the same K; they must land
  within 0.1 px (half the calibration RMS; zero distortion would be off by up to 61 px over the
  image). Over a grid spanning the whole image, where outside the boards k3 extrapolates, within 1 px.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from wasou_ik.camera import calibrate_camera, load_camera, save_camera
from wasou_ik.camera.calibration import calibrate_views, detect_views, read_image
from wasou_ik.errors import InputError


@pytest.fixture(scope="module")
def board_dir(shared_data: Path) -> Path:
    d = shared_data / "chessboard"
    if not (d / "reference.json").is_file():
        pytest.skip(f"chessboard images not found in {d}")
    return d


@pytest.fixture(scope="module")
def reference(board_dir: Path) -> dict:
    return json.loads((board_dir / "reference.json").read_text())


@pytest.fixture(scope="module")
def images(board_dir: Path, reference: dict) -> list[Path]:
    return [board_dir / n for n in reference["images"]]


@pytest.fixture(scope="module")
def result(images: list[Path]):
    return calibrate_camera(images, pattern=(9, 6), square_mm=38.6)


def _pixels_through(points_px: np.ndarray, k_ref, d_ref, k, d) -> tuple[np.ndarray, np.ndarray]:
    """Rays through ``points_px`` under the reference model, projected by both models."""
    n = cv2.undistortPoints(points_px.reshape(-1, 1, 2).astype(np.float64), k_ref, d_ref).reshape(-1, 2)
    rays = np.hstack([n, np.ones((len(n), 1))])
    a = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), k_ref, d_ref)[0].reshape(-1, 2)
    b = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), k, d)[0].reshape(-1, 2)
    return a, b


def test_rms_and_camera_matrix_match_published(result, reference):
    ref = reference["published_reference"]
    assert result.camera.image_size == (640, 480)
    assert result.not_found == ()
    assert len(result.used) == 13
    assert abs(result.rms - ref["rms"]) < 0.002
    k, k_ref = result.camera.camera_matrix, np.array(ref["camera_matrix"])
    for (i, j) in ((0, 0), (1, 1), (0, 2), (1, 2)):
        assert abs(k[i, j] - k_ref[i, j]) < 0.25, (i, j, k[i, j], k_ref[i, j])
    assert k[0, 1] == 0.0


def test_distortion_matches_published_by_reprojection(result, reference, images):
    ref = reference["published_reference"]
    k_ref, d_ref = np.array(ref["camera_matrix"]), np.array(ref["dist_coeffs_k1_k2_p1_p2_k3"])
    views = detect_views([(p.name, read_image(p)) for p in images[:4]], (9, 6))
    corners = np.concatenate([v.corners.reshape(-1, 2) for v in views])
    a, b = _pixels_through(corners, k_ref, d_ref, result.camera.camera_matrix, result.camera.dist_coeffs)
    assert np.linalg.norm(a - b, axis=1).max() < 0.1
    xs, ys = np.meshgrid(np.linspace(0, 639, 17), np.linspace(0, 479, 13))
    grid = np.stack([xs.ravel(), ys.ravel()], 1)
    a, b = _pixels_through(grid, k_ref, d_ref, result.camera.camera_matrix, result.camera.dist_coeffs)
    assert np.linalg.norm(a - b, axis=1).max() < 1.0
    # the comparison has teeth: dropping the distortion moves the same rays by tens of pixels
    _, c = _pixels_through(grid, k_ref, d_ref, k_ref, np.zeros(5))
    assert np.linalg.norm(a - c, axis=1).max() > 30


def test_per_image_rms_combine_to_overall(result):
    per = np.array([result.per_image_rms[n] for n in result.used])
    assert per.shape == (13,)
    assert np.all((per > 0.1) & (per < 0.4))
    # every image has 54 corners, so the overall RMS is the quadratic mean of the per-image RMS
    assert np.sqrt(np.mean(per ** 2)) == pytest.approx(result.rms, rel=1e-6)


def test_square_size_scales_translations_only(images):
    mm = calibrate_camera(images[:5], square_mm=38.6)
    unit = calibrate_camera(images[:5], square_mm=1.0)
    # same problem up to scale; LM stops at slightly different points (relative 1e-5)
    assert mm.rms == pytest.approx(unit.rms, rel=1e-4)
    np.testing.assert_allclose(mm.camera.camera_matrix, unit.camera.camera_matrix, rtol=1e-4)
    np.testing.assert_allclose(np.array(mm.tvecs), 38.6 * np.array(unit.tvecs), rtol=1e-3)
    # a 38.6 mm board (35 cm wide) seen by this 640 px camera at a plausible 20-60 cm
    assert 200 < np.linalg.norm(mm.tvecs[0]) < 700


def test_image_without_board_is_listed_not_fatal(images, tmp_path):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640, 3), 127, np.uint8))
    res = calibrate_camera([*images[:5], blank])
    assert res.not_found == ("blank.png",)
    assert res.camera.not_found == ("blank.png",)
    assert len(res.used) == 5


def test_no_board_found_is_input_error(tmp_path):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640), 90, np.uint8))
    with pytest.raises(InputError, match="found in none"):
        calibrate_camera([blank, blank])


def test_images_of_different_size_are_input_error(images, tmp_path):
    small = tmp_path / "small.jpg"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(str(images[0])), (320, 240)))
    with pytest.raises(InputError) as err:
        calibrate_camera([images[0], small])
    assert "small.jpg: image_size: 320x240 differs" in str(err.value)


def test_too_few_views_is_input_error(images):
    with pytest.raises(InputError, match="only 2 image"):
        calibrate_camera(images[:2])


def test_unreadable_image_is_input_error(tmp_path):
    bad = tmp_path / "bad.jpg"
    bad.write_text("not a jpeg")
    with pytest.raises(InputError, match="bad.jpg: image: not an image"):
        calibrate_camera([bad])


def test_camera_file_round_trip(result, tmp_path):
    path = save_camera(result.camera, tmp_path / "camera.json")
    back = load_camera(path)
    np.testing.assert_array_equal(back.camera_matrix, result.camera.camera_matrix)
    np.testing.assert_array_equal(back.dist_coeffs, result.camera.dist_coeffs)
    assert back.rms == result.rms
    assert back.per_image_rms == result.per_image_rms
    assert back.image_size == (640, 480)
    assert not back.is_posed


@pytest.mark.parametrize("content, field", [
    ("{not json", "json"),
    ('{"camera_matrix": [[1,0,0],[0,1,0],[0,0,1]], "dist_coeffs": [0,0,0,0,0]}', "image_size"),
    ('{"image_size": [640, 480], "dist_coeffs": [0,0,0,0,0]}', "camera_matrix"),
    ('{"image_size": [640, 480], "camera_matrix": [[1,0,0],[0,1,0]], "dist_coeffs": [0,0,0,0,0]}', "camera_matrix"),
    ('{"image_size": [640, 480], "camera_matrix": [[500,0,320],[0,500,240],[0,0,1]], "dist_coeffs": [0,0,0]}', "dist_coeffs"),
    ('{"image_size": [640, 480], "camera_matrix": [[500,0,320],[0,500,240],[0,0,1]], "dist_coeffs": [0,0,0,0,0], "rvec": [0,0,0]}', "tvec"),
    ('{"image_size": [640.5, 480], "camera_matrix": [[500,0,320],[0,500,240],[0,0,1]], "dist_coeffs": [0,0,0,0]}', "image_size"),
    ('{"image_size": [640, 480], "camera_matrix": [[-5,0,320],[0,500,240],[0,0,1]], "dist_coeffs": [0,0,0,0]}', "camera_matrix"),
])
def test_bad_camera_file_names_file_and_field(tmp_path, content, field):
    path = tmp_path / "cam.json"
    path.write_text(content)
    with pytest.raises(InputError) as err:
        load_camera(path)
    assert str(err.value).startswith(f"{path}: {field}: ")


def test_calibrate_views_needs_views():
    with pytest.raises(InputError, match="no images"):
        calibrate_views([])
