"""The JACO2 DH kinematics against dm_control's Jaco in MuJoCo, IK, the human-throw
mapping, and bad input."""

import mujoco
import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.people.throw_parameters import ThrowParameters
from neurocoach.robot import jaco as jc
from neurocoach.robot.jaco import HOME_Q, JOINT_LIMITS_RAD, Jaco, throw_to_joints
from neurocoach.robot.jaco_scene import JacoThrowScene


@pytest.fixture(scope="module")
def scene():
    return JacoThrowScene()


def random_postures(n, seed=0):
    lim = JOINT_LIMITS_RAD.copy()
    lim[[0, 3, 4, 5]] = [-np.pi, np.pi]
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(n, 6))


def test_dh_forward_kinematics_matches_mujoco_gripsite_within_1cm(scene):
    errors, turn = [], []
    for q in random_postures(300):
        T_mj = scene.end_effector_pose(q)
        T_dh = scene.robot.forward(q)
        errors.append(np.linalg.norm(T_mj[:3, 3] - T_dh[:3, 3]))
        turn.append(np.abs(T_mj[:3, :3] - T_dh[:3, :3]).max())
    # D6 = 0.160 m in Kinova's table, 0.159 m in dm_control's hand: about 1 mm
    assert max(errors) < 0.01
    assert max(errors) < 0.0015
    assert max(turn) < 1e-5  # the hand frame's axes are DH frame 6's


def test_the_stated_joint_mapping_is_the_one_that_fits(scene):
    """Kinova angle = MJCF angle; theta = (-q1, q2-90, q3+90, q4, q5-180, q6+90) deg."""
    q = random_postures(20, seed=1)
    mj = np.array([scene.end_effector_pose(x) for x in q])

    def worst(sign, offset):
        """Largest position error (m) and rotation-matrix entry error over the postures."""
        pos, rot = 0.0, 0.0
        for x, T_mj in zip(q, mj):
            links = jc.dh_transform(sign * x + offset, jc.DH_D_M, jc.DH_A_M, jc.DH_ALPHA_RAD)
            T = np.eye(4)
            T[:3, 3] = scene.robot.base_position_m
            for link in links:
                T = T @ link
            pos = max(pos, np.linalg.norm(T[:3, 3] - T_mj[:3, 3]))
            rot = max(rot, np.abs(T[:3, :3] - T_mj[:3, :3]).max())
        return pos, rot

    pos, rot = worst(jc.DH_SIGN, jc.DH_OFFSET_RAD)
    assert pos < 0.002 and rot < 1e-5
    for i in range(6):  # any other quarter-turn offset, or a flipped joint, is far off
        offset = jc.DH_OFFSET_RAD.copy()
        offset[i] += np.pi / 2
        pos, rot = worst(jc.DH_SIGN, offset)
        assert pos > 0.02 or rot > 0.1
        sign = jc.DH_SIGN.copy()
        sign[i] *= -1
        pos, rot = worst(sign, jc.DH_OFFSET_RAD)
        assert pos > 0.02 or rot > 0.1


def test_joint_limits_are_the_mjcf_ranges(scene):
    m = scene.model
    for i in (1, 2):  # joints 2 and 3 are the model's limited joints
        joint = m.joint(f"joint_{i + 1}")
        assert m.jnt_limited[joint.id]
        np.testing.assert_allclose(m.jnt_range[joint.id], JOINT_LIMITS_RAD[i], atol=1e-6)
    for i in (0, 3, 4, 5):
        assert not m.jnt_limited[m.joint(f"joint_{i + 1}").id]


def test_jacobian_matches_finite_differences_and_mujoco_site_velocity(scene):
    robot = scene.robot
    q = random_postures(1, seed=2)[0]
    J = robot.jacobian(q)
    eps = 1e-6
    num = np.empty((3, 6))
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = eps
        num[:, i] = (robot.forward(q + dq)[:3, 3] - robot.forward(q - dq)[:3, 3]) / (2 * eps)
    np.testing.assert_allclose(J[:3], num, atol=1e-7)
    qdot = np.array([0.3, -0.5, 0.7, 1.1, -0.9, 0.4])
    m, d = scene.model, scene.data
    d.qpos[:] = 0
    d.qvel[:] = 0
    d.qpos[scene._arm_qpos] = q
    d.qvel[scene._arm_dof] = qdot
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(scene._site_velocity(), J[:3] @ qdot, atol=2e-3)


def test_inverse_round_trips_full_poses():
    robot = Jaco((0.0, 0.0, 1.0))
    rng = np.random.default_rng(3)
    for q in random_postures(15, seed=4):
        T = robot.forward(q)
        start = np.clip(q + rng.normal(0, 0.15, 6), JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1])
        found = robot.inverse(T, start)
        F = robot.forward(found)
        assert np.linalg.norm(F[:3, 3] - T[:3, 3]) < 1e-4
        assert np.abs(F[:3, :3] - T[:3, :3]).max() < 2e-3
        robot.check_limits(found)


