"""BVH reading and forward kinematics against known answers.

Known answers: frame counts/rates of the shared files (data README), an independent FK
(per-frame recursion with scipy Rotation from the Euler strings), a second BVH reader from PyPI
(bvhio) on six-channel copies, exact positions of a hand-made BVH with right-angle rotations,
and a physical fact: in the walk takes a foot is planted (toe speed < 150 mm/s) in most walking
frames; a flipped rotation sign breaks that.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wasou_ik.errors import InputError, UnitError
from wasou_ik.io import load_take
from wasou_ik.io.bvh import bvh_rate, forward_kinematics, read_bvh, read_bvh_hierarchy, write_bvh_motion
from wasou_ik.rig import load_rig

CMU_MM = 56.444


@pytest.mark.parametrize("name,frames,fps", [
    ("cmu_131/131_01.bvh", 994, 120.0), ("cmu_131/131_02.bvh", 1247, 120.0), ("cmu_131/131_03.bvh", 1102, 120.0),
    ("cmu_sword/002_08.bvh", 750, 60.0), ("cmu_sword/002_09.bvh", 517, 60.0),
])
def test_frame_counts_and_rates(shared_data, name, frames, fps):
    take = load_take(shared_data / name)
    assert take.n_frames == frames
    assert take.fps == fps
    assert take.joints == load_rig().joints
    assert take.up_axis == "z" and take.meta.source_up_axis == "y"
    assert take.valid.all()


def test_frame_time_rounding():
    assert bvh_rate(0.0083333, ".0083333") == 120.0
    assert bvh_rate(0.016667, "0.016667") == 60.0
    assert bvh_rate(1001 / 120000, "0.008342") == pytest.approx(120000 / 1001)
    assert bvh_rate(0.04, "0.04") == 25.0


def test_rotation_orders_read_per_joint(shared_data):
    hier = read_bvh_hierarchy(shared_data / "cmu_131/131_01.bvh")
    ch = dict(zip(hier.names, hier.channels))
    assert ch["Hips"] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
    assert ch["LeftKnee"] == ("Zrotation", "Yrotation", "Xrotation")
    assert ch["LeftShoulder"] == ("Zrotation", "Xrotation", "Yrotation")
    assert hier.n_channels == 6 + 3 * 30
    # End Sites become <Parent>_End joints; CMU has 5 (toes, head, fingers/thumbs are 4 more)
    ends = [n for n, e in zip(hier.names, hier.end_site) if e]
    assert {"Head_End", "LeftToe_End", "RightToe_End"} <= set(ends)
    np.testing.assert_allclose(hier.offsets[hier.names.index("Head_End")], [-0.00458, 1.63304, -0.00592])


def _independent_fk(hier, values: np.ndarray) -> np.ndarray:
    """Per frame, per joint recursion; rotations from Euler strings via scipy (intrinsic axes)."""
    out = np.zeros((values.shape[0], len(hier.names), 3))
    for f in range(values.shape[0]):
        glob_r: dict[int, Rotation] = {}
        for j, name in enumerate(hier.names):
            chans = hier.channels[j]
            vals = values[f, hier.channel_start[j]: hier.channel_start[j] + len(chans)]
            moved = hier.parents[j] >= 0 and any(c.endswith("position") for c in chans)
            t = np.zeros(3) if moved else np.array(hier.offsets[j], dtype=float)
            axes, angles = "", []
            for c, v in zip(chans, vals):
                if c.endswith("position"):
                    t["XYZ".index(c[0])] += v
                else:
                    axes += c[0].upper()
                    angles.append(v)
            local = Rotation.from_euler(axes, angles, degrees=True) if axes else Rotation.identity()
            p = hier.parents[j]
            if p < 0:
                out[f, j] = t
                glob_r[j] = local
            else:
                out[f, j] = out[f, p] + glob_r[p].apply(t)
                glob_r[j] = glob_r[p] * local
    return out


@pytest.mark.parametrize("name", ["cmu_131/131_01.bvh", "cmu_sword/002_08.bvh"])
def test_fk_matches_independent_implementation(shared_data, name):
    motion = read_bvh(shared_data / name)
    rows = motion.values[::97][:8]  # a spread of frames, cropped for speed
    mine = forward_kinematics(motion.hierarchy, rows)
    ref = _independent_fk(motion.hierarchy, rows)
    np.testing.assert_allclose(mine, ref, atol=1e-9)


_TOY = """HIERARCHY
ROOT a
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT b
  {
    OFFSET 0 10 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 0 5
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
10 0 0 90 0 0 90 0 0
"""


def test_fk_exact_on_right_angles(tmp_path):
    path = tmp_path / "toy.bvh"
    path.write_text(_TOY)
    motion = read_bvh(path)
    assert motion.hierarchy.names == ("a", "b", "b_End")
    assert motion.fps == 2.0
    pos = forward_kinematics(motion.hierarchy, motion.values)
    # frame 0: rest pose, root at offset (1,2,3)
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 12, 3], [1, 12, 8]], atol=1e-12)
    # frame 1: root moved +10 x, turned +90 deg about z: (0,10,0) -> (-10,0,0);
    # b turned +90 about its x: (0,0,5) -> (0,-5,0), then the root's z turn -> (5,0,0)
    np.testing.assert_allclose(pos[1], [[11, 2, 3], [1, 2, 3], [6, 2, 3]], atol=1e-12)


def _bvhio_positions(path: Path, frames: list[int]) -> dict[str, np.ndarray]:
    """World positions ``(len(frames), 3)`` per joint name, as the bvhio package reads the file."""
    bvhio = pytest.importorskip("bvhio")
    root = bvhio.readAsHierarchy(str(path))
    out: dict[str, list] = {}
    for f in frames:
        root.loadPose(f)
        for joint, _, _ in root.layout():
            out.setdefault(joint.Name, []).append(np.array(joint.PositionWorld, dtype=float))
    return {k: np.array(v) for k, v in out.items()}


def test_six_channel_copy_reads_as_the_original(shared_data, tmp_path):
    """MotionBuilder-style: every joint carries position channels equal to its OFFSET (Blender's reading)."""
    from wasou_ik.bones import bone_lengths

    original = shared_data / "cmu_131/131_01.bvh"
    motion = read_bvh(original)
    six = motion.with_position_channels()
    assert all(len(c) == 6 for c, e in zip(six.hierarchy.channels, six.hierarchy.end_site) if not e)
    path = write_bvh_motion(six, tmp_path / "six.bvh")
    a, b = load_take(original), load_take(path)
    femur = bone_lengths(b, load_rig())["left_knee"].median_mm
    assert 397.0 <= femur <= 417.0  # adding OFFSET and channel again gives 818 mm
    assert b.meta.map == "cmu" and b.joints == a.joints
    np.testing.assert_allclose(b.positions, a.positions, atol=0.01, rtol=0)
    # the second reader on the same file, every named joint, three spread frames
    frames = [0, 400, 900]
    ref = _bvhio_positions(path, frames)
    mine = forward_kinematics(six.hierarchy, six.values[frames])
    names = [n for n in six.hierarchy.names if n in ref]
    assert len(names) == 31  # every joint but the End Sites
    for n in names:
        np.testing.assert_allclose(mine[:, six.hierarchy.names.index(n)] * CMU_MM, ref[n] * CMU_MM, atol=0.01)


def test_position_channels_replace_the_offset(shared_data, tmp_path):
    """A knee position channel 10 % longer than its OFFSET moves the knee (bvhio agrees): the
    channel is the local position, neither ignored nor added to the OFFSET."""
    six = read_bvh(shared_data / "cmu_131/131_01.bvh").with_position_channels()
    h = six.hierarchy
    k = h.names.index("LeftKnee")
    values = six.values[:5].copy()
    values[:, h.channel_start[k]: h.channel_start[k] + 3] *= 1.1
    from dataclasses import replace

    path = write_bvh_motion(replace(six, values=values), tmp_path / "longer.bvh")
    pos = forward_kinematics(h, values)
    femur = np.linalg.norm(pos[:, k] - pos[:, h.names.index("LeftHip")], axis=1)
    np.testing.assert_allclose(femur, 1.1 * np.linalg.norm(h.offsets[k]), rtol=1e-9)
    ref = _bvhio_positions(path, [0, 4])
    for n in ("LeftKnee", "LeftAnkle", "LeftToe", "RightWrist", "Head"):
        np.testing.assert_allclose(pos[[0, 4], h.names.index(n)] * CMU_MM, ref[n] * CMU_MM, atol=0.01)


def test_written_motion_reads_back_exactly(shared_data, tmp_path):
    motion = read_bvh(shared_data / "cmu_sword/002_08.bvh")
    back = read_bvh(write_bvh_motion(motion, tmp_path / "copy.bvh"))
    assert back.hierarchy.names == motion.hierarchy.names
    assert back.hierarchy.channels == motion.hierarchy.channels
    np.testing.assert_array_equal(back.hierarchy.offsets, motion.hierarchy.offsets)
    np.testing.assert_array_equal(back.values, motion.values)
    assert back.fps == motion.fps


def _planted_share(pos_mm: np.ndarray, names, fps: float) -> float:
    """Share of walking frames (hip speed > 300 mm/s) in which some toe moves < 150 mm/s."""
    speed = {n: np.linalg.norm(np.diff(pos_mm[:, names.index(n)], axis=0), axis=1) * fps
             for n in ("Hips", "LeftToe", "RightToe")}
    walking = speed["Hips"] > 300.0
    planted = np.minimum(speed["LeftToe"], speed["RightToe"]) < 150.0
    assert walking.mean() > 0.3  # the takes do walk
    return float(planted[walking].mean())


@pytest.mark.parametrize("name", ["131_01", "131_02"])
def test_walk_has_a_planted_foot_and_a_sign_flip_breaks_it(shared_data, name):
    motion = read_bvh(shared_data / f"cmu_131/{name}.bvh")
    hier = motion.hierarchy
    good = _planted_share(forward_kinematics(hier, motion.values) * CMU_MM, list(hier.names), motion.fps)
    assert good > 0.45
    flipped = motion.values.copy()
    for j, chans in enumerate(hier.channels):
        for k, c in enumerate(chans):
            if j > 0 and c == "Xrotation":
                flipped[:, hier.channel_start[j] + k] *= -1.0
    bad = _planted_share(forward_kinematics(hier, flipped) * CMU_MM, list(hier.names), motion.fps)
    assert bad < 0.5 * good


def test_zero_length_bones_coincide(shared_data):
    motion = read_bvh(shared_data / "cmu_131/131_01.bvh")
    pos = forward_kinematics(motion.hierarchy, motion.values[:50])
    names = list(motion.hierarchy.names)
    np.testing.assert_allclose(pos[:, names.index("LHipJoint")], pos[:, names.index("Hips")], atol=1e-12)
    np.testing.assert_allclose(pos[:, names.index("lowerneck")], pos[:, names.index("Chest2")], atol=1e-12)


@pytest.mark.parametrize("pair", [("cmu_131/131_01.bvh", "cmu_131/131_02.bvh"),
                                  ("cmu_sword/002_08.bvh", "cmu_sword/002_09.bvh")])
def test_pair_has_the_same_bone_lengths(shared_data, pair):
    from wasou_ik.bones import bone_lengths

    rig = load_rig()
    a, b = (bone_lengths(load_take(shared_data / p), rig) for p in pair)
    assert set(a) == set(b) and len(a) == 24
    for child in a:
        # one bone of the iClone map (neck -> head) spans the twist joint NeckTwist02 and is not
        # rigid (spread ~0.8 mm); every rigid bone agrees to 1e-6 mm
        rigid = a[child].spread_mm < 1e-6 and b[child].spread_mm < 1e-6
        tol = 1e-6 if rigid else 0.5
        assert a[child].median_mm == pytest.approx(b[child].median_mm, abs=tol), child
    assert sum(a[c].spread_mm < 1e-6 for c in a) >= 23


def test_cmu_femur_is_offset_times_cmu_unit(shared_data):
    from wasou_ik.bones import bone_lengths

    take = load_take(shared_data / "cmu_131/131_01.bvh")
    femur = bone_lengths(take, load_rig())["left_knee"].median_mm
    assert femur == pytest.approx(np.hypot(2.49329, 6.85026) * CMU_MM, rel=1e-9)  # LeftKnee OFFSET
    assert take.meta.unit == "cmu" and take.meta.map == "cmu"


def test_no_tpose_in_these_files(shared_data):
    # The data README says frame 0 of the sword takes is a prepended T-pose; the files' frame 0
    # moves on smoothly into frame 1 with the arms down, so none is recorded.
    for name in ("cmu_sword/002_08.bvh", "cmu_131/131_01.bvh"):
        assert load_take(shared_data / name).meta.tpose_frames == ()


# ----------------------------------------------------------------------------- bad input
def _copy(shared_data, tmp_path, edit) -> Path:
    text = (shared_data / "cmu_131/131_01.bvh").read_text()
    out = tmp_path / "bad.bvh"
    out.write_text(edit(text))
    return out


def test_frame_count_disagrees(shared_data, tmp_path):
    path = _copy(shared_data, tmp_path, lambda t: t.replace("Frames: 994", "Frames: 1000"))
    with pytest.raises(InputError, match=r"bad\.bvh: Frames: header says 1000 frames, data has 994 rows"):
        read_bvh(path)


def test_channel_count_disagrees_with_data(shared_data, tmp_path):
    def drop_value(t):
        lines = t.split("\n")
        i = lines.index("MOTION") + 3 + 5  # frame 5
        lines[i] = " ".join(lines[i].split()[:-1])
        return "\n".join(lines)

    path = _copy(shared_data, tmp_path, drop_value)
    with pytest.raises(InputError, match=r"MOTION frame 5: row has 95 values, the hierarchy declares 96 channels"):
        read_bvh(path)


def test_channel_count_disagrees_with_names(shared_data, tmp_path):
    path = _copy(shared_data, tmp_path,
                 lambda t: t.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 4 Zrotation Yrotation Xrotation", 1))
    with pytest.raises(InputError, match=r"CHANNELS 4 lists .* not a channel name"):
        read_bvh(path)


def test_wrong_unit_is_rejected_with_a_suggestion(shared_data):
    with pytest.raises(UnitError, match=r"femur .*\(pass unit=cmu\)"):
        load_take(shared_data / "cmu_131/131_01.bvh", unit="mm")
    with pytest.raises(UnitError, match=r"pass unit=cm"):
        load_take(shared_data / "cmu_sword/002_08.bvh", unit="m")


def test_unknown_unit(shared_data):
    with pytest.raises(UnitError, match="unknown length unit 'furlong'"):
        load_take(shared_data / "cmu_131/131_01.bvh", unit="furlong")


def test_raw_bvh_without_unit_asks_for_one(shared_data):
    with pytest.raises(UnitError, match="does not state its length unit"):
        load_take(shared_data / "cmu_131/131_01.bvh", name_map="none")
    raw = load_take(shared_data / "cmu_131/131_01.bvh", name_map="none", unit="cmu")
    assert raw.n_joints == 38 and "Head_End" in raw.joints and raw.rig == ""


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"nope\.bvh: file: not found"):
        load_take(tmp_path / "nope.bvh")


def test_partial_position_channels_follow_blender(tmp_path):
    """A non-root joint with only a Yposition channel: Blender keys location = channels - OFFSET
    with the missing channels 0, so the joint sits at (0, y, 0) in its parent, not at its OFFSET."""
    path = tmp_path / "partial.bvh"
    path.write_text("""HIERARCHY
ROOT a
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT b
  {
    OFFSET 4 5 6
    CHANNELS 2 Yposition Zrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.5
10 0 0 7 90
""")
    motion = read_bvh(path)
    pos = forward_kinematics(motion.hierarchy, motion.values)
    np.testing.assert_allclose(pos[0], [[10, 0, 0], [10, 7, 0], [10, 8, 0]], atol=1e-12)


# ------------------------------------------------------------------------ rotation channel sanity
def _arm_bvh(path: Path, yaw: np.ndarray, elbow: np.ndarray, fps: float) -> Path:
    """A generated two-joint BVH: root (position + ZYX rotation, Zrotation = ``yaw``) and an
    elbow whose Zrotation is ``elbow`` (degrees per frame)."""
    rows = [f"0 90 0 {float(y)!r} 10 5 {float(e)!r} 20 -3" for y, e in zip(yaw, elbow)]
    path.write_text(f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LeftForeArm
  {{
    OFFSET 0 30 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {{
      OFFSET 0 25 0
    }}
  }}
}}
MOTION
Frames: {len(rows)}
Frame Time: {1.0 / fps:.7f}
""" + "\n".join(rows) + "\n")
    return path


def test_bvh_rotation_limits_are_derived_and_the_shared_files_pass(shared_data):
    """Every shared BVH reads; its largest rotation step stays under the bound at its own rate."""
    from wasou_ik.io.bvh import MAX_ANGLE_DEG, max_rotation_step_deg

    assert MAX_ANGLE_DEG * 2.0 ** -52 == pytest.approx(1e-6)  # float64 spacing at the bound
    assert np.spacing(MAX_ANGLE_DEG) == pytest.approx(1e-6, rel=0.5)
    assert max_rotation_step_deg(120.0) == pytest.approx(540.0 + 10000.0 / 120.0)
    files = sorted(shared_data.glob("*/*.bvh"))
    assert len(files) >= 11
    for f in files:
        m = read_bvh(f)
        rot = [m.hierarchy.channel_start[j] + k for j, ch in enumerate(m.hierarchy.channels)
               for k, c in enumerate(ch) if c.lower().endswith("rotation")]
        step = np.abs(np.diff(m.values[:, rot], axis=0)).max()
        assert step < max_rotation_step_deg(m.fps) - 200.0, f  # 339° at most (131_01, 120 fps)


def test_unwrapped_wrapped_and_branch_switched_angles_are_kept(tmp_path):
    """Three turns of the root unwrapped (to 1080°), the same wrapped to ±180° (steps of ~358°)
    and an elbow switching Euler branch: read, and the same positions as the plain motion."""
    n = 240
    yaw = np.linspace(0.0, 1080.0, n)
    elbow = 40.0 * np.sin(np.linspace(0, 6, n))
    plain = read_bvh(_arm_bvh(tmp_path / "unwrapped.bvh", yaw, elbow, 120.0))
    wrapped = read_bvh(_arm_bvh(tmp_path / "wrapped.bvh", (yaw + 180.0) % 360.0 - 180.0, elbow, 120.0))
    assert np.abs(np.diff(wrapped.values[:, 3])).max() > 350.0
    p0 = forward_kinematics(plain.hierarchy, plain.values)
    np.testing.assert_allclose(forward_kinematics(wrapped.hierarchy, wrapped.values), p0, atol=1e-9)
    # the elbow's other Euler branch (Z X Y: (a, b, c) -> (a + 180, 180 - b, c + 180)) on every other frame
    flip = wrapped.values.copy()
    flip[1::2, 6:9] = np.column_stack([flip[1::2, 6] + 180.0, 180.0 - flip[1::2, 7], flip[1::2, 8] + 180.0])
    np.testing.assert_allclose(forward_kinematics(wrapped.hierarchy, flip), p0, atol=1e-9)
    lines = [" ".join(repr(float(v)) for v in row) for row in flip]
    text = (tmp_path / "wrapped.bvh").read_text().split("Frame Time")[0]
    (tmp_path / "flip.bvh").write_text(text + f"Frame Time: {1 / 120:.7f}\n" + "\n".join(lines) + "\n")
    np.testing.assert_array_equal(read_bvh(tmp_path / "flip.bvh").values, flip)


@pytest.mark.parametrize("value, fps, channel, frame, problem", [
    ("nan", 120.0, "LeftForeArm: Zrotation", 7, "value nan is not finite"),
    ("inf", 120.0, "Hips: Zrotation", 7, "value inf is not finite"),
    ("1e12", 120.0, "LeftForeArm: Zrotation", 7, "1e+12° is beyond ±4.5e+09°"),
    ("1e6", 120.0, "LeftForeArm: Zrotation", 7, "changes by 999980° from frame 6, more than any joint turns in "
                                                 "one frame at 120 fps (at most 623°"),
    ("720", 120.0, "LeftForeArm: Zrotation", 7, "changes by 700° from frame 6"),
])
def test_absurd_rotation_value_refused_in_one_line(tmp_path, value, fps, channel, frame, problem):
    n = 20
    yaw, elbow = np.linspace(0.0, 30.0, n), np.full(n, 20.0)
    path = _arm_bvh(tmp_path / "bad.bvh", yaw, elbow, fps)
    lines = path.read_text().splitlines()
    row = lines.index(f"0 90 0 {float(yaw[7])!r} 10 5 20.0 20 -3")
    cells = lines[row].split()
    cells[3 if channel.startswith("Hips") else 6] = value
    lines[row] = " ".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as exc:
        read_bvh(path)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"{path}: joint {channel}: frame {frame}: ") and problem in msg, msg
    with pytest.raises(InputError):
        load_take(path, unit="cm")


def test_the_step_bound_follows_the_rate(tmp_path):
    """A 700° step between frames: no joint turns so far in 1/120 s, but in 1/10 s it could."""
    n = 20
    elbow = np.full(n, 20.0)
    elbow[10:] += 700.0
    with pytest.raises(InputError, match=r"joint LeftForeArm: Zrotation: frame 10: changes by 700°"):
        read_bvh(_arm_bvh(tmp_path / "fast.bvh", np.zeros(n), elbow, 120.0))
    assert read_bvh(_arm_bvh(tmp_path / "slow.bvh", np.zeros(n), elbow, 10.0)).values[10, 6] == 720.0
