"""`wasou-ik demo`: the whole pipeline on generated data with a hidden ground truth."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wasou_ik.cli import main
from wasou_ik.cli.demo import demo_config
from wasou_ik.errors import InputError
from wasou_ik.pipeline import run_take

SECONDS = 2.5  # a shorter act than the CLI's default 4 s keeps the suite fast


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "out"
    cfg = demo_config(out, seed=0, seconds=SECONDS)
    return run_take(cfg)


def test_demo_writes_every_output(demo_run):
    out = demo_run.output
    for name in ("report.html", "summary.json", "timings.json", "actor.urdf", "correspondence.npz",
                 "reconstruction.npz", "reconstruction.csv", "reconstruction.bvh", "reconstruction.c3d",
                 "cameras/cam0/camera.json", "cameras/cam0/keypoints.json", "cameras/cam0/labels.csv"):
        assert (out / name).is_file(), name
    assert len(list((out / "cameras/cam0/overlays").glob("frame_*.png"))) == 4
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporary left over


def test_demo_recovers_the_known_answers(demo_run):
    s = json.loads((demo_run.output / "summary.json").read_text())
    assert s == demo_run.summary.as_dict()
    # the time map against the known warp (frames at 59.94 fps; the kimono act is 10 % slower on
    # average, ±15 % around that, and differs in style: measured median 0.5, 98.7 % within 2 frames;
    # an equal-speed map would have only about a third of the frames within 2)
    t = s["matching"]["time_map_error_frames"]
    assert t["median"] <= 0.75 and t["within_2"] >= 0.95
    # the turn about the vertical and the rigid offset against the known ones
    assert abs(s["matching"]["yaw_deg"] - s["matching"]["true_yaw_deg"]) < 1.0 and s["matching"]["true_yaw_deg"] == 30.0
    assert np.allclose(s["matching"]["offset_mm"], s["matching"]["true_offset_mm"], atol=15.0)
    # visible joints within d, infeasible frames counted, hidden joints better than copying the suit pose
    ik = s["ik"]
    assert ik["d_mm"] == 5.0 and ik["visible_within_d_fraction"] >= 0.99
    gt = s["ground_truth"]
    assert gt["occluded_mpjpe_mm"] < 0.9 * gt["copy_baseline"]["occluded_mpjpe_mm"]
    assert set(gt["per_joint_mm"]) == {"hip", "right_pelvis", "right_knee", "right_toe_base", "right_toe_end",
                                       "left_pelvis", "left_knee", "left_toe_base", "left_toe_end", "lower_spine",
                                       "middle_spine", "upper_spine", "right_clavicle", "right_shoulder",
                                       "right_elbow", "left_clavicle", "left_shoulder", "left_elbow", "neck",
                                       "head_top"}


def test_demo_labels_load_in_pycocotools(demo_run):
    from pycocotools.coco import COCO

    coco = COCO(str(demo_run.output / "cameras/cam0/keypoints.json"))
    anns = coco.loadAnns(coco.getAnnIds())
    # a synthetic camera: one annotation per drawn frame (up to 100 of the labelled video frames)
    frames = sorted(p.name for p in (demo_run.output / "cameras/cam0/frames").iterdir())
    assert len(anns) == len(frames) == min(100, demo_run.summary.camera("cam0").video_frames)
    assert sorted(im["file_name"] for im in coco.loadImgs(coco.getImgIds())) == frames
    cat = coco.loadCats(1)[0]
    assert len(cat["keypoints"]) == 25 and cat["keypoints"][23] == "head"
    # the kimono's visible joints are v=2, the hidden ones v=1 (all inside the synthetic camera's image)
    v = np.array(anns[0]["keypoints"]).reshape(25, 3)[:, 2]
    assert v[23] == 2 and v[0] == 1


def test_same_input_same_output(demo_run, tmp_path):
    again = run_take(demo_config(tmp_path / "again", seed=0, seconds=SECONDS))
    assert again.summary.as_dict() == demo_run.summary.as_dict()
    for name in ("report.html", "summary.json", "reconstruction.csv", "cameras/cam0/keypoints.json", "actor.urdf"):
        assert (again.output / name).read_bytes() == (demo_run.output / name).read_bytes(), name
    for name in ("reconstruction.npz", "correspondence.npz"):
        with np.load(again.output / name) as a, np.load(demo_run.output / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for k in a.files:
                if k != "seconds":
                    np.testing.assert_array_equal(a[k], b[k], err_msg=f"{name}:{k}")


def test_existing_output_is_kept_without_force(demo_run, capsys):
    before = (demo_run.output / "summary.json").read_bytes()
    with pytest.raises(InputError, match="already exists; pass force=True"):
        run_take(demo_config(demo_run.output, seconds=SECONDS))
    assert main(["demo", str(demo_run.output), "--quiet"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (demo_run.output / "summary.json").read_bytes() == before


def test_a_crash_leaves_no_half_written_output(tmp_path, monkeypatch):
    import wasou_ik.pipeline as pipeline

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "build_report", boom, raising=False)
    monkeypatch.setattr("wasou_ik.report.build_report", boom)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_take(demo_config(out, seconds=1.5))
    assert list(tmp_path.iterdir()) == []


def test_demo_command_prints_where_the_report_is(tmp_path, capsys, monkeypatch):
    import wasou_ik.cli.demo as demo

    monkeypatch.setattr(demo, "demo_config", lambda out, seed=0: demo_config(out, seed, seconds=1.5))
    out = tmp_path / "d"
    assert main(["demo", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"report: {out / 'report.html'}" in printed
    assert (out / "report.html").is_file() and (out / "summary.json").is_file()


def test_reconstruction_files_reload_to_the_same_joints(demo_run):
    import ezc3d

    from wasou_ik.ik.export import read_csv, read_npz

    out = demo_run.output
    rec = read_npz(out / "reconstruction.npz")
    s = demo_run.summary.as_dict()
    assert rec.n_frames == s["ik"]["frames"] and rec.joints[23] == "head"
    assert list(rec.frames[[0, -1]]) == [s["kimono"]["frames"][0], s["kimono"]["frames"][1] - 1]
    assert np.isfinite(rec.positions).all()
    joints, frames, pos, _status = read_csv(out / "reconstruction.csv")
    assert joints == rec.joints
    np.testing.assert_allclose(pos, rec.positions, atol=1e-3)
    c3d = ezc3d.c3d(str(out / "reconstruction.c3d"))
    pts = c3d["data"]["points"][:3].transpose(2, 1, 0)
    np.testing.assert_allclose(pts, rec.positions, atol=1e-2)
    assert "ROOT hip" in (out / "reconstruction.bvh").read_text()


def test_run_result_summary_is_typed_and_as_dict_is_summary_json(demo_run):
    """RunResult.summary is a frozen RunSummary; as_dict() is summary.json; the batch row derives from it."""
    import dataclasses

    from wasou_ik.run_summary import OutcomeFigures, RunSummary

    s = demo_run.summary
    assert isinstance(s, RunSummary)
    doc = json.loads((demo_run.output / "summary.json").read_text(encoding="utf-8"))
    assert s.as_dict() == doc
    assert (s.name, s.rig, s.ik.frames, s.ik.infeasible_frames) == (doc["name"], doc["rig"], doc["ik"]["frames"],
                                                                    doc["ik"]["infeasible_frames"])
    assert s.ground_truth.occluded_mpjpe_mm == doc["ground_truth"]["occluded_mpjpe_mm"]
    assert s.ground_truth.copy_mpjpe_mm == doc["ground_truth"]["copy_baseline"]["occluded_mpjpe_mm"]
    assert s.camera("cam0").video_frames == doc["cameras"]["cam0"]["video_frames"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.name = "x"
    s.as_dict()["name"] = "changed"  # a copy: the result does not change
    assert s.name == doc["name"] and s.as_dict()["name"] == doc["name"]
    row = OutcomeFigures.of(s)
    assert row.as_dict() == {"frames": s.ik.frames, "within_d": s.ik.visible_within_d_fraction,
                             "infeasible": s.ik.infeasible_frames, "mpjpe_mm": s.ground_truth.occluded_mpjpe_mm,
                             "copy_mm": s.ground_truth.copy_mpjpe_mm}
    assert OutcomeFigures().as_dict() == {}  # a failed take: no figures
    import pickle

    assert pickle.loads(pickle.dumps(s)).as_dict() == doc  # travels to worker processes and back


def test_the_default_demo_keeps_every_frame_within_d(tmp_path):
    """``wasou-ik demo`` as a newcomer runs it (seed 0, 4 s): frame 57's predictor point is the
    unbounded optimum, 15.3 mm off one target, and IPOPT's restoration failed from it and from the
    predictor run from the reference; the retry from the reference itself solves it within d
    (:class:`wasou_ik.ik.per_frame.FrameSolver`, step 5). Without that retry: 1 infeasible frame."""
    s = run_take(demo_config(tmp_path / "out", seed=0)).summary.as_dict()
    assert s["ik"]["frames"] == 251
    assert s["ik"]["infeasible_frames"] == 0 and s["ik"]["visible_within_d_fraction"] == 1.0
    # the known answer of this seed: the hidden joints 0.64x the copy baseline (22.956 / 35.67 mm)
    gt = s["ground_truth"]
    assert gt["occluded_mpjpe_mm"] == pytest.approx(22.956, abs=0.05)
    assert gt["copy_baseline"]["occluded_mpjpe_mm"] == pytest.approx(35.67, abs=0.01)
