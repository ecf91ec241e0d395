"""The one NPZ layout (wasou_ik.io.npz_format): every writer and reader goes through it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.ik.export import read_npz, write_npz
from wasou_ik.ik.result import Reconstruction
from wasou_ik.io import load_motion, load_take, save_take
from wasou_ik.io.npz_format import read_motion_npz, write_motion_npz
from wasou_ik.rig import load_rig
from wasou_ik.take import Take

ROOT = Path(__file__).resolve().parents[1]


def _take(n: int = 6, first: int = 200) -> Take:
    rig = load_rig()
    rng = np.random.default_rng(1)
    pos = rng.normal(0.0, 300.0, (n, len(rig.joints), 3)) + [0.0, 0.0, 1000.0]
    pos[1, 3] = np.nan
    filled = np.zeros(pos.shape[:2], bool)
    filled[2:4, 5] = True
    return Take(rig.joints, pos, 60.0, source="synthetic", first_frame=first, rig=rig.name, filled=filled)


def test_take_npz_keeps_filled_samples_frames_and_nan(tmp_path):
    take = _take()
    back = load_take(save_take(take, tmp_path / "t.npz"))
    assert back.frames.tolist() == list(range(200, 206)) and back.rig == "paper25"
    np.testing.assert_array_equal(back.positions, take.positions)  # NaN included
    np.testing.assert_array_equal(back.filled, take.filled)
    assert back.filled.sum() == 2 and back.measured.sum() == take.measured.sum()


def test_filled_mask_follows_a_name_map(shared_data, tmp_path):
    """A rig joint computed from a filled source point is filled; the others stay measured."""
    raw = load_take(shared_data / "cmu_131" / "131_01.bvh", name_map="none", unit="cmu").crop(0, 10)
    filled = np.zeros(raw.positions.shape[:2], bool)
    filled[3:5, raw.joints.index("LeftWrist")] = True
    path = save_take(Take(raw.joints, raw.positions, raw.fps, filled=filled), tmp_path / "raw.npz")
    take = load_take(path, name_map="cmu", unit="mm", up_axis="z")
    assert take.filled is not None
    rows, cols = np.nonzero(take.filled)
    assert sorted(set(rows.tolist())) == [3, 4]
    assert {take.joints[c] for c in cols} == {"left_wrist"}
    plain = load_take(shared_data / "cmu_131" / "131_01.bvh").crop(0, 10)
    np.testing.assert_allclose(take.positions, plain.positions, atol=1e-9)
    # a file already on the rig's joints, read onto the rig: the mask follows its columns
    on_rig = save_take(Take(plain.joints[::-1], plain.positions[:, ::-1], plain.fps, filled=take.filled[:, ::-1]),
                       tmp_path / "rig.npz")
    np.testing.assert_array_equal(load_take(on_rig, rig="paper25").filled, take.filled)


def test_reconstruction_npz_keeps_filled_targets_and_sigma(tmp_path):
    rig = load_rig()
    j, v = len(rig.joints), len(rig.visible)
    rng = np.random.default_rng(0)
    pos = rng.normal(0.0, 300.0, (4, j, 3))
    filled = np.zeros((4, v), bool)
    filled[1, 2] = True
    rec = Reconstruction(joints=rig.joints, positions=pos, frames=np.arange(200, 204), fps=60.0, q=np.zeros((4, 7)),
                         status=np.array([0, 5, 0, 0]), visible_joints=rig.visible, visible_error_mm=np.zeros((4, v)),
                         d_mm=5.0, sigma_mm=np.full((4, j), 7.5), filled=filled,
                         filled_sigma_mm=np.where(filled, 12.5, np.nan))
    path = write_npz(rec, tmp_path / "r.npz", truth_positions=pos + 1.0)
    back = read_npz(path)
    np.testing.assert_array_equal(back.filled, filled)
    np.testing.assert_array_equal(back.sigma_mm, rec.sigma_mm)
    np.testing.assert_array_equal(back.filled_sigma_mm, rec.filled_sigma_mm)  # NaN where not filled
    assert back.bound_mm[1, 2] == np.inf and back.bound_mm[0, 2] == 5.0  # the soft target reads back soft
    assert back.status.tolist() == [0, 5, 0, 0] and back.frames.tolist() == [200, 201, 202, 203]
    motion = load_motion(path)  # the same file through the generic reader: (F, J) over all joints
    assert motion.filled[1, rig.joints.index(rig.visible[2])] and motion.filled.sum() == 1
    np.testing.assert_array_equal(motion.layers["truth_positions"], pos + 1.0)


def test_bad_files_name_file_field_and_problem(tmp_path):
    joints, pos = ["a", "b"], np.zeros((3, 2, 3))
    np.savez(tmp_path / "cm.npz", joints=np.array(joints), positions=pos, fps=30.0, unit="cm")
    with pytest.raises(InputError, match=r"cm\.npz: unit: 'cm'; NPZ positions are millimetres"):
        read_motion_npz(tmp_path / "cm.npz")
    write_motion_npz(tmp_path / "gap.npz", joints, pos, 30.0, frames=[0, 1, 5])
    assert load_motion(tmp_path / "gap.npz").frames.tolist() == [0, 1, 5]  # labels may skip frames
    with pytest.raises(InputError, match=r"gap\.npz: frames: not consecutive"):
        load_take(tmp_path / "gap.npz")  # a take may not
    np.savez(tmp_path / "back.npz", joints=np.array(joints), positions=pos, fps=30.0, frames=[3, 2, 4])
    with pytest.raises(InputError, match=r"back\.npz: frames: frame numbers must increase"):
        read_motion_npz(tmp_path / "back.npz")
    np.savez(tmp_path / "mask.npz", joints=np.array(joints), positions=pos, fps=30.0, filled=np.zeros((3, 3), bool))
    with pytest.raises(InputError, match=r"mask\.npz: filled: shape \(3, 3\), expected \(3, 2\)"):
        read_motion_npz(tmp_path / "mask.npz")
    np.savez(tmp_path / "rec.npz", joints=np.array(joints), positions=pos, fps=30.0)
    with pytest.raises(InputError, match=r"rec\.npz: status: missing from the reconstruction file"):
        read_npz(tmp_path / "rec.npz")


def test_one_npz_reader_in_the_library():
    """Only io/npz_format opens an NPZ of wasou_ik (numpy.load); every other reader goes through it.
    (``matching`` keeps its own ``correspondence.npz``: it imports nothing from wasou_ik.)"""
    readers = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "wasou_ik").rglob("*.py")
                     if re.search(r"\bnp\.load\(", p.read_text(encoding="utf-8")))
    assert readers == ["wasou_ik/io/npz_format.py"]
