"""``wasou-ik urdf`` on the shared BVH pairs and on bad input."""

import numpy as np
import pytest

from actor_synthetic import smooth_motion, take_from_motion
from wasou_ik.actor import load_actor
from wasou_ik.bones import bone_lengths
from wasou_ik.cli import main
from wasou_ik.io import load_take, save_take
from wasou_ik.rig import load_rig
from wasou_ik.take import Take

RIG = load_rig("paper25")
PAIRS = ["cmu_131/131_01.bvh", "cmu_131/131_02.bvh", "cmu_sword/002_08.bvh", "cmu_sword/002_09.bvh"]


@pytest.mark.parametrize("rel", PAIRS)
def test_urdf_of_shared_takes_loads_in_pinocchio_and_yourdfpy(shared_data, tmp_path, capsys, rel):
    yourdfpy = pytest.importorskip("yourdfpy")
    out = tmp_path / "actor.urdf"
    assert main(["urdf", str(shared_data / rel), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "right_pelvis -> right_knee" in printed and f"wrote {out}" in printed
    actor = load_actor(out, RIG)
    take = load_take(shared_data / rel, rig=RIG)
    truth = bone_lengths(take, RIG)
    for child, length in actor.bone_lengths_mm().items():
        assert length == pytest.approx(truth[child].median_mm, abs=1e-5)
    robot = yourdfpy.URDF.load(str(out), load_meshes=False, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    assert set(RIG.joints) <= set(robot.link_map)


def test_urdf_with_bvh_fit(shared_data, tmp_path, capsys):
    src = tmp_path / "short.npz"
    save_take(load_take(shared_data / "cmu_131" / "131_01.bvh", rig=RIG).crop(500, 560), src)
    out, bvh = tmp_path / "a.urdf", tmp_path / "fit.bvh"
    assert main(["urdf", str(src), "--out", str(out), "--bvh", str(bvh)]) == 0
    text = capsys.readouterr().out
    assert "fitted 60 of 60 frames" in text
    back = load_take(bvh, rig=RIG)  # the unit is stated in the file
    assert np.abs(back.positions - load_take(src).positions).max() < 0.1


def test_non_rigid_take_exits_2_and_writes_nothing(tmp_path, capsys):
    actor = load_actor()
    take = take_from_motion(actor, smooth_motion(actor, 30, seed=1))
    pos = np.array(take.positions)
    k, p = RIG.index("left_knee"), RIG.index("left_pelvis")
    pos[::2, k] = pos[::2, p] + 1.4 * (pos[::2, k] - pos[::2, p])
    src = tmp_path / "stretch.npz"
    save_take(Take(take.joints, pos, take.fps, source="stretch", rig="paper25"), src)
    out = tmp_path / "actor.urdf"
    assert main(["urdf", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bone left_pelvis -> left_knee" in err and "not one rigid skeleton" in err
    assert not out.exists() and list(tmp_path.iterdir()) == [src]
