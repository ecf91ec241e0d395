"""NPZ and CSV takes: exact round trips (NaNs included), layout and bad files."""

from __future__ import annotations

import numpy as np
import pytest

from wasou_ik.errors import InputError
from wasou_ik.io import load_take, save_take
from wasou_ik.take import Take


def _take_with_gaps(shared_data) -> Take:
    take = load_take(shared_data / "cmu_131/131_01.bvh").crop(100, 160)
    pos = np.array(take.positions)
    pos[5:12, take.index("left_wrist")] = np.nan  # a gap
    pos[:, take.index("head_top")] = np.nan  # a joint never seen
    return Take(take.joints, pos, take.fps, take.source, take.first_frame, take.up_axis, take.rig, take.meta)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_round_trip_is_exact(shared_data, tmp_path, suffix):
    take = _take_with_gaps(shared_data)
    path = save_take(take, tmp_path / f"t{suffix}")
    back = load_take(path)
    assert back.joints == take.joints and back.rig == "paper25"
    assert back.fps == take.fps and back.first_frame == 100 and back.up_axis == "z"
    np.testing.assert_array_equal(back.positions, take.positions)  # NaN == NaN here
    np.testing.assert_array_equal(back.valid, take.valid)
    assert back.missing_fraction()["head_top"] == 1.0
    assert back.missing_fraction()["left_wrist"] == pytest.approx(7 / 60)


def test_npz_layout(shared_data, tmp_path):
    take = _take_with_gaps(shared_data)
    path = save_take(take, tmp_path / "t.npz")
    with np.load(path, allow_pickle=False) as data:
        assert {"joints", "positions", "unit", "fps", "frames", "valid", "up_axis", "rig", "source"} <= set(data.files)
        assert str(data["unit"]) == "mm" and data["frames"].tolist() == take.frames.tolist()
        assert data["positions"].shape == (60, 25, 3) and data["positions"].dtype == np.float64
        assert data["valid"].dtype == bool and not data["valid"][:, take.index("head_top")].any()
        assert float(data["fps"]) == 120.0 and list(data["joints"]) == list(take.joints)


