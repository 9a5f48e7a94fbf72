"""Tests of the human-arm kinematics (neurocoach.people.arm)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from neurocoach._validate import InputError
from neurocoach.people.arm import (
    ACTION_DIMENSIONS,
    JOINT_LIMITS_DEG,
    HumanArm,
    dh_transform,
)

ARM = HumanArm()
DOWN = np.array([0.0, 0.0, -1.0])


def _rot(axis, angle):
    return Rotation.from_rotvec(np.asarray(axis, dtype=float) * angle)


def _independent_junctions(arm, q):
    """Anatomical composition of rotations, written without DH frames."""
    out = []
    for yaw, flex, abd, elbow, wrist in q:
        trunk = _rot([0, 0, 1], yaw)
        shoulder = trunk.apply([0.0, -arm.shoulder_offset_m, arm.shoulder_height_m])
        upper = trunk * _rot([0, -1, 0], flex) * _rot([-1, 0, 0], abd)
        elbow_p = shoulder + upper.apply(DOWN * arm.upper_arm_m)
        fore = upper * _rot([0, -1, 0], elbow)
        wrist_p = elbow_p + fore.apply(DOWN * arm.forearm_m)
        hand = fore * _rot([0, -1, 0], wrist)
        palm_p = wrist_p + hand.apply(DOWN * arm.palm_m)
        out.append([shoulder, elbow_p, wrist_p, palm_p])
    return np.array(out)


def test_dh_transform_is_the_standard_product():
    theta, d, a, alpha = 0.3, 0.2, 0.5, -0.7
    rz = np.eye(4)
    rz[:3, :3] = _rot([0, 0, 1], theta).as_matrix()
    tz = np.eye(4)
    tz[2, 3] = d
    tx = np.eye(4)
    tx[0, 3] = a
    rx = np.eye(4)
    rx[:3, :3] = _rot([1, 0, 0], alpha).as_matrix()
    np.testing.assert_allclose(dh_transform(theta, d, a, alpha), rz @ tz @ tx @ rx, atol=1e-15)
    assert dh_transform(np.zeros((7, 5)), 0.0, 1.0, 0.0).shape == (7, 5, 4, 4)


def test_winter_segment_lengths():
    arm = HumanArm(height_m=1.75)
    assert arm.shoulder_height_m == pytest.approx(0.818 * 1.75)
    assert arm.shoulder_offset_m == pytest.approx(0.259 * 1.75 / 2)
    assert arm.upper_arm_m == pytest.approx(0.186 * 1.75)
    assert arm.forearm_m == pytest.approx(0.146 * 1.75)
    assert arm.palm_m == pytest.approx(0.108 * 1.75 / 2)


def test_zero_posture_is_the_arm_hanging_at_the_right_side():
    pos = ARM.junction_positions_m(np.zeros(5))[0]
    side = -ARM.shoulder_offset_m
    np.testing.assert_allclose(pos[0], [0.0, side, ARM.shoulder_height_m], atol=1e-12)
    np.testing.assert_allclose(
        pos[3], [0.0, side, ARM.shoulder_height_m - ARM.upper_arm_m - ARM.forearm_m - ARM.palm_m],
        atol=1e-12,
    )


def test_positive_joints_move_the_way_their_names_say():
    def palm(q_deg):
        return ARM.junction_positions_m(np.radians(q_deg))[0, 3]

    rest = palm([0, 0, 0, 0, 0])
    assert palm([0, 45, 0, 0, 0])[0] > rest[0] + 0.2  # flexion: forward
    assert palm([0, 0, 45, 0, 0])[1] < rest[1] - 0.2  # abduction: out to the right
    assert palm([0, 0, 0, 90, 0])[0] > rest[0] + 0.2  # elbow flexion: forearm forward
    assert palm([0, 90, 0, 0, 30])[2] > palm([0, 90, 0, 0, 0])[2]  # palmar flexion
    assert palm([30, 0, 0, 0, 0])[0] > rest[0]  # trunk yaw left swings the right arm forward


def test_dh_kinematics_match_an_independent_rotation_composition():
    rng = np.random.default_rng(0)
    lim = np.radians(np.asarray(JOINT_LIMITS_DEG))
    q = rng.uniform(lim[:, 0], lim[:, 1], size=(50, 5))
    for arm in (ARM, HumanArm(height_m=1.52)):
        np.testing.assert_allclose(
            arm.junction_positions_m(q), _independent_junctions(arm, q), atol=1e-12
        )


def test_link_lengths_stay_constant():
    rng = np.random.default_rng(1)
    pos = ARM.junction_positions_m(rng.uniform(-2, 2, size=(100, 5)))
    lengths = np.linalg.norm(np.diff(pos, axis=1), axis=2)
    np.testing.assert_allclose(
        lengths, np.broadcast_to([ARM.upper_arm_m, ARM.forearm_m, ARM.palm_m], (100, 3))
    )
    # the shoulder stays on its circle at shoulder height around the trunk axis
    np.testing.assert_allclose(np.hypot(pos[:, 0, 0], pos[:, 0, 1]), ARM.shoulder_offset_m)
    np.testing.assert_allclose(pos[:, 0, 2], ARM.shoulder_height_m)


def test_velocities_match_finite_differences_along_a_trajectory():
    t = np.linspace(0.0, 0.5, 11)
    q0 = np.radians([10, 20, 10, 40, 0])
    amp = np.radians([20, 60, 15, 50, 30])
    freq = np.array([1.0, 2.0, 1.5, 2.5, 3.0])

    def q_of(time):
        return q0 + amp * np.sin(freq * np.asarray(time)[:, None])

    qdot = amp * freq * np.cos(freq * t[:, None])
    h = 1e-6
    fd = (ARM.junction_positions_m(q_of(t + h)) - ARM.junction_positions_m(q_of(t - h))) / (2 * h)
    vel = ARM.junction_velocities_mps(q_of(t), qdot)
    np.testing.assert_allclose(vel, fd, atol=1e-7)
    assert np.all(np.linalg.norm(vel[:, 0], axis=1) > 0)  # trunk yaw moves the shoulder


def test_action_vector_and_release():
    rng = np.random.default_rng(2)
    q = rng.uniform(-1, 1, (4, 5))
    qdot = rng.uniform(-3, 3, (4, 5))
    action = ARM.action_vector(q, qdot)
    assert action.shape == (4, 18)
    assert len(ACTION_DIMENSIONS) == 18
    assert ACTION_DIMENSIONS[0] == "shoulder_x_m" and ACTION_DIMENSIONS[-1] == "wrist_vz_mps"
    pos = ARM.junction_positions_m(q)
    vel = ARM.junction_velocities_mps(q, qdot)
    np.testing.assert_allclose(action[:, :9], pos[:, :3].reshape(4, 9))
    np.testing.assert_allclose(action[:, 9:], vel[:, :3].reshape(4, 9))
    release_p, release_v = ARM.release(q, qdot)
    np.testing.assert_allclose(release_p, pos[:, 3])
    np.testing.assert_allclose(release_v, vel[:, 3])


def test_joint_limits():
    inside = np.radians([[0, 40, 10, 30, 10]])
    outside = np.radians([[0, 40, 10, 170, 10]])
    assert ARM.within_limits(inside)[0]
    assert not ARM.within_limits(outside)[0]
    assert ARM.within_limits(ARM.clip_to_limits(outside))[0]


def test_bad_input_raises_input_error():
    with pytest.raises(InputError, match="q must have shape"):
        ARM.junction_positions_m(np.zeros((3, 4)))
    with pytest.raises(InputError, match="height_m"):
        HumanArm(height_m=3.0)
