"""Name maps: shipped maps, recognition from a file's names, and map errors."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik.errors import InputError, RigMismatchError, UnitError
from wasou_ik.io import load_take, read_points
from wasou_ik.name_map import load_name_map, recognise_map, shipped_maps
from wasou_ik.rig import load_rig

RIG = load_rig()


def test_shipped_maps_cover_the_rig():
    assert set(shipped_maps()) >= {"cmu", "iclone", "plug-in-gait"}
    for name in ("cmu", "iclone", "plug-in-gait"):
        nmap = load_name_map(name)
        assert list(nmap.joints) and set(nmap.joints) == set(RIG.joints), name
    assert load_name_map("cmu").unit == "cmu" and load_name_map("iclone").unit == "cm"


@pytest.mark.parametrize("name,expected", [
    ("cmu_131/131_03.bvh", "cmu"), ("cmu_sword/002_09.bvh", "iclone"),
    ("c3d_pig/PiG_Motion-FlatFoot-Full.c3d", "plug-in-gait"), ("c3d_pig/FunctionalWalk.c3d", "plug-in-gait"),
])
def test_recognition_from_the_files_names(shared_data, name, expected):
    pts = read_points(shared_data / name)
    choice = recognise_map(pts.names, RIG.joints, RIG.name, pts.source)
    assert choice.name == expected
    assert f"recognised the {expected} naming" in choice.reason


def test_identity_when_the_file_has_the_rig_joints():
    choice = recognise_map(list(RIG.joints) + ["extra"], RIG.joints, RIG.name, "x")
    assert choice.map is None and choice.name == "identity"


def test_no_map_fits_lists_missing_and_present():
    names = ["Hips", "LeftHip", "LeftKnee"]
    with pytest.raises(RigMismatchError, match=r"no shipped name map fits; closest is 'cmu', which needs .*RightKnee.*; "
                                                r"the file has: Hips, LeftHip, LeftKnee"):
        recognise_map(names, RIG.joints, RIG.name, "few.bvh")


def test_map_naming_a_joint_the_file_lacks(shared_data, tmp_path):
    user = tmp_path / "studio.toml"  # the shipped cmu map with a typo
    lines = ['name = "studio"', 'unit = "cmu"', 'up_axis = "y"', "[joints]"]
    for joint, src in load_name_map("cmu").joints.items():
        lines.append(f'{joint} = "{"LeftKnie" if src == "LeftKnee" else src}"')
    user.write_text("\n".join(lines) + "\n")
    with pytest.raises(RigMismatchError) as exc:
        load_take(shared_data / "cmu_131/131_01.bvh", name_map=user)
    msg = str(exc.value)
    assert "131_01.bvh: joints: map 'studio' needs LeftKnie (for left_knee), which the file lacks" in msg
    assert "the file has: Hips, LHipJoint, LeftHip, LeftKnee" in msg


def test_user_map_with_formulas_on_bvh(shared_data, tmp_path):
    user = tmp_path / "mid.toml"
    lines = ['name = "mid"', 'unit = "cmu"', "[joints]"]
    for joint, src in load_name_map("cmu").joints.items():
        if joint == "lower_spine":  # a point halfway up to Chest instead of the zero-length bone
            lines.append('lower_spine = { along = ["Hips", "Chest"], t = 0.5 }')
        else:
            lines.append(f'{joint} = "{src}"')
    user.write_text("\n".join(lines) + "\n")
    a = load_take(shared_data / "cmu_131/131_01.bvh", name_map=user)
    b = load_take(shared_data / "cmu_131/131_01.bvh")
    np.testing.assert_allclose(a.joint("lower_spine"), 0.5 * (b.joint("hip") + b.joint("middle_spine")), atol=1e-9)
    assert a.meta.map == "mid" and a.meta.source_up_axis == "y"  # BVH convention when the map is silent


def test_unknown_map_rig_and_units(shared_data, tmp_path):
    with pytest.raises(InputError, match=r"name map: map: unknown name map 'vicon2'; shipped: cmu, iclone, mixamo, plug-in-gait, second-life, vrm"):
        load_take(shared_data / "cmu_131/131_01.bvh", name_map="vicon2")
    with pytest.raises(InputError, match=r"^rig: rig: unknown rig 'paper26'"):
        load_take(shared_data / "cmu_131/131_01.bvh", rig="paper26")
    bad = tmp_path / "u.toml"
    bad.write_text('unit = "cubits"\n[joints]\nhip = "Hips"\n')
    with pytest.raises(UnitError, match=r"u\.toml: unit: unknown length unit 'cubits'"):
        load_name_map(bad)


def test_map_missing_rig_joints(shared_data, tmp_path):
    small = tmp_path / "small.toml"
    small.write_text('unit = "cmu"\n[joints]\nhip = "Hips"\nhead = "Head"\n')
    with pytest.raises(RigMismatchError, match=r"small\.toml: joints: map 'small' does not define rig joints right_pelvis"):
        load_take(shared_data / "cmu_131/131_01.bvh", name_map=small)