def test_csv_layout(shared_data, tmp_path):
    take = _take_with_gaps(shared_data)
    path = save_take(take, tmp_path / "t.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "# wasou-ik take" and "# fps: 120.0" in lines
    header = next(ln for ln in lines if not ln.startswith("#")).split(",")
    assert header[:4] == ["frame", "hip_x", "hip_y", "hip_z"] and len(header) == 1 + 75
    first = lines[lines.index(",".join(header)) + 1].split(",")
    assert first[0] == "100" and float(first[1]) == take.positions[0, 0, 0]


def test_npz_on_a_rig_selects_and_orders(shared_data, tmp_path):
    take = _take_with_gaps(shared_data)
    raw = load_take(shared_data / "cmu_131/131_01.bvh", name_map="none", unit="cmu")
    path = save_take(raw, tmp_path / "raw.npz")
    mapped = load_take(path, rig="paper25")  # raw names -> recognised cmu map, mm already
    assert mapped.meta.map == "cmu"
    np.testing.assert_allclose(mapped.crop(100, 160).positions[:, 0], take.positions[:, 0], atol=1e-9)


def test_csv_without_fps_needs_one(tmp_path):
    path = tmp_path / "nofps.csv"
    path.write_text("frame,a_x,a_y,a_z\n0,1,2,3\n1,1,2,\n")
    with pytest.raises(InputError, match=r"nofps\.csv: fps: the file does not state its frame rate; pass fps=F"):
        load_take(path, unit="mm")
    take = load_take(path, unit="mm", fps=30)
    assert take.fps == 30.0 and take.valid.tolist() == [[True], [False]]


def test_csv_bad_files(tmp_path):
    cases = {
        "h.csv": ("time,a_x,a_y,a_z\n0,1,2,3\n", r"header: first column must be 'frame'"),
        "c.csv": ("frame,a_x,a_y\n0,1,2\n", r"header: 2 coordinate columns is not a multiple of 3"),
        "r.csv": ("# fps: 10\nframe,a_x,a_y,a_z\n0,1,2,3\n1,1,2\n", r"line 4: 3 fields, the header has 4"),
        "n.csv": ("# fps: 10\nframe,a_x,a_y,a_z\n0,1,x,3\n", r"line 3: not a number"),
        "g.csv": ("# fps: 10\nframe,a_x,a_y,a_z\n0,1,2,3\n2,1,2,3\n", r"frame: frame numbers must be consecutive; 0 is followed by 2"),
    }
    for name, (text, msg) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(InputError, match=msg):
            load_take(path, unit="mm")


def test_npz_bad_files(tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(InputError, match=r"junk\.npz: npz: cannot be read"):
        load_take(junk)
    partial = tmp_path / "partial.npz"
    np.savez(partial, joints=np.array(["a"]), fps=np.float64(10))
    with pytest.raises(InputError, match=r"partial\.npz: positions: missing"):
        load_take(partial)


def test_unknown_suffix(tmp_path):
    path = tmp_path / "take.fbx"
    path.write_text("x")
    with pytest.raises(InputError, match=r"take\.fbx: format: unknown file type '.fbx'"):
        load_take(path)
    with pytest.raises(InputError, match=r"out\.txt: format: cannot write '.txt'"):
        save_take(Take(("a",), np.zeros((1, 1, 3)), 10.0), tmp_path / "out.txt")


def test_unique_name_is_the_readers_rule_for_repeated_names():
    from wasou_ik.io.points import unique_name

    assert unique_name("Hand_End", ["Hip"]) == "Hand_End"
    assert unique_name("Hand_End", ["Hand_End", "Hand_End2"]) == "Hand_End3"  # BVH End Sites
    assert unique_name("LASI", {"LASI"}, "#") == "LASI#2"  # repeated C3D labels


def test_take_meta_is_typed_and_survives_the_npz(shared_data, tmp_path):
    """A BVH take's metadata is a frozen TakeMeta with the reader's facts; saved as NPZ and read
    back, the stored fields come back, the file/format/unit are the NPZ's, the BVH source is kept."""
    import dataclasses

    from wasou_ik.errors import InputError
    from wasou_ik.take import TakeMeta

    take = load_take(shared_data / "cmu_131" / "131_01.bvh", rig="paper25")
    m = take.meta
    assert isinstance(m, TakeMeta) and dataclasses.is_dataclass(m)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.unit = "m"  # type: ignore[misc]
    assert (m.format, m.unit, m.map, m.source_up_axis, m.tpose_frames) == ("bvh", "cmu", "cmu", "y", ())
    assert m.bvh_frame_time == pytest.approx(1 / 120, abs=1e-6) and "ZYX" in m.bvh_rotation_orders
    back = load_take(save_take(take, tmp_path / "t.npz"))
    b = back.meta
    assert (b.format, b.unit, b.map, b.recorded_source) == ("npz", "mm", "stored", take.source)
    assert (b.bvh_frame_time, b.bvh_rotation_orders, b.bvh_end_sites) == (m.bvh_frame_time, m.bvh_rotation_orders,
                                                                         m.bvh_end_sites)
    assert TakeMeta.from_dict(m.as_dict()) == m
    assert TakeMeta.from_dict({"tpose_frames": [0, 1], "csv_status": [0, 1]}) == TakeMeta(tpose_frames=(0, 1))
    nan_param = TakeMeta(parameters=(("LegLength", float("nan")), ("MarkerRadius", 7.0)))
    import json

    from wasou_ik.jsonable import jsonable
    assert TakeMeta.from_dict(json.loads(json.dumps(jsonable(nan_param.as_dict())))).parameters == (("MarkerRadius", 7.0),)
    with pytest.raises(InputError, match=r"meta tpose_frames: 'x' is not a valid value"):
        TakeMeta.from_dict({"tpose_frames": "x"}, "f.npz")
    with pytest.raises(InputError, match="must be a TakeMeta"):
        dataclasses.replace(take, meta={"unit": "mm"})
