"""The robot moves only while the loop beats: a stale heartbeat or a stop halts it at once."""

import threading
import time

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.robot.basket_arm import START_JOINTS, BasketArm
from neurocoach.robot.safety import RobotArm, SafeRobot
from neurocoach.world.baskets import basket_joints


class EndlessArm:
    """An arm whose motion never ends, recording when it was halted."""

    def __init__(self):
        self.steps = 0
        self.halted_at = None
        self.lock = threading.Lock()

    def start_motion(self, target):
        self.halted_at = None

    def step(self, dt_s):
        self.steps += 1
        return True

    def halt(self):
        self.halted_at = time.monotonic()


def test_a_lost_heartbeat_halts_the_arm_within_100_ms_of_its_timeout():
    arm = EndlessArm()
    robot = SafeRobot(arm, heartbeat_timeout_s=0.2, tick_s=0.01)
    try:
        robot.beat()
        assert robot.move("anywhere")
        for _ in range(20):  # the loop beats for 0.2 s: the arm keeps moving
            time.sleep(0.01)
            robot.beat()
        assert robot.moving and arm.halted_at is None
        last_beat = time.monotonic()
        deadline = time.monotonic() + 2.0
        while arm.halted_at is None and time.monotonic() < deadline:
            time.sleep(0.002)
        assert arm.halted_at is not None
        overdue = arm.halted_at - (last_beat + 0.2)
        assert -0.005 <= overdue <= 0.1, overdue
        assert not robot.moving
        assert [h.reason for h in robot.halts] == ["heartbeat lost"]
        steps = arm.steps
        time.sleep(0.05)
        assert arm.steps == steps  # no tick moves it after the halt
    finally:
        robot.close()


def test_a_stale_heartbeat_refuses_new_motions():
    robot = SafeRobot(EndlessArm(), heartbeat_timeout_s=0.05)
    try:
        time.sleep(0.1)
        assert not robot.move("x")
        robot.beat()
        assert robot.move("x")
    finally:
        robot.close()


def test_stop_halts_at_once_and_holds_until_released():
    arm = EndlessArm()
    robot = SafeRobot(arm)
    try:
        robot.beat()
        robot.move("x")
        t = time.monotonic()
        robot.stop("operator")
        assert arm.halted_at is not None and arm.halted_at - t < 0.1
        assert robot.stopped and not robot.moving
        assert robot.halts[-1].reason == "operator" and robot.halts[-1].delay_s < 0.1
        robot.beat()
        assert not robot.move("x")  # stopped: nothing starts
        robot.release()
        assert robot.move("x")
    finally:
        robot.close()


def test_an_object_without_the_three_methods_is_not_a_robot():
    with pytest.raises(TypeError, match="RobotArm"):
        SafeRobot(object())
    assert isinstance(BasketArm(), RobotArm)


def test_the_basket_arm_reaches_each_basket_on_a_minimum_jerk_path():
    arm = BasketArm(move_s=0.5)
    for basket in range(5):
        arm.start_motion(basket)
        path = []
        while arm.step(0.01):
            path.append(arm.joints.copy())
        np.testing.assert_allclose(arm.joints, basket_joints(basket))
        # minimum jerk: half way in time is half way in space, and the speed is smooth
        assert len(path) == 49
        mid = path[24]
        start = path[0] - (path[1] - path[0])
        assert np.allclose(mid, (start + basket_joints(basket)) / 2, atol=0.02)
    arm.start_motion(None)
    while arm.step(0.01):
        pass
    np.testing.assert_allclose(arm.joints, START_JOINTS)
    with pytest.raises(InputError, match="basket"):
        arm.start_motion(7)


def test_the_basket_arm_halts_where_it_is():
    arm = BasketArm(move_s=0.5)
    arm.start_motion(0)
    for _ in range(10):
        arm.step(0.01)
    here = arm.joints.copy()
    arm.halt()
    assert not arm.step(0.01)
    np.testing.assert_array_equal(arm.joints, here)


def test_the_jaco_moves_within_its_limits_and_halts_mid_way():
    from neurocoach.robot.jaco import HOME_Q, JOINT_LIMITS_RAD
    from neurocoach.robot.jaco_motion import JacoArm

    arm = JacoArm(move_s=0.2)
    target = np.array(HOME_Q, float) + 0.2
    arm.start_motion(target)
    grip0 = arm.grip_position_m()
    arm.step(0.05)
    arm.halt()
    here = arm.q.copy()
    assert not arm.step(0.05)
    np.testing.assert_array_equal(arm.q, here)
    assert not np.allclose(arm.grip_position_m(), grip0)  # MuJoCo's kinematics moved too
    arm.start_motion(target)
    while arm.step(0.02):
        pass
    np.testing.assert_allclose(arm.q, target)
    beyond = np.array(HOME_Q, float)
    i = int(np.flatnonzero(np.isfinite(JOINT_LIMITS_RAD[:, 1]))[0])
    beyond[i] = JOINT_LIMITS_RAD[i, 1] + 0.1
    with pytest.raises(InputError, match=f"joint {i + 1}"):
        arm.start_motion(beyond)
    with pytest.raises(InputError, match="shape"):
        arm.start_motion([0.0, 1.0])
