"""The per-camera training labels: 3D labels in the camera frame, standard joint sets evaluated
with pycocotools under the shipped OKS sigmas, keypoint metadata, and self-occlusion."""

from __future__ import annotations

import contextlib
import copy
import io
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from wasou_ik.camera import synthetic_camera
from wasou_ik.camera.dataset import COCO_FILE, write_camera_dataset
from wasou_ik.camera.joint_sets import load_joint_set, shipped_joint_sets
from wasou_ik.camera.self_occlusion import capsule_proxy, self_occluded
from wasou_ik.rig import load_rig

RIG = load_rig("paper25")


def standing_pose() -> dict[str, np.ndarray]:
    """A person standing at the origin facing +y (their right is +x), arms hanging, in mm."""
    p = {"hip": (0, 0, 1000), "lower_spine": (0, 0, 1100), "middle_spine": (0, 0, 1250),
         "upper_spine": (0, 0, 1400), "neck": (0, 0, 1520), "head": (0, 0, 1610), "head_top": (0, 0, 1710)}
    for s, sign in (("right", 1), ("left", -1)):
        p.update({f"{s}_pelvis": (90 * sign, 0, 980), f"{s}_knee": (90 * sign, 0, 560),
                  f"{s}_ankle": (90 * sign, 0, 120), f"{s}_toe_base": (90 * sign, 120, 40),
                  f"{s}_toe_end": (90 * sign, 180, 30), f"{s}_clavicle": (40 * sign, 0, 1450),
                  f"{s}_shoulder": (180 * sign, 0, 1450), f"{s}_elbow": (190 * sign, 0, 1170),
                  f"{s}_wrist": (200 * sign, 0, 920)})
    return {k: np.array(v, float) for k, v in p.items()}


def as_array(pose: dict[str, np.ndarray]) -> np.ndarray:
    return np.stack([pose[j] for j in RIG.joints])


def bone_lengths(x: np.ndarray) -> dict[str, float]:
    return {RIG.joints[c]: float(np.linalg.norm(x[c] - x[p])) for p, c in RIG.edges}


def walking_frames(n: int = 40) -> np.ndarray:
    """(n, 25, 3): the standing pose walking along +y with swinging arms and legs."""
    base = as_array(standing_pose())
    out = []
    for k in range(n):
        x = base.copy()
        x[:, 1] += 15.0 * k
        a = 0.5 * np.sin(2 * np.pi * k / 20)
        for s, sign in (("right", 1), ("left", -1)):
            for joint, pivot, r in ((f"{s}_wrist", f"{s}_shoulder", 530), (f"{s}_elbow", f"{s}_shoulder", 280),
                                    (f"{s}_ankle", f"{s}_pelvis", 860), (f"{s}_knee", f"{s}_pelvis", 420)):
                i, c = RIG.index(joint), x[RIG.index(pivot)]
                x[i] = c + r * np.array([0.0, np.sin(sign * a), -np.cos(sign * a)])
        out.append(x)
    return np.stack(out)


# ---------------------------------------------------------------------------------------- self-occlusion
def test_wrist_behind_the_back_is_self_occluded_and_labelled_v1(tmp_path: Path) -> None:
    pose = standing_pose()
    x0 = as_array(pose)
    proxy = capsule_proxy(RIG, bone_lengths(x0))
    # right hand behind the back, at the spine, 160 mm behind the torso's axis
    pose["right_elbow"] = np.array([170.0, -110.0, 1200.0])
    pose["right_wrist"] = np.array([20.0, -170.0, 1120.0])
    x = as_array(pose)
    target = np.array([0.0, 0.0, 1100.0])
    front = synthetic_camera(target, 4000.0, (640, 480), azimuth_deg=90.0, elevation_deg=0.0)   # at +y
    back = synthetic_camera(target, 4000.0, (640, 480), azimuth_deg=-90.0, elevation_deg=0.0)   # at -y
    rw, lw = RIG.index("right_wrist"), RIG.index("left_wrist")
    occ_front = self_occluded(x, front.centre_mm, proxy)
    occ_back = self_occluded(x, back.centre_mm, proxy)
    assert occ_front[rw] and not occ_back[rw]
    assert not occ_front[lw] and not occ_back[lw]   # the hanging left hand is seen from both sides
    assert not occ_front[RIG.index("head")] and not occ_back[RIG.index("head")]
    frames = np.array([0])
    res_f = write_camera_dataset(tmp_path / "front", front, RIG, x[None], frames, frames, proxy=proxy)
    res_b = write_camera_dataset(tmp_path / "back", back, RIG, x[None], frames, frames, proxy=proxy)
    assert res_f.labels.v[0, rw] == 1 and res_b.labels.v[0, rw] == 2
    assert res_f.labels.v[0, lw] == 2 and res_b.labels.v[0, lw] == 2
    kp = json.loads((tmp_path / "front" / COCO_FILE).read_text())["annotations"][0]["keypoints"]
    assert kp[3 * rw + 2] == 1
    # without the proxy the wrist keeps v = 2: the flag comes from the depth test
    plain = write_camera_dataset(tmp_path / "plain", front, RIG, x[None], frames, frames)
    assert plain.labels.v[0, rw] == 2


