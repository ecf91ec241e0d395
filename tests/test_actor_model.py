"""Actor URDF writer, safe loader and Pinocchio model against known answers."""

from pathlib import Path

import numpy as np
import pytest

from wasou_ik.actor import default_actor_urdf, load_actor
from wasou_ik.actor.urdf_writer import rotating_joints
from wasou_ik.errors import InputError, RigMismatchError
from wasou_ik.rig import load_rig

REPO = Path(__file__).resolve().parents[1]
RIG = load_rig("paper25")


def test_shipped_urdfs_are_the_writer_output():
    text = default_actor_urdf(RIG)
    assert (REPO / "skeleton_urdf" / "actor25.urdf").read_text() == text
    assert (REPO / "wasou_ik" / "data" / "urdf" / "actor25.urdf").read_text() == text


def test_default_actor_structure_and_rest_pose():
    actor = load_actor()
    # 19 rotating joints x 3 revolute + free-flyer (7 in q, 6 in v)
    assert len(rotating_joints(RIG)) == 19
    assert actor.nq == 7 + 57 and actor.nv == 6 + 57
    p = actor.positions_mm(actor.neutral())
    idx = {j: k for k, j in enumerate(RIG.joints)}
    np.testing.assert_allclose(p[idx["hip"]], 0.0, atol=1e-12)
    # left wrist of the T-pose: clavicle + shoulder + elbow + wrist lengths along +y, spine up z
    cl = np.array(RIG.rest_direction("left_clavicle")) * 130.0
    expect = np.array([0.0, 150 + 290 + 260, 110 + 120 + 120]) + cl
    np.testing.assert_allclose(p[idx["left_wrist"]], expect, atol=1e-9)
    for child, length in actor.bone_lengths_mm().items():
        assert length == pytest.approx(RIG.typical_length_mm(child), abs=1e-9)


def test_root_placement_moves_everything_in_mm():
    actor = load_actor()
    q = actor.with_root(actor.neutral(), np.array([100.0, -20.0, 950.0]))
    np.testing.assert_allclose(actor.positions_mm(q) - actor.positions_mm(actor.neutral()),
                               np.broadcast_to([100.0, -20.0, 950.0], (25, 3)), atol=1e-9)


def test_limits_knee_and_elbow_one_way():
    actor = load_actor()
    k = actor.q_index("right_knee_ry")
    assert actor.lower[k] == pytest.approx(np.deg2rad(-10)) and actor.upper[k] == pytest.approx(np.deg2rad(160))
    e = actor.q_index("left_elbow_rz")
    assert actor.upper[e] == pytest.approx(np.deg2rad(10))
    w = actor.q_index("neck_rx")
    assert actor.upper[w] == pytest.approx(2 * np.pi)


def test_yourdfpy_loads_the_shipped_urdf():
    yourdfpy = pytest.importorskip("yourdfpy")
    robot = yourdfpy.URDF.load(str(REPO / "skeleton_urdf" / "actor25.urdf"), load_meshes=False,
                               build_collision_scene_graph=False, load_collision_meshes=False)
    assert set(RIG.joints) <= set(robot.link_map)
    assert len(robot.actuated_joint_names) == 57


def _bad(text: str, match: str, exc=InputError):
    with pytest.raises(exc, match=match):
        load_actor(text=text, rig=RIG)


def test_rejects_doctype_and_entities():
    text = default_actor_urdf(RIG).replace('<?xml version="1.0"?>',
                                           '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]>')
    _bad(text, "DOCTYPE")
    _bad('<robot name="x"><link name="a"/><xi:include href="/etc/passwd"/></robot>', "XInclude")


def test_rejects_unparsable_and_names_the_problem():
    _bad("<robot name='x'><link name='hip'>", "does not parse")
    _bad("<robo/>", "expected <robot>")


def test_missing_rig_links_are_listed():
    text = default_actor_urdf(RIG).replace('"head_top"', '"crown"')
    with pytest.raises(RigMismatchError, match=r"missing rig joints \['head_top'\]"):
        load_actor(text=text, rig=RIG)


def test_rejects_cycles():
    text = ('<robot name="c"><link name="a"/><link name="b"/>'
            '<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>'
            '<joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>')
    _bad(text, "cycle")


def test_rejects_zero_end_bone_and_bad_geometry():
    text = default_actor_urdf(RIG)
    i = text.index('name="head_top_fixed"')
    j = text.index("<origin", i)
    k = text.index("/>", j)
    _bad(text[:j] + '<origin xyz="0 0 0" rpy="0 0 0"' + text[k:], "non-positive length")
    geo = text.replace('<link name="head"/>',
                       '<link name="head"><visual><geometry><cylinder length="-0.1" radius="0.02"/></geometry></visual></link>')
    _bad(geo, "non-positive length")


def test_rejects_nan_origin_and_inverted_limits():
    text = default_actor_urdf(RIG)
    _bad(text.replace('xyz="0 0 0.14"', 'xyz="0 0 nan"', 1), "not finite")
    _bad(text.replace('lower="-0.17453292519943295" upper="2.792526803190927"',
                      'lower="2.0" upper="1.0"', 1), "lower 2.0 > upper 1.0")


def test_zero_length_collar_bones_load():
    from wasou_ik.actor.template import typical_offsets_mm
    from wasou_ik.actor.urdf_writer import urdf_text
    off = typical_offsets_mm(RIG)
    off["right_clavicle"] = np.zeros(3)
    off["left_clavicle"] = np.zeros(3)
    actor = load_actor(text=urdf_text(RIG, off), rig=RIG)
    lengths = actor.bone_lengths_mm()
    assert lengths["right_clavicle"] == 0.0 and lengths["right_shoulder"] == pytest.approx(150.0)


def test_wrong_topology_is_named():
    text = default_actor_urdf(RIG)
    # hang the left shoulder from the right clavicle instead of the left one
    text = text.replace('<parent link="left_clavicle"/><child link="left_shoulder_rx_link"/>',
                        '<parent link="right_clavicle"/><child link="left_shoulder_rx_link"/>')
    with pytest.raises(RigMismatchError, match="link left_shoulder: hangs below rig joint 'right_clavicle'"):
        load_actor(text=text, rig=RIG)
