"""Evaluation on real take pairs (crops, so the suite stays fast) and its bad-input handling."""

import json

import numpy as np
import pytest

from wasou_ik.cli import main
from wasou_ik.errors import InputError
from wasou_ik.evaluation import check_bones, evaluate_pair
from wasou_ik.rig import load_rig

WALK = ("cmu_131/131_01.bvh", "cmu_131/131_02.bvh")


@pytest.fixture(scope="module")
def walk(shared_data):
    from wasou_ik.io import load_take

    rig = load_rig()
    suit = load_take(shared_data / WALK[0], rig=rig).crop(200, 500)
    second = load_take(shared_data / WALK[1], rig=rig).crop(250, 500)
    return rig, suit, second


@pytest.fixture(scope="module")
def walk_eval(walk):
    rig, suit, second = walk
    return evaluate_pair(suit, second, rig, d_mm=5.0)


def test_walk_crop_beats_copy_and_keeps_the_bound(walk, walk_eval):
    rig, suit, second = walk
    ev, rec, ctx = walk_eval
    assert rec.n_frames == second.n_frames == 250
    assert rec.frames.tolist() == list(range(250, 500))
    copy = ev.baselines["copy"].occluded_mpjpe_mm
    assert ev.ik.occluded_mpjpe_mm < 0.7 * copy
    assert ev.ik.within_d_fraction >= 0.99
    # no frame violates d unless it is flagged
    viol = np.nanmax(rec.visible_error_mm, axis=1) > 5.0 + 1e-3
    assert not np.any(viol & ~rec.flagged)
    # the figures are what the positions say
    hid = [rig.joints.index(j) for j in rig.hidden]
    err = np.linalg.norm(rec.positions[:, hid] - second.positions[:, hid], axis=2)
    assert ev.ik.occluded_mpjpe_mm == pytest.approx(np.nanmean(err))
    assert set(ev.ik.per_joint_mm) == set(rig.hidden)
    assert ev.ik.per_joint_mm["right_knee"] == pytest.approx(np.nanmean(err[:, rig.hidden.index("right_knee")]))


def test_json_has_the_issue_keys(walk_eval):
    ev = walk_eval[0]
    d = json.loads(json.dumps(ev.to_dict()))
    for key in ("occluded_mpjpe_mm", "per_joint_mm", "visible_max_mm", "frames", "infeasible_frames", "seconds",
                "baselines"):
        assert key in d
    assert {"actor_fit", "match", "reference", "ik"} <= set(d["seconds"])
    assert d["baselines"]["copy"]["frames"] == 250
    assert d["ratio_to_copy"] == pytest.approx(d["occluded_mpjpe_mm"] / d["baselines"]["copy"]["occluded_mpjpe_mm"])


def test_bones_of_another_actor_are_rejected_by_name(walk):
    rig, suit, second = walk
    bigger = second.scaled(1.15)
    with pytest.raises(InputError, match=r"bones: .*right_pelvis->right_knee"):
        evaluate_pair(suit, bigger, rig)


def test_check_bones_names_only_the_differing_bones(walk):
    rig, _suit, second = walk
    from wasou_ik.bones import bone_lengths

    lengths = {c: s.median_mm for c, s in bone_lengths(second, rig).items()}
    check_bones(lengths, second, rig)  # the same lengths pass
    lengths["left_elbow"] += 40.0
    with pytest.raises(InputError) as exc:
        check_bones(lengths, second, rig)
    assert "left_shoulder->left_elbow" in str(exc.value) and "right" not in str(exc.value)
    # a kimono take (hidden joints missing) measures no bone and cannot disagree
    check_bones(lengths, second.masked(list(rig.hidden)), rig)


def test_cli_rejects_bad_d_and_prints_json(shared_data, capsys, tmp_path):
    s, k = (str(shared_data / p) for p in WALK)
    assert main(["evaluate", s, k, "--d", "0"]) == 2
    assert "d" in capsys.readouterr().err
    out = tmp_path / "ev"
    rc = main(["evaluate", s, k, "--suit-frames", "300:420", "--second-frames", "330:430", "--json", "--out", str(out)])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frames"] == 100 and "copy" in d["baselines"]
    assert {p.name for p in out.iterdir()} == {"reconstruction.npz", "reconstruction.csv", "reconstruction.c3d",
                                               "reconstruction.bvh", "evaluation.json"}
    assert main(["evaluate", s, k, "--suit-frames", "300:420", "--second-frames", "330:430", "--out", str(out)]) == 2
