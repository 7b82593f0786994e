"""The URDF is the single source of truth: generated from its table, alike in both engines."""

import xml.etree.ElementTree as ET

from biped_sim.model import description as desc
from biped_sim.model.urdf_generator import generate
from biped_sim.physics.plant import BipedPhysics
from biped_sim.physics.sim_config import SimConfig
import numpy as np
import pinocchio as pin
import pybullet
from pybullet_utils.bullet_client import BulletClient
import pytest


@pytest.fixture(scope='module')
def pinocchio_model():
    return pin.buildModelFromUrdf(str(desc.urdf_path()), pin.JointModelFreeFlyer())


@pytest.fixture(scope='module')
def physics():
    sim = BipedPhysics(SimConfig())
    yield sim
    sim.close()


def test_committed_urdf_is_generated_from_the_table():
    assert desc.urdf_path().read_text(encoding='utf-8') == generate(desc.segments_path())


def test_joint_names_are_the_18_of_the_spec():
    assert len(desc.JOINT_NAMES) == 18
    assert desc.JOINT_NAMES[:6] == ('l_hip_yaw', 'l_hip_roll', 'l_hip_pitch', 'l_knee',
                                    'l_ankle_pitch', 'l_ankle_roll')
    assert desc.JOINT_NAMES[12:] == ('waist_pitch', 'waist_roll', 'l_shoulder_pitch', 'l_elbow',
                                     'r_shoulder_pitch', 'r_elbow')


def test_both_engines_see_the_same_actuated_joints_in_the_same_order(pinocchio_model, physics):
    pin_names = [n for n in pinocchio_model.names[1:] if n != 'root_joint']
    c = physics.client
    pb_revolute = [c.getJointInfo(physics.robot_id, i)[1].decode()
                   for i in range(c.getNumJoints(physics.robot_id))
                   if c.getJointInfo(physics.robot_id, i)[2] == pybullet.JOINT_REVOLUTE]
    assert tuple(pin_names) == desc.JOINT_NAMES
    assert tuple(pb_revolute) == desc.JOINT_NAMES


def test_total_mass_is_70_kg_in_both(pinocchio_model, physics):
    assert pin.computeTotalMass(pinocchio_model) == pytest.approx(70.0, abs=1e-9)
    assert physics.total_mass_kg == pytest.approx(70.0, abs=1e-9)


def _pinocchio_com(model, base_pos, base_quat, q_joints):
    data = model.createData()
    q = np.concatenate([base_pos, base_quat, q_joints])
    return pin.centerOfMass(model, data, q)


@pytest.mark.parametrize('pose', ['standing', 'random'])
def test_com_agrees_within_1_mm(pinocchio_model, physics, pose):
    rng = np.random.default_rng(3)
    c, r = physics.client, physics.robot_id
    q = desc.standing_pose()
    if pose == 'random':
        lo, hi = physics.position_limit_rad.T
        q = rng.uniform(lo, hi)
    base_pos, base_quat = np.array([0.1, -0.2, 1.0]), np.array([0.05, -0.03, 0.2, 1.0])
    base_quat /= np.linalg.norm(base_quat)
    c.resetBasePositionAndOrientation(r, base_pos, base_quat)
    for j, qj in zip(physics.joint_ids, q):
        c.resetJointState(r, j, qj, 0.0)
    com_pb = physics.com_world_m()
    com_pin = _pinocchio_com(pinocchio_model, base_pos, base_quat, q)
    assert np.linalg.norm(com_pb - com_pin) < 1e-3


