"""The standard joint sets on a rig with other joint names: names carried over by body role."""

import json

import numpy as np
import pytest

from test_rig_ik_data import RENAME, _renamed_rig_text
from wasou_ik.camera.joint_sets import load_joint_set
from wasou_ik.rig import load_rig
from wasou_ik.roles import role_joints


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    path = tmp_path_factory.mktemp("rig") / "studio25.toml"
    path.write_text(_renamed_rig_text(), encoding="utf-8")
    return load_rig(path)


def test_roles_give_the_same_body_points_on_both_rigs(studio):
    p25 = role_joints(load_rig("paper25"))
    assert role_joints(studio) == {k: RENAME[v] for k, v in p25.items()}
    # the studio's "RightShoulder" is paper25's right clavicle: a name rule would take the wrong joint
    assert role_joints(studio)["right_arm_top"] == "RightArm"


@pytest.mark.parametrize("name", ["coco17", "h36m17"])
def test_a_standard_set_on_a_renamed_rig_gives_the_same_keypoints(studio, name):
    p25 = load_rig("paper25")
    js = load_joint_set(name)
    assert js.on_rig(p25) is js and js.on_rig(p25).mapped == ""
    on = js.on_rig(studio)
    assert on.mask(studio.joints).all() and js.mask(p25.joints).all()
    assert "carried onto rig studio25 by body role" in on.mapped and "right_shoulder -> RightArm" in on.mapped
    rng = np.random.default_rng(3)
    x = rng.normal(0.0, 300.0, (7, len(p25.joints), 3))  # any positions: the two sets are the same sums
    y = x[:, [p25.joints.index({v: k for k, v in RENAME.items()}[j]) for j in studio.joints]]
    np.testing.assert_array_equal(on.positions(studio.joints, y), js.positions(p25.joints, x))


def test_a_joint_whose_role_the_rig_lacks_is_masked_alone(tmp_path):
    text = _renamed_rig_text()
    rig = load_rig(_write(tmp_path, text))
    js = load_joint_set("coco17")
    legs_only = js.on_rig(rig)
    assert legs_only.mask(rig.joints).all()  # every coco17 joint has its role on the studio rig
    # a set naming a joint whose role a rig lacks keeps the name: that joint alone is masked
    from dataclasses import replace

    odd = replace(js, joints=js.joints[:1] + (replace(js.joints[1], weights=(("middle_spine", 1.0),)),) + js.joints[2:])
    mask = odd.on_rig(rig).mask(rig.joints)
    assert not mask[1] and mask[0] and mask[2:].all()
    assert "no such role on studio25: middle_spine" in odd.on_rig(rig).mapped


def _write(tmp_path, text):
    p = tmp_path / "studio25.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_the_camera_dataset_of_a_renamed_rig_has_the_same_coco_keypoints(studio, tmp_path, caplog):
    from test_camera_dataset import RIG, walking_frames
    from wasou_ik.camera import synthetic_camera
    from wasou_ik.camera.dataset import COCO_FILE, write_camera_dataset

    world = walking_frames(12)
    cam = synthetic_camera(world[:, 0].mean(axis=0), 7000.0, (960, 540), azimuth_deg=30.0, elevation_deg=8.0)
    frames = np.arange(12)
    back = {v: k for k, v in RENAME.items()}
    renamed = world[:, [RIG.joints.index(back[j]) for j in studio.joints]]
    write_camera_dataset(tmp_path / "p25", cam, RIG, world, frames, frames)
    with caplog.at_level("WARNING"):
        write_camera_dataset(tmp_path / "studio", cam, studio, renamed, frames, frames)
    assert any("coco17: paper25 joint names carried onto rig studio25 by body role" in r.getMessage()
               for r in caplog.records)
    for name in ("coco17", "h36m17"):
        a = json.loads((tmp_path / "p25" / name / COCO_FILE).read_text())
        b = json.loads((tmp_path / "studio" / name / COCO_FILE).read_text())
        assert len(a["annotations"]) == len(b["annotations"]) == 12
        for x, y in zip(a["annotations"], b["annotations"]):
            np.testing.assert_allclose(x["keypoints"], y["keypoints"], atol=1e-9)
        meta = json.loads((tmp_path / "studio" / "keypoint_meta.json").read_text())
        assert meta[name]["mapped"].startswith(f"{name}: paper25 joint names carried onto rig studio25")
        assert all(meta[name]["mask"])
