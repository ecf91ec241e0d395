"""Projection to labels on a real motion: COCO export (loaded by pycocotools), CSV, overlays, CLIs.

The 3D motion is the paper25 rig built in this test from the real Plug-in-Gait markers of
``c3d_pig/PiG_Motion-FlatFoot-Full.c3d`` (joint centres approximated from markers: pelvis from
the ASIS/PSIS, knees/ankles/toes from their markers, wrists between the wrist-bar markers, ...).
The labels must match a direct ``project_points`` of the same joints, frame by frame.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from wasou_ik.camera import Camera, load_camera, project_points, save_camera, synthetic_camera
from wasou_ik.camera.coco import coco_dataset, keypoint_labels
from wasou_ik.io import load_motion
from wasou_ik.io.npz_format import write_motion_npz
from wasou_ik.cli import main
from wasou_ik.rig import load_rig

from test_camera_pnp import load_markers

RIG = load_rig("paper25")


def paper25_from_markers(labels: list[str], pts: np.ndarray) -> np.ndarray:
    """(F, 25, 3) mm paper25 joints approximated from Plug-in-Gait markers."""
    m = {name: pts[:, i] for i, name in enumerate(labels)}
    mean = lambda *names: np.mean([m[n] for n in names], axis=0)  # noqa: E731
    up = np.array([0.0, 0.0, 1.0])
    j: dict[str, np.ndarray] = {}
    j["hip"] = mean("LASI", "RASI", "LPSI", "RPSI")
    for s, S in (("right", "R"), ("left", "L")):
        j[f"{s}_pelvis"] = mean(f"{S}ASI", f"{S}PSI") - 80 * up
        j[f"{s}_knee"] = m[f"{S}KNE"]
        j[f"{s}_ankle"] = m[f"{S}ANK"]
        j[f"{s}_toe_base"] = m[f"{S}TOE"]
        j[f"{s}_toe_end"] = m[f"{S}TOE"] + 0.3 * (m[f"{S}TOE"] - m[f"{S}HEE"])
        j[f"{s}_shoulder"] = m[f"{S}SHO"]
        j[f"{s}_elbow"] = m[f"{S}ELB"]
        j[f"{s}_wrist"] = mean(f"{S}WRA", f"{S}WRB")
    j["lower_spine"] = 0.5 * (j["hip"] + m["T10"])
    j["middle_spine"] = mean("T10", "STRN")
    j["upper_spine"] = mean("C7", "CLAV")
    j["right_clavicle"] = 0.5 * (j["upper_spine"] + m["RSHO"])
    j["left_clavicle"] = 0.5 * (j["upper_spine"] + m["LSHO"])
    j["neck"] = j["upper_spine"] + 60 * up
    j["head"] = mean("RFHD", "LBHD", "RBHD")
    j["head_top"] = j["head"] + 120 * up
    return np.stack([j[name] for name in RIG.joints], axis=1)


@pytest.fixture(scope="module")
def joints_3d(shared_data: Path) -> np.ndarray:
    path = shared_data / "c3d_pig" / "PiG_Motion-FlatFoot-Full.c3d"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    labels, pts = load_markers(path)
    return paper25_from_markers(labels, pts)[100:160]  # 60 frames


@pytest.fixture(scope="module")
def camera(joints_3d) -> Camera:
    return synthetic_camera(np.nanmean(joints_3d.reshape(-1, 3), axis=0), 3500.0, (640, 360), 60.0,
                            azimuth_deg=90.0, elevation_deg=8.0, dist_coeffs=[-0.1, 0.02, 0, 0, 0])


@pytest.fixture()
def recon(tmp_path, joints_3d) -> Path:
    pos = joints_3d.copy()
    pos[10, RIG.index("left_knee")] = np.nan  # a joint the IK did not deliver in mocap frame 210
    return write_motion_npz(tmp_path / "recon.npz", RIG.joints, pos, 120000 / 1001, frames=np.arange(200, 260),
                           status=np.zeros(60, np.int64), visible_error_mm=np.zeros((60, 5)))


def test_labels_follow_coco_visibility(joints_3d, camera):
    pos = joints_3d[:4].copy()
    pos[0, RIG.index("hip")] = np.nan
    pos[1, RIG.index("head")] = camera.centre_mm + 3000 * camera.rotation[0] + 500 * camera.rotation[2]  # far right
    proj = project_points(pos, camera)
    lab = keypoint_labels(proj, RIG.joints, RIG.visible, np.arange(4), np.arange(4) * 2)
    shown = [RIG.index(j) for j in RIG.visible]
    hidden = [RIG.index(j) for j in RIG.hidden]
    assert lab.v[2, shown].tolist() == [2] * 5
    assert lab.v[2, hidden].tolist() == [1] * 20
    assert lab.v[0, RIG.index("hip")] == 0 and np.isnan(lab.xy[0, RIG.index("hip")]).all()
    assert lab.v[1, RIG.index("head")] == 0
    np.testing.assert_array_equal(lab.xy[2], proj.xy[2])
    lab2 = keypoint_labels(proj, RIG.joints, RIG.visible, np.arange(4), np.arange(4), hidden_visibility=2)
    assert lab2.v[2].tolist() == [2] * 25


def test_coco_loads_in_pycocotools(joints_3d, camera, tmp_path):
    from pycocotools.coco import COCO

    proj = project_points(joints_3d[:6], camera)
    lab = keypoint_labels(proj, RIG.joints, RIG.visible, np.arange(10, 16), np.arange(20, 32, 2))
    data = coco_dataset(lab, RIG.edges, camera.image_size)
    path = tmp_path / "c.json"
    path.write_text(json.dumps(data))
    coco = COCO(str(path))
    cat = coco.loadCats(coco.getCatIds(catNms=["person"]))[0]
    assert cat["keypoints"] == list(RIG.joints)
    assert len(cat["skeleton"]) == 24 and min(min(e) for e in cat["skeleton"]) == 1
    assert max(max(e) for e in cat["skeleton"]) == 25
    # skeleton edge "right_knee - right_ankle" in 1-based indices
    assert [RIG.index("right_knee") + 1, RIG.index("right_ankle") + 1] in cat["skeleton"]
    assert len(coco.getImgIds()) == 6
    img = coco.loadImgs(coco.getImgIds())[0]
    assert (img["width"], img["height"], img["file_name"], img["video_frame"]) == (640, 360, "frame_000010.png", 10)
    anns = coco.loadAnns(coco.getAnnIds(imgIds=[img["id"]]))
    assert len(anns) == 1
    kp = np.array(anns[0]["keypoints"]).reshape(25, 3)
    np.testing.assert_allclose(kp[:, :2], proj.xy[0], atol=1e-9)
    assert anns[0]["num_keypoints"] == 25
    x, y, w, h = anns[0]["bbox"]
    assert x <= kp[:, 0].min() and y <= kp[:, 1].min()
    assert x + w >= kp[:, 0].max() and y + h >= kp[:, 1].max()
    assert anns[0]["area"] == pytest.approx(w * h)
    # the margin is 10 % of the keypoint box on each side (unless clipped at the image border)
    kw = kp[:, 0].max() - kp[:, 0].min()
    assert w == pytest.approx(1.2 * kw, rel=1e-6) or x == 0 or x + w == 639
    # exactly: each side moved out by 10 % of the keypoint box, clipped to pixels 0 .. size - 1
    kh = kp[:, 1].max() - kp[:, 1].min()
    x0, y0 = max(kp[:, 0].min() - 0.1 * kw, 0.0), max(kp[:, 1].min() - 0.1 * kh, 0.0)
    x1, y1 = min(kp[:, 0].max() + 0.1 * kw, 639.0), min(kp[:, 1].max() + 0.1 * kh, 359.0)
    assert [x, y, w, h] == pytest.approx([x0, y0, x1 - x0, y1 - y0], abs=1e-9)


def test_frame_with_no_label_has_an_image_but_no_annotation(camera, joints_3d):
    pos = joints_3d[:2].copy()
    pos[1] = np.nan
    lab = keypoint_labels(project_points(pos, camera), RIG.joints, RIG.visible, [0, 1], [0, 2])
    data = coco_dataset(lab, RIG.edges, camera.image_size)
    assert len(data["images"]) == 2 and len(data["annotations"]) == 1


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_project_cli_writes_coco_csv_and_overlays(tmp_path, recon, camera, joints_3d, capsys):
    cam_path = save_camera(camera, tmp_path / "cam.json")
    frames = tmp_path / "frames"
    frames.mkdir()
    # video at 59.94, mocap at 119.88, mocap frame 0 shown at video frame 5: frame 200 -> video 105
    for v in range(105, 135, 3):
        cv2.imwrite(str(frames / f"kimono_{v:06d}.jpg"), np.full((360, 640, 3), 60, np.uint8))
    measured = write_motion_npz(tmp_path / "kimono.npz", RIG.joints, joints_3d + [0, 0, 40.0], 120000 / 1001,
                               frames=np.arange(200, 260))
    out = tmp_path / "labels"
    code, stdout, err = run_cli(["project", str(recon), "--camera", str(cam_path), "--mocap-fps", "119.88",
                                 "--video-fps", "59.94", "--offset", "5", "--images", str(frames),
                                 "--measured", str(measured), "--out", str(out)], capsys)
    assert code == 0, err
    assert "30 video frames labelled" in stdout
    data = json.loads((out / "keypoints.json").read_text())
    # one COCO image per existing frame file, one annotation per image
    assert [im["video_frame"] for im in data["images"]] == list(range(105, 135, 3))
    assert [im["mocap_frame"] for im in data["images"]] == list(range(200, 260, 6))
    assert [im["file_name"] for im in data["images"]] == [f"kimono_{v:06d}.jpg" for v in range(105, 135, 3)]
    assert sorted(a["image_id"] for a in data["annotations"]) == [im["id"] for im in data["images"]]
    ann = next(a for a in data["annotations"] if a["image_id"] == 2)  # video 108 = mocap frame 206
    kp = np.array(ann["keypoints"]).reshape(25, 3)
    assert ann["num_keypoints"] == int(np.sum(kp[:, 2] > 0))
    direct = project_points(joints_3d[6], camera)
    np.testing.assert_allclose(kp[RIG.index("head"), :2], direct.xy[RIG.index("head")], atol=1e-9)
    assert kp[RIG.index("head"), 2] == 2 and kp[RIG.index("hip"), 2] == 1
    for sub in ("coco17", "h36m17"):
        assert len(json.loads((out / sub / "keypoints.json").read_text())["images"]) == 10
    assert len(json.loads((out / "labels_3d.json").read_text())["annotations"]) == 10
    direct = project_points(joints_3d[10], camera)
    rows = list(csv.DictReader((out / "labels.csv").open()))
    assert len(rows) == 30 and rows[5]["video_frame"] == "110" and rows[5]["left_knee_v"] == "0"
    assert float(rows[5]["head_x"]) == pytest.approx(direct.xy[RIG.index("head"), 0], abs=1e-3)
    pngs = sorted(p.name for p in (out / "overlays").iterdir())
    assert pngs == [f"kimono_{v:06d}.png" for v in range(105, 135, 3)]
    # red reconstruction drawn at the hip (hidden joint), blue measured dot at the head (visible joint)
    img = cv2.imread(str(out / "overlays" / "kimono_000105.png"))
    hip = np.round(project_points(joints_3d[0, RIG.index("hip")], camera).xy).astype(int)
    assert tuple(img[hip[1], hip[0]]) == (0, 0, 255)
    head = np.round(project_points(joints_3d[0, RIG.index("head")] + [0, 0, 40.0], camera).xy).astype(int)
    assert tuple(img[head[1], head[0]]) == (255, 80, 0)
    assert tuple(img[5, 630]) == (60, 60, 60)  # background untouched


def test_project_cli_bad_inputs_write_nothing(tmp_path, recon, camera, capsys):
    unposed = save_camera(Camera(camera.image_size, camera.camera_matrix, camera.dist_coeffs), tmp_path / "u.json")
    broken = tmp_path / "broken.json"
    broken.write_text("{\"image_size\": [640, 360]")
    out = tmp_path / "out"
    for cam, needle in ((unposed, "u.json: rvec: camera has no extrinsics"),
                        (broken, "broken.json: json: does not parse")):
        code, _, err = run_cli(["project", str(recon), "--camera", str(cam), "--out", str(out)], capsys)
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1
        assert not out.exists()
    posed = save_camera(camera, tmp_path / "p.json")
    code, _, err = run_cli(["project", str(recon), "--camera", str(posed), "--mocap-fps", "100", "--out", str(out)], capsys)
    assert code == 2 and "fps" in err and not out.exists()
    out.mkdir()
    code, _, err = run_cli(["project", str(recon), "--camera", str(posed), "--out", str(out)], capsys)
    assert code == 2 and "already exists" in err and list(out.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.json", "out", "p.json", "recon.npz", "u.json"]


def test_pnp_cli_poses_the_camera_and_flags_the_wrong_click(tmp_path, joints_3d, camera, capsys):
    take = write_motion_npz(tmp_path / "suit.npz", RIG.joints, joints_3d, 119.88, frames=np.arange(1000, 1060))
    rng = np.random.default_rng(3)
    rows = ["frame,joint,x,y"]
    for f in (1000, 1015, 1030, 1045, 1059):  # K_p = 5 performance images
        xy = project_points(joints_3d[f - 1000], camera).xy + rng.normal(0, 0.3, (25, 2))
        for j, name in enumerate(RIG.joints):
            if f == 1030 and name == "right_elbow":
                xy[j] += [0.0, 25.0]  # clicked the wrong spot
            rows.append(f"{f},{name},{xy[j, 0]:.3f},{xy[j, 1]:.3f}")
    pts = tmp_path / "clicks.csv"
    pts.write_text("\n".join(rows) + "\n")
    intr = save_camera(Camera(camera.image_size, camera.camera_matrix, camera.dist_coeffs), tmp_path / "intr.json")
    out = tmp_path / "posed.json"
    code, stdout, err = run_cli(["pnp", str(take), str(pts), "--camera", str(intr), "--out", str(out), "--rig", "paper25"], capsys)
    assert code == 0, err
    flagged = [line for line in stdout.splitlines() if "wrong click" in line]
    assert len(flagged) == 1 and " 1030 right_elbow " in flagged[0]
    posed = load_camera(out)
    # 125 joints over 5 frames, 0.3 px noise, 3.5 m away: centre within 10 mm and 0.2 deg
    assert np.linalg.norm(posed.centre_mm - camera.centre_mm) < 10.0
    dR = cv2.Rodrigues(posed.rotation @ camera.rotation.T)[0]
    assert np.degrees(np.linalg.norm(dR)) < 0.2
    assert len(posed.per_point_error_px) == 125


def test_pnp_cli_bad_point_files(tmp_path, joints_3d, camera, capsys):
    take = write_motion_npz(tmp_path / "suit.npz", RIG.joints, joints_3d, 119.88)
    intr = save_camera(Camera(camera.image_size, camera.camera_matrix, camera.dist_coeffs), tmp_path / "intr.json")
    out = tmp_path / "posed.json"
    cases = {
        "unknown.csv": ("frame,joint,x,y\n0,nose,1,2\n0,head,1,2\n0,hip,2,2\n1,head,3,4\n", "joint: unknown joint(s) 'nose'"),
        "frames.csv": ("frame,joint,x,y\n0,head,1,2\n99,hip,1,2\n", "frame: frame(s) 99 not in"),
        "few.csv": ("frame,joint,x,y\n0,head,1,2\n0,hip,1,2\n1,head,3,4\n", "at least 4"),
    }
    for name, (text, needle) in cases.items():
        (tmp_path / name).write_text(text)
        code, _, err = run_cli(["pnp", str(take), str(tmp_path / name), "--camera", str(intr), "--out", str(out)], capsys)
        assert code == 2 and needle in err and f"{name}:" in err, err
        assert not out.exists()


def test_calibrate_cli(shared_data, tmp_path, capsys):
    board = shared_data / "chessboard"
    out = tmp_path / "camera.json"
    code, stdout, err = run_cli(["calibrate", str(board), "--pattern", "9x6", "--square-mm", "38.6", "--out", str(out)], capsys)
    assert code == 0, err
    assert "overall RMS 0.196" in stdout and stdout.count("\nleft") == 13
    cam = load_camera(out)
    assert cam.rms == pytest.approx(0.19633, abs=0.002) and len(cam.per_image_rms) == 13
    code, _, err = run_cli(["calibrate", str(board / "left01.jpg"), "--pattern", "7x5", "--out", str(tmp_path / "x.json")], capsys)
    assert code == 2 and "found in none" in err and not (tmp_path / "x.json").exists()
    code, _, err = run_cli(["calibrate", str(board), "--pattern", "9by6", "--out", str(tmp_path / "x.json")], capsys)
    assert code == 2 and "--pattern: pattern:" in err


def test_motion_file_errors(tmp_path):
    from wasou_ik.errors import InputError

    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"junk")
    with pytest.raises(InputError, match="bad.npz: npz: cannot be read as an NPZ archive"):
        load_motion(bad)
    np.savez(tmp_path / "nofps.npz", joints=np.array(["a"]), positions=np.zeros((2, 1, 3)))
    with pytest.raises(InputError, match="nofps.npz: fps: missing"):
        load_motion(tmp_path / "nofps.npz")


def test_pnp_cli_reads_a_bvh_take(shared_data, tmp_path, capsys):
    """``pnp`` on the real CMU BVH, read onto paper25 by wasou_ik.io; 0.4 px noise, K_p = 5 frames."""
    from wasou_ik.io import load_take

    bvh = shared_data / "cmu_131" / "131_01.bvh"
    take = load_take(bvh)
    frames = [100, 300, 500, 700, 900]
    pts3 = take.positions[frames]
    cam = synthetic_camera(np.nanmean(take.positions.reshape(-1, 3), axis=0), 5000.0, (1920, 1080), 60.0,
                           azimuth_deg=45.0, elevation_deg=10.0)
    xy = project_points(pts3, cam).xy + np.random.default_rng(5).normal(0, 0.4, (5, 25, 2))
    lines = ["frame,joint,x,y"] + [f"{f},{j},{xy[i, k, 0]:.3f},{xy[i, k, 1]:.3f}"
                                   for i, f in enumerate(frames) for k, j in enumerate(take.joints)]
    (tmp_path / "clicks.csv").write_text("\n".join(lines) + "\n")
    intr = save_camera(Camera(cam.image_size, cam.camera_matrix, cam.dist_coeffs), tmp_path / "intr.json")
    code, stdout, err = run_cli(["pnp", str(bvh), str(tmp_path / "clicks.csv"), "--camera", str(intr),
                                 "--out", str(tmp_path / "posed.json")], capsys)
    assert code == 0, err
    assert "0 flagged" in stdout
    posed = load_camera(tmp_path / "posed.json")
    # 125 pairs at 5 m: over 20 noise seeds the centre error was at most 3.8 mm (median 1.7 mm)
    assert np.linalg.norm(posed.centre_mm - cam.centre_mm) < 6.0


def test_project_cli_reads_frames_from_a_video(tmp_path, recon, camera, capsys):
    video = tmp_path / "kimono.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30, camera.image_size)
    for v in range(20):
        writer.write(np.full((camera.image_size[1], camera.image_size[0], 3), 10 * v, np.uint8))
    writer.release()
    cam_path = save_camera(camera, tmp_path / "cam.json")
    out = tmp_path / "labels"
    # 2:1 with offset -95: mocap 200..258 -> video 5..34; the 20-frame video covers 5..19
    code, stdout, err = run_cli(["project", str(recon), "--camera", str(cam_path), "--video-fps", "59.94",
                                 "--offset", "-95", "--video", str(video), "--out", str(out)], capsys)
    assert code == 0, err
    pngs = sorted(p.name for p in (out / "overlays").iterdir())
    assert pngs == [f"frame_{v:06d}.png" for v in range(5, 20)]
    img = cv2.imread(str(out / "overlays" / "frame_000012.png"))
    assert abs(int(img[5, 630, 0]) - 120) <= 3  # the background is video frame 12 (grey level 120)


def test_calibrate_cli_images_of_different_sizes(shared_data, tmp_path, capsys):
    board = shared_data / "chessboard"
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(str(board / "left02.jpg")), (320, 240)))
    out = tmp_path / "camera.json"
    code, _, err = run_cli(["calibrate", str(board / "left01.jpg"), str(small), "--out", str(out)], capsys)
    assert code == 2 and "small.png: image_size: 320x240 differs" in err and not out.exists()


def test_coco_keypoint_evaluation_accepts_the_labels(joints_3d, camera, tmp_path):
    """pycocotools' own OKS evaluation runs on the export: labels vs themselves score AP 1,
    the same labels shifted by 15 px score clearly less."""
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    proj = project_points(joints_3d[:20], camera)
    lab = keypoint_labels(proj, RIG.joints, RIG.visible, np.arange(20), np.arange(20) * 2)
    data = coco_dataset(lab, RIG.edges, camera.image_size)
    (tmp_path / "gt.json").write_text(json.dumps(data))
    gt = COCO(str(tmp_path / "gt.json"))
    scores = []
    for shift in (0.0, 15.0):
        dets = []
        for a in data["annotations"]:
            kp = np.array(a["keypoints"], float).reshape(-1, 3)
            kp[:, :2] += shift
            dets.append({"image_id": a["image_id"], "category_id": 1, "keypoints": kp.ravel().tolist(), "score": 1.0})
        ev = COCOeval(gt, gt.loadRes(dets), iouType="keypoints")
        ev.params.kpt_oks_sigmas = np.full(25, 0.05)
        ev.evaluate()
        ev.accumulate()
        ev.summarize()
        scores.append(ev.stats[0])
    assert scores[0] == pytest.approx(1.0)
    assert scores[1] < 0.9
