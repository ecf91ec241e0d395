"""C3D reading and Plug-in-Gait markers -> joints against Vicon's own model outputs.

Known answers: the files' header rate and frame count (read here with ezc3d directly),
residual < 0 = missing, and the Plug-in-Gait segment origins Vicon Nexus wrote into the same
files: femur proximal point L/RFEP = hip joint centre, femur origin L/RFEO = knee joint centre,
tibia origin L/RTIO = ankle joint centre, humerus origin L/RHUO = elbow centre, clavicle origin
L/RCLO = shoulder centre, radius origin L/RRAO = wrist centre, foot/toe origins L/RFOO, L/RTOO.
"""

from __future__ import annotations

import ezc3d
import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.io import load_take
from wasou_ik.io.c3d import read_c3d
from wasou_ik.markers import rigid_fill

PIG = "c3d_pig/PiG_Motion-FlatFoot-Full.c3d"
WALK = "c3d_pig/FunctionalWalk.c3d"


@pytest.mark.parametrize("name,rate,frames", [(PIG, 100.0, 315), (WALK, 120.0, 438)])
def test_rate_and_frames_from_header(shared_data, name, rate, frames):
    header = ezc3d.c3d(str(shared_data / name))["header"]["points"]
    assert header["frame_rate"] == rate
    assert header["last_frame"] - header["first_frame"] + 1 == frames
    take = load_take(shared_data / name)
    assert (take.n_frames, take.fps) == (frames, rate)
    assert take.meta.map == "plug-in-gait" and take.meta.unit == "mm"
    assert take.meta.c3d_first_frame == header["first_frame"]


def test_negative_residual_is_missing(shared_data):
    pts = read_c3d(shared_data / PIG)
    raw = ezc3d.c3d(str(shared_data / PIG))
    labels = [s.strip() for s in raw["parameters"]["POINT"]["LABELS"]["value"]]
    res = raw["data"]["meta_points"]["residuals"][0, labels.index("LFHD")]
    lfhd = pts.positions[:, pts.names.index("LFHD")]
    np.testing.assert_array_equal(np.isnan(lfhd[:, 0]), res < 0)
    assert np.isnan(lfhd[:, 0]).sum() == 30  # LFHD is lost in frames 0-29
    # angles, forces, moments and powers are not positions and are left out
    assert "LHipAngles" not in pts.names and "LKneeMoment" not in pts.names
    assert pts.parameters["LKneeWidth"] == 105.0


# agreement with Vicon's model outputs, median / 95th percentile (mm)
_REFS = [
    ("left_pelvis", "LFEP", 1.5, 1.5), ("right_pelvis", "RFEP", 1.5, 1.5),
    ("left_knee", "LFEO", 1.5, 1.5), ("right_knee", "RFEO", 1.5, 1.5),
    ("left_ankle", "LTIO", 1.5, 1.5), ("right_ankle", "RTIO", 1.5, 1.5),
    ("left_shoulder", "LCLO", 1.5, 1.5), ("right_shoulder", "RCLO", 1.5, 1.5),
    ("left_elbow", "LHUO", 1.5, 1.5), ("right_elbow", "RHUO", 1.5, 1.5),
    ("left_wrist", "LRAO", 1.5, 1.5), ("right_wrist", "RRAO", 1.5, 1.5),
    # Plug-in-Gait's foot and toe origins are not the rig's toe joints; they stay close
    ("left_toe_base", "LFOO", 25.0, 30.0), ("right_toe_base", "RFOO", 25.0, 30.0),
    ("left_toe_end", "LTOO", 30.0, 35.0), ("right_toe_end", "RTOO", 30.0, 35.0),
]


@pytest.mark.parametrize("name", [PIG, WALK])
def test_joint_centres_agree_with_plug_in_gait_outputs(shared_data, name):
    take = load_take(shared_data / name)
    ref = read_c3d(shared_data / name)
    checked = 0
    for joint, label, med_tol, p95_tol in _REFS:
        if label not in ref.names:
            continue
        err = np.linalg.norm(take.joint(joint) - ref.positions[:, ref.names.index(label)], axis=1)
        err = err[np.isfinite(err)]
        assert err.size > 0.9 * take.n_frames, joint
        assert np.median(err) < med_tol, (joint, np.median(err))
        assert np.percentile(err, 95) < p95_tol, (joint, np.percentile(err, 95))
        checked += 1
    assert checked == (16 if name == PIG else 10)


def test_hjc_in_functional_walk_is_exact(shared_data):
    """With the subject's PROCESSING parameters and 14 mm markers the Davis HJC is Vicon's to 0.01 mm."""
    take = load_take(shared_data / WALK)
    ref = read_c3d(shared_data / WALK)
    for joint, label in (("left_pelvis", "LFEP"), ("right_knee", "RFEO"), ("left_ankle", "LTIO")):
        err = np.linalg.norm(take.joint(joint) - ref.positions[:, ref.names.index(label)], axis=1)
        assert np.nanmax(err) < 0.01, joint


def test_pig_motion_is_exact_with_16_mm_markers(shared_data):
    """PiG_Motion states no marker diameter; with 16 mm markers (radius 8) instead of the default
    14 mm, every centre Plug-in-Gait defines matches Vicon's to 0.01 mm: the 1 mm above is the
    marker radius, not the formulas."""
    from wasou_ik.markers import joints_from_points
    from wasou_ik.name_map import load_name_map

    nmap = load_name_map("plug-in-gait")
    pts = read_c3d(shared_data / PIG)
    params = {**nmap.parameters, **pts.parameters, "MarkerRadius": 8.0}
    joints = joints_from_points(nmap.definitions, pts.as_dict(), params)
    for joint, label, _, _ in _REFS[:12]:
        err = np.linalg.norm(joints[joint] - pts.positions[:, pts.names.index(label)], axis=1)
        assert np.nanmax(err) < 0.01, (joint, np.nanmax(err))