def test_sole_frames_agree_between_engines(pinocchio_model, physics):
    c, r = physics.client, physics.robot_id
    q = desc.standing_pose()
    c.resetBasePositionAndOrientation(r, [0, 0, 1], [0, 0, 0, 1])
    for j, qj in zip(physics.joint_ids, q):
        c.resetJointState(r, j, qj, 0.0)
    data = pinocchio_model.createData()
    pin.framesForwardKinematics(pinocchio_model, data, np.concatenate([[0, 0, 1, 0, 0, 0, 1], q]))
    for side, frame in desc.SOLE_FRAMES.items():
        pb_pos = c.getLinkState(r, physics.sole_links[side], computeForwardKinematics=1)[4]
        pin_pos = data.oMf[pinocchio_model.getFrameId(frame)].translation
        assert np.allclose(pb_pos, pin_pos, atol=1e-9)
    # Standing pose: the soles are flat, level with each other, 18 cm apart.
    left = data.oMf[pinocchio_model.getFrameId('l_sole')]
    right = data.oMf[pinocchio_model.getFrameId('r_sole')]
    assert np.allclose(left.rotation, np.eye(3), atol=1e-9)
    assert left.translation[2] == pytest.approx(right.translation[2])
    assert left.translation[1] - right.translation[1] == pytest.approx(0.18)


def test_inertias_are_physically_valid_and_limits_present():
    root = ET.parse(desc.urdf_path()).getroot()
    for link in root.iter('link'):
        inertia = link.find('inertial/inertia')
        i = np.array([float(inertia.get(k)) for k in ('ixx', 'iyy', 'izz')])
        mass = float(link.find('inertial/mass').get('value'))
        assert mass >= 0.0
        if mass > 0:
            assert np.all(i > 0), link.get('name')
            # Principal moments of a real body obey the triangle inequality.
            assert i[0] + i[1] >= i[2] and i[1] + i[2] >= i[0] and i[0] + i[2] >= i[1]
    revolute = [j for j in root.iter('joint') if j.get('type') == 'revolute']
    assert [j.get('name') for j in revolute] == list(desc.JOINT_NAMES)
    for j in revolute:
        lim = j.find('limit')
        assert float(lim.get('lower')) < float(lim.get('upper'))
        assert float(lim.get('effort')) > 0 and float(lim.get('velocity')) > 0


def test_sole_is_a_22_by_12_cm_rectangle():
    root = ET.parse(desc.urdf_path()).getroot()
    foot = next(link for link in root.iter('link') if link.get('name') == 'l_foot')
    sx, sy, _ = (float(v) for v in foot.find('collision/geometry/box').get('size').split())
    assert (sx, sy) == (0.22, 0.12)


def test_compensation_joints_are_roll_for_x_and_pitch_for_y():
    for side, axes in desc.COMPENSATION_JOINTS.items():
        assert all(n.endswith('_roll') for n in axes['x'])
        assert all(n.endswith('_pitch') for n in axes['y'])
        assert all(n in desc.JOINT_NAMES for n in axes['x'] + axes['y'])


def test_two_simulations_live_in_one_process():
    a = BipedPhysics(SimConfig(), BulletClient(pybullet.DIRECT))
    b = BipedPhysics(SimConfig(slope_sagittal_deg=3.0))
    try:
        assert a.client._client != b.client._client
        a.step(np.zeros(18))
        assert a.t_s > 0 and b.t_s == 0
    finally:
        a.close()
        b.close()


def test_the_urdf_frames_give_pinocchios_sole_poses():
    # The /tf core walks the URDF's joints itself; Pinocchio's kinematics must agree.
    from biped_control.dynamics import robot_model as dyn
    from biped_sim.model.description import JOINT_NAMES, urdf_path
    from biped_sim.model.frames import KinematicTree
    from biped_sim.model.transforms import pose_matrix
    tree = KinematicTree(urdf_path().read_text(encoding='utf-8'))
    rm = dyn.RobotModel()
    data = rm.new_data()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-0.5, 0.5, len(JOINT_NAMES))
        base = rng.uniform(-1.0, 1.0, 3)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        poses = tree.link_poses_world(pose_matrix(base, quat), dict(zip(JOINT_NAMES, q)))
        for side, sole in dyn.sole_placements(rm, data, dyn.configuration(base, quat, q)).items():
            frame = poses[f'{side[0]}_sole']
            assert np.allclose(frame[:3, 3], sole.translation, atol=1e-12)
            assert np.allclose(frame[:3, :3], sole.rotation, atol=1e-12)
    assert tree.roots == ['pelvis'] and len(tree.joints) == 20