def test_capsule_radii_scale_with_the_actor() -> None:
    x = as_array(standing_pose())
    small = capsule_proxy(RIG, bone_lengths(x))
    big = capsule_proxy(RIG, {k: 1.2 * v for k, v in bone_lengths(x).items()})
    np.testing.assert_allclose(big.radii_mm, 1.2 * small.radii_mm)


# ---------------------------------------------------------------------------------------- joint sets
def test_joint_sets_ship_with_published_coco_sigmas() -> None:
    assert {"coco17", "h36m17", "paper25"} <= set(shipped_joint_sets())
    coco = load_joint_set("coco17")
    # cocoapi cocoeval.py: [.26, .25, .25, .35, .35, .79, .79, .72, .72, .62, .62, 1.07, 1.07, .87, .87, .89, .89] / 10
    np.testing.assert_allclose(coco.sigmas, np.array([.26, .25, .25, .35, .35, .79, .79, .72, .72, .62, .62,
                                                      1.07, 1.07, .87, .87, .89, .89]) / 10)
    assert len(coco.flip_pairs) == 8 and len(load_joint_set("h36m17").flip_pairs) == 6
    assert load_joint_set("paper25").names == RIG.joints
    for name in ("coco17", "h36m17"):
        js = load_joint_set(name)
        assert js.mask(RIG.joints).all()
        for j in js.joints:  # every joint that is not a rig joint itself says how it is made
            is_rig_joint = len(j.weights) == 1 and j.offset is None
            assert is_rig_joint or j.approximated, j.name


def test_joint_set_positions_and_mask() -> None:
    x = as_array(standing_pose())
    coco, h36m = load_joint_set("coco17"), load_joint_set("h36m17")
    y = coco.positions(RIG.joints, x)
    head = x[RIG.index("head")]
    h = 100.0  # head length of the standing pose
    # facing +y, left is -x: left ear 0.7 head lengths to -x, nose 0.85 forward (+y)
    np.testing.assert_allclose(y[coco.names.index("left_ear")], head + [-0.7 * h, 0, 0.1 * h], atol=1e-9)
    np.testing.assert_allclose(y[coco.names.index("nose")], head + [0, 0.85 * h, 0], atol=1e-9)
    z = h36m.positions(RIG.joints, x)
    np.testing.assert_allclose(z[h36m.names.index("thorax")], [0, 0, 1450], atol=1e-9)
    np.testing.assert_allclose(z[h36m.names.index("spine")], [0, 0, 1200], atol=1e-9)
    # a rig without shoulders cannot give COCO's shoulders or the face (its frame needs them)
    joints = tuple(j for j in RIG.joints if "shoulder" not in j)
    m = coco.mask(joints)
    assert not m[coco.names.index("left_shoulder")] and not m[coco.names.index("nose")]
    assert m[coco.names.index("left_knee")]
    keep = [RIG.joints.index(j) for j in joints]
    assert np.isnan(coco.positions(joints, x[keep])[coco.names.index("nose")]).all()


# ---------------------------------------------------------------------------------------- exports
@pytest.fixture(scope="module")
def export(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object, np.ndarray]:
    world = walking_frames(40)
    cam = synthetic_camera(world[:, 0].mean(axis=0), 7000.0, (960, 540), azimuth_deg=30.0, elevation_deg=8.0,
                           dist_coeffs=np.array([-0.12, 0.03, 0.001, -0.0005, 0.0]))
    out = tmp_path_factory.mktemp("export")
    frames = np.arange(40)
    sigma = np.full((40, 25), 20.0)
    write_camera_dataset(out, cam, RIG, world, frames, 2 * frames, proxy=capsule_proxy(RIG, bone_lengths(world[0])),
                         sigma_mm=sigma)
    return out, cam, world


