"""Three forward kinematics agree: CasADi (ours), pinocchio.forwardKinematics, yourdfpy."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from wasou_ik.actor import default_actor_urdf, load_actor
from wasou_ik.actor.casadi_fk import casadi_fk
from wasou_ik.actor.urdf_writer import urdf_text
from wasou_ik.rig import load_rig

RIG = load_rig("paper25")


def _generated_urdf(seed: int = 7) -> str:
    rng = np.random.default_rng(seed)
    offsets = {c: rng.normal(scale=150.0, size=3) for _p, c in RIG.bones}
    offsets["right_clavicle"] = np.zeros(3)  # CMU-like zero-length collar
    return urdf_text(RIG, offsets, name="generated")


def _random_q(actor, rng):
    q = rng.uniform(np.maximum(actor.lower, -3.0), np.minimum(actor.upper, 3.0))
    q[0:3] = rng.uniform(-2.0, 2.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def _pinocchio_positions(actor, q):
    data = actor.model.createData()
    pin.forwardKinematics(actor.model, data, q)
    pin.updateFramePlacements(actor.model, data)
    return np.array([data.oMf[f].translation for f in actor.frame_ids]).T


def _yourdfpy_positions(path, actor, q):
    yourdfpy = pytest.importorskip("yourdfpy")
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    cfg = {name: q[actor.q_index(name)] for name in robot.actuated_joint_names}
    robot.update_cfg(cfg)
    root = pin.XYZQUATToSE3(q[0:7]).homogeneous
    out = []
    for joint in RIG.joints:
        t = root @ robot.get_transform(frame_to=joint, frame_from=robot.base_link)
        out.append(t[:3, 3])
    return np.array(out).T


@pytest.mark.parametrize("which", ["shipped", "generated"])
def test_three_fk_agree_to_1e_9_m(which, tmp_path):
    text = default_actor_urdf(RIG) if which == "shipped" else _generated_urdf()
    path = tmp_path / f"{which}.urdf"
    path.write_text(text)
    actor = load_actor(path, RIG)
    fk = casadi_fk(actor)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = _random_q(actor, rng)
        p_ca = np.array(fk(q))
        p_pin = _pinocchio_positions(actor, q)
        p_urdf = _yourdfpy_positions(path, actor, q)
        assert p_ca.shape == (3, 25)
        np.testing.assert_allclose(p_ca, p_pin, atol=1e-9, rtol=0)
        np.testing.assert_allclose(p_ca, p_urdf, atol=1e-9, rtol=0)
        # positions_mm is the same FK in millimetres
        np.testing.assert_allclose(actor.positions_mm(q), p_pin.T * 1000.0, atol=1e-9)


def test_casadi_jacobian_matches_pinocchio_joint_jacobians():
    actor = load_actor(text=_generated_urdf(3), rig=RIG)
    q_sym = ca.SX.sym("q", actor.nq)
    fk = casadi_fk(actor)
    jac = ca.Function("J", [q_sym], [ca.jacobian(ca.vec(fk(q_sym)), q_sym)])
    rng = np.random.default_rng(2)
    model, data = actor.model, actor.model.createData()
    for _ in range(3):
        q = _random_q(actor, rng)
        j_ca = np.array(jac(q))  # (3J, nq), column-major vec: rows 3k..3k+2 = joint k
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        # dq/dv at v = 0: root translation q̇ = R v_lin, quaternion q̇ = ½ q ⊗ (ω, 0), revolute identity
        x, y, z, w = q[3:7]
        rot = pin.Quaternion(w, x, y, z).toRotationMatrix()
        t = np.zeros((actor.nq, actor.nv))
        t[0:3, 0:3] = rot
        t[3:6, 3:6] = 0.5 * (w * np.eye(3) + pin.skew(np.array([x, y, z])))
        t[6, 3:6] = -0.5 * np.array([x, y, z])
        t[7:, 6:] = np.eye(actor.nq - 7)
        for k, fid in enumerate(actor.frame_ids):
            j_pin = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(j_ca[3 * k:3 * k + 3] @ t, j_pin, atol=1e-9, rtol=0)


def test_casadi_fk_is_sx_and_expands_for_ipopt():
    actor = load_actor()
    fk = casadi_fk(actor)
    assert fk.is_a("SXFunction")
    q = ca.MX.sym("q", actor.nq)
    target = np.array(fk(actor.neutral()))
    nlp = {"x": q, "f": ca.sumsqr(fk(q) - target) + ca.sumsqr(q[3:7] - np.array([0, 0, 0, 1.0]))}
    solver = ca.nlpsol("s", "ipopt", nlp, {"expand": True, "print_time": False, "ipopt.print_level": 0})
    x0 = actor.neutral()
    x0[7:] += 0.05
    sol = solver(x0=x0)
    np.testing.assert_allclose(np.array(fk(sol["x"])), target, atol=1e-6)


def test_casadi_fk_handles_hand_edited_joint_types():
    """A swapped URDF may use unaligned, continuous or prismatic joints: CasADi still equals Pinocchio."""
    text = default_actor_urdf(RIG)
    # neck: tilted revolute axis; head: continuous about y; right wrist bone: prismatic elbow slide
    i = text.index('<joint name="neck_rx"')
    text = text[:i] + text[i:].replace('<axis xyz="1 0 0"/>', '<axis xyz="0.6 0.8 0"/>', 1)
    i = text.index('<joint name="head_ry"')
    j = text.index("</joint>", i)
    block = text[i:j].replace('type="revolute"', 'type="continuous"')
    block = block[:block.index("<limit")] + block[block.index("/>", block.index("<limit")) + 2:]
    text = text[:i] + block + text[j:]
    i = text.index('<joint name="right_wrist_fixed"')
    j = text.index("</joint>", i)
    block = text[i:j].replace('type="fixed"', 'type="prismatic"').replace(
        "</joint>", "") + '    <axis xyz="0 1 0"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/>\n  '
    text = text[:i] + block + text[j:]
    actor = load_actor(text=text, rig=RIG)
    kinds = {actor.model.joints[k].shortname() for k in range(1, actor.model.njoints)}
    assert {"JointModelRevoluteUnaligned", "JointModelRUBY", "JointModelPY"} <= kinds
    fk = casadi_fk(actor)
    for _ in range(3):
        q = pin.randomConfiguration(actor.model, np.full(actor.nq, -2.0), np.full(actor.nq, 2.0))
        np.testing.assert_allclose(np.array(fk(q)), _pinocchio_positions(actor, q), atol=1e-12)