def test_head_survives_the_lost_lfhd_by_rigid_fill(shared_data):
    take = load_take(shared_data / PIG)
    ref = read_c3d(shared_data / PIG)
    head = take.joint("head")
    assert np.isfinite(head).all()  # LFHD is lost in frames 0-29, the head is not
    pts = {n: ref.positions[:, ref.names.index(n)] for n in ("LFHD", "RFHD", "LBHD", "RBHD")}
    full = np.mean(list(pts.values()), axis=0)
    ok = np.isfinite(full[:, 0])
    np.testing.assert_allclose(head[ok], full[ok])  # the plain centroid where all four exist
    # leave-out check of the fill: hide LFHD in frames 30-99 where it was measured, rebuild it
    hidden = pts["LFHD"].copy()
    hidden[30:100] = np.nan
    rebuilt = rigid_fill(hidden, pts["RFHD"], pts["LBHD"], pts["RBHD"])
    err = np.linalg.norm(rebuilt[30:100] - pts["LFHD"][30:100], axis=1)
    assert np.median(err) < 3.0 and err.max() < 25.0
    np.testing.assert_array_equal(rebuilt[100:], pts["LFHD"][100:])  # measured samples untouched


def test_untracked_upper_body_is_missing_not_zero(shared_data):
    take = load_take(shared_data / WALK)
    miss = take.missing_fraction()
    assert miss["head"] == 1.0 and miss["left_wrist"] == 1.0 and miss["neck"] == 1.0
    assert miss["left_knee"] == 0.0 and miss["hip"] == 0.0
    assert not np.any(take.positions == 0.0)


def test_c3d_rejected_by_ezc3d(tmp_path):
    bad = tmp_path / "bad.c3d"
    bad.write_bytes(b"this is not a c3d file at all" * 20)
    with pytest.raises(InputError, match=r"bad\.c3d: c3d: not a C3D file"):
        load_take(bad)


def test_c3d_with_unknown_processor_rejected_by_ezc3d(shared_data, tmp_path):
    data = bytearray((shared_data / PIG).read_bytes())
    pblock = data[0]
    data[(pblock - 1) * 512 + 3] = 99  # processor type: neither Intel (84), DEC (85) nor MIPS (86)
    bad = tmp_path / "garbled.c3d"
    bad.write_bytes(bytes(data))
    with pytest.raises(InputError, match=r"garbled\.c3d: c3d: ezc3d cannot read it"):
        load_take(bad)


def test_truncated_c3d_rejected(shared_data, tmp_path):
    bad = tmp_path / "cut.c3d"
    bad.write_bytes((shared_data / PIG).read_bytes()[:5000])
    with pytest.raises(InputError, match=r"cut\.c3d: c3d: truncated: the header promises 315 frames"):
        load_take(bad)


def test_zero_gaps_are_missing_whatever_the_residual(shared_data, tmp_path, capsys):
    """A C3D written by the project (ezc3d) with gaps stored as (0, 0, 0) and residual 0, as
    Qualisys writes them: they read as missing, and ``inspect`` reports them."""
    import json

    from wasou_ik.cli import main
    from wasou_ik.ik.export import write_c3d
    from wasou_ik.ik.result import Reconstruction

    walk = load_take(shared_data / "cmu_131/131_01.bvh").crop(100, 160)
    pos = walk.positions.copy()
    j = walk.joints.index("left_wrist")
    pos[10:25, j] = 0.0       # a 15-frame gap of one joint
    pos[40] = 0.0             # one frame with every joint lost
    n = len(pos)
    rec = Reconstruction(joints=walk.joints, positions=pos, frames=walk.frames, fps=walk.fps, q=np.zeros((n, 0)),
                         status=np.zeros(n, dtype=np.int64), visible_joints=(), visible_error_mm=np.zeros((n, 0)),
                         d_mm=5.0)
    path = write_c3d(rec, tmp_path / "zero_gaps.c3d")
    raw = ezc3d.c3d(str(path))["data"]["meta_points"]["residuals"][0]
    assert (raw >= 0).all()  # the residual does not mark these gaps
    pts = read_c3d(path)
    got = pts.positions[:, pts.names.index("left_wrist")]
    expect = np.zeros(n, dtype=bool)
    expect[10:25] = True
    expect[40] = True
    np.testing.assert_array_equal(np.isnan(got).all(axis=1), expect)
    assert pts.meta["c3d_zero_samples"]["left_wrist"] == 16 and pts.meta["c3d_zero_samples"]["head"] == 1
    take = load_take(path)
    assert take.first_frame == 100 and take.n_frames == 60
    assert take.missing_fraction()["left_wrist"] == pytest.approx(16 / 60)
    ok = ~np.isnan(take.positions[..., 0])
    np.testing.assert_allclose(take.positions[ok], walk.positions[ok], atol=1e-3)  # float32 storage
    assert main(["inspect", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["c3d_zero_samples"]["left_wrist"] == 16 and len(info["c3d_zero_samples"]) == 25
    assert info["missing_fraction"]["left_wrist"] == pytest.approx(16 / 60, abs=1e-6)
    assert main(["inspect", str(path)]) == 0
    assert "C3D zero gaps 40 samples at exactly (0, 0, 0) in 25 points" in capsys.readouterr().out