def test_labels_3d_reproject_to_the_coco_keypoints(export) -> None:
    out, cam, world = export
    for sub in (".", "coco17", "h36m17"):
        coco = json.loads((out / sub / COCO_FILE).read_text())
        lab = json.loads((out / sub / "labels_3d.json").read_text())
        assert lab["conventions"]["extrinsics"].startswith("X_cam = R @ X_world + t")
        kp2d = {a["image_id"]: np.array(a["keypoints"]).reshape(-1, 3) for a in coco["annotations"]}
        img = {i["id"]: i for i in lab["images"]}
        assert len(lab["annotations"]) == len(coco["annotations"]) > 0
        worst_px, worst_mm = 0.0, 0.0
        for a in lab["annotations"]:
            c = img[a["image_id"]]["camera"]
            K, dist, R, t = (np.array(c[k], float) for k in ("K", "dist", "R", "t"))
            k2 = kp2d[a["image_id"]]
            for j, (pc, pw) in enumerate(zip(a["keypoints_3d_cam"], a["keypoints_3d_world"])):
                if k2[j, 2] == 0:
                    continue
                uv = cv2.projectPoints(np.array([pc], float), np.zeros(3), np.zeros(3), K, dist)[0].ravel()
                worst_px = max(worst_px, float(np.abs(uv - k2[j, :2]).max()))
                worst_mm = max(worst_mm, float(np.abs(R @ np.array(pw) + t - np.array(pc)).max()))
            assert all(s == 20.0 for s in a["sigma_mm"])
        assert worst_px < 0.5 and worst_mm < 0.01, (sub, worst_px, worst_mm)
        z = np.load(out / sub / "labels_3d.npz")
        np.testing.assert_allclose(z["keypoints_3d_cam"], z["keypoints_3d_world"] @ z["R"].T + z["t"], atol=1e-9)
        assert z["keypoints_3d_cam"].shape[0] == len(lab["annotations"])


def _ap(gt_path: Path, sigmas: list[float], shift: tuple[int, float] | None = None) -> float:
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    with contextlib.redirect_stdout(io.StringIO()):
        gt = COCO(str(gt_path))
        dets = []
        for a in copy.deepcopy(gt.dataset["annotations"]):
            kp = a["keypoints"]
            if shift is not None and kp[3 * shift[0] + 2] > 0:
                kp[3 * shift[0]] += shift[1]
            dets.append({"image_id": a["image_id"], "category_id": 1, "keypoints": kp, "score": 1.0})
        ev = COCOeval(gt, gt.loadRes(dets), "keypoints")
        ev.params.kpt_oks_sigmas = np.array(sigmas)
        ev.evaluate()
        ev.accumulate()
        ev.summarize()
    return float(ev.stats[0])


@pytest.mark.parametrize("name, joint", [("coco17", "nose"), ("coco17", "left_eye"), ("h36m17", "head"),
                                         ("h36m17", "neck_base"), (".", None)])
def test_pycocotools_ap_is_one_on_itself_and_drops_with_a_joint_50px_off(export, name: str, joint: str | None) -> None:
    """AP 1.0 on itself; one tight-sigma joint 50 px off drops the mean OKS below 0.95 for a
    ~200 px person, so AP falls. (With 25 joints one joint moves the mean OKS too little.)"""
    out = export[0]
    meta = json.loads((out / "keypoint_meta.json").read_text())[name if name != "." else "paper25"]
    assert meta["dataset_info"]["sigmas"] == meta["sigmas"]
    assert len(meta["sigmas"]) == len(meta["keypoints"])
    path = out / name / COCO_FILE
    assert _ap(path, meta["sigmas"]) == pytest.approx(1.0)
    if joint is not None:
        assert _ap(path, meta["sigmas"], (meta["keypoints"].index(joint), 50.0)) < 0.96


def test_keypoint_meta_blocks(export) -> None:
    meta = json.loads((export[0] / "keypoint_meta.json").read_text())
    assert set(meta) == {"paper25", "coco17", "h36m17"}
    c = meta["coco17"]
    info = c["dataset_info"]["keypoint_info"]
    assert info["1"]["name"] == "left_eye" and info["1"]["swap"] == "right_eye" and info["0"]["swap"] == ""
    assert ["left_eye", "right_eye"] in c["detectron2"]["keypoint_flip_map"]
    assert len(c["detectron2"]["keypoint_connection_rules"]) == 19 == len(c["dataset_info"]["skeleton_info"])
    assert "nose" in c["approximated"] and "left_knee" not in c["approximated"]
    p = meta["paper25"]
    assert len(p["skeleton"]) == 24 and [1, 6] in [sorted(f) for f in p["flip_pairs"]]
