"""Retargeting reproduces a demonstrated ball release on an arm of another size."""

import numpy as np

from neurocoach.people.arm import HumanArm
from neurocoach.people.throwers import ExpertThrower, Throw
from neurocoach.robot.imitation import joints_from_junctions, retarget
from neurocoach.world.ring_throw import draw_configurations


def test_retargeted_throw_releases_the_ball_as_the_demonstrator_did():
    rng = np.random.default_rng(0)
    expert = ExpertThrower(height_m=1.60)
    config = draw_configurations(np.arange(36), rng)
    demo = expert.throw(config, rng)
    robot = HumanArm(height_m=1.80)
    q, qdot = retarget(robot, demo.q, demo.release_position_m, demo.release_velocity_mps)
    copy = Throw.from_joints(robot, q, qdot)
    np.testing.assert_allclose(copy.release_position_m, demo.release_position_m, atol=1e-5)
    np.testing.assert_allclose(copy.release_velocity_mps, demo.release_velocity_mps, atol=1e-6)
    naive = Throw.from_joints(robot, demo.q, demo.qdot)  # same joints, other arm
    assert np.abs(naive.release_position_m - demo.release_position_m).max() > 0.02


def test_junction_action_of_a_real_throw_gives_back_its_joints():
    rng = np.random.default_rng(1)
    arm = HumanArm()
    config = draw_configurations(np.arange(36), rng)
    demo = ExpertThrower().throw(config, rng)
    start = demo.q + rng.normal(0, 0.05, demo.q.shape)
    q, qdot = joints_from_junctions(arm, demo.action_vector, start)
    np.testing.assert_allclose(arm.action_vector(q, qdot), demo.action_vector, atol=1e-5)