def test_inverse_solves_poses_drawn_from_postures_inside_the_limits():
    """Issue 24 item 8: a pose the arm can take is solved (goal: 99.5 % or more, 0.1 mm).

    The review's method: postures drawn uniformly inside the joint limits, their poses by
    forward kinematics, each solved from the default start. Before the second stage the
    solver refused 6.5-11.5 % of them as "outside the arm's reach".
    """
    robot = Jaco()
    rng = np.random.default_rng(24)
    lo, hi = JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1]
    solved = 0
    n_poses = 200
    for q in rng.uniform(lo, hi, size=(n_poses, 6)):
        T = robot.forward(q)
        assert np.linalg.norm(T[:3, 3] - [0.0, 0.0, jc.DH_D_M[0]]) <= jc.MAX_REACH_M
        try:
            found = robot.inverse(T)
        except InputError:
            continue
        F = robot.forward(found)
        assert np.linalg.norm(F[:3, 3] - T[:3, 3]) <= 1e-4
        assert np.linalg.norm(jc._rotation_error(T[:3, :3], F[:3, :3])) <= 1e-3
        solved += 1
    assert solved / n_poses >= 0.995


def test_inverse_position_only_reaches_release_points():
    robot = jc.default_robot(jc.HumanArm())
    for p in ([0.3, -0.25, 1.3], [0.45, -0.1, 1.6], [0.1, -0.4, 1.1]):
        q = robot.inverse(np.array(p), position_only=True)
        assert np.linalg.norm(robot.forward(q)[:3, 3] - p) < 1e-4


def test_unreachable_target_is_refused_with_the_nearest_pose():
    robot = Jaco()
    with pytest.raises(InputError, match="outside the arm's reach.*nearest reachable pose"):
        robot.inverse(np.array([2.0, 0.0, 0.5]), position_only=True)
    T = robot.forward(HOME_Q)
    T[:3, 3] = [0.0, 0.0, 3.0]
    with pytest.raises(InputError, match=r"grip point at \["):
        robot.inverse(T)


def test_bad_input_is_refused_with_the_value():
    robot = Jaco()
    with pytest.raises(InputError, match=r"q must have shape \(6,\)"):
        robot.forward(np.zeros(5))
    with pytest.raises(InputError, match="finite"):
        robot.forward(np.full(6, np.nan))
    with pytest.raises(InputError, match=r"T must have shape \(4, 4\)"):
        robot.inverse(np.eye(3))
    with pytest.raises(InputError, match="finite"):
        robot.inverse(np.full((4, 4), np.nan))
    with pytest.raises(InputError, match="rotation matrix"):
        robot.inverse(2 * np.eye(4))
    bad = HOME_Q.copy()
    bad[1] = np.radians(20.0)  # joint 2 stops at 47 deg
    with pytest.raises(InputError, match=r"joint 2\) must lie in \[47.0, 313.0\] deg; got 20.00"):
        robot.check_limits(bad)
    with pytest.raises(InputError, match="q0"):
        robot.inverse(robot.forward(HOME_Q), bad)
    with pytest.raises(InputError, match="base_position_m"):
        Jaco((0.0, 0.0))


def test_waist_joint_takes_the_pan_angle():
    box_frame = ThrowParameters(np.zeros(5), np.zeros(5), np.array([0.3, -0.25, 1.3]),
                                np.array([2.5, 0.3, 2.8]))
    straight = throw_to_joints(box_frame, 0.0)
    for pan in (np.radians(-12.0), np.radians(25.0)):
        turned = throw_to_joints(box_frame, pan)
        np.testing.assert_allclose(turned.q[1:], straight.q[1:])
        np.testing.assert_allclose(turned.q[0], straight.q[0] - pan)
        np.testing.assert_allclose(turned.qdot, straight.qdot)
        world = box_frame.rotated(pan)  # the library's own turn of a stored throw
        np.testing.assert_allclose(turned.release_position_m, world.release_position_m,
                                   atol=2e-4)
        np.testing.assert_allclose(turned.release_velocity_mps, world.release_velocity_mps,
                                   atol=1e-6)
    with pytest.raises(InputError, match="pan_rad"):
        throw_to_joints(box_frame, float("nan"))
    far = ThrowParameters(np.zeros(5), np.zeros(5), np.array([1.5, 0.0, 1.3]), np.ones(3))
    with pytest.raises(InputError, match="outside the arm's reach"):
        throw_to_joints(far, 0.0)


def test_joint_velocities_give_the_release_velocity():
    robot = jc.default_robot(jc.HumanArm())
    q = robot.inverse(np.array([0.3, -0.25, 1.3]), position_only=True)
    v = np.array([2.0, 0.4, 3.0])
    qdot = robot.joint_velocities(q, v)
    np.testing.assert_allclose(robot.jacobian(q)[:3] @ qdot, v, atol=1e-9)
    with pytest.raises(InputError, match="velocity_mps"):
        robot.joint_velocities(q, np.ones(2))


def test_forward_refuses_a_posture_past_a_stop():
    q = HOME_Q.copy()
    q[2] = np.radians(350.0)  # joint 3 stops at 341 deg
    with pytest.raises(InputError, match=r"q\[2\] \(joint 3\) must lie in \[19.0, 341.0\] deg"):
        Jaco().forward(q)
