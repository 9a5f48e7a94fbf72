"""PrecisionBall anchors: the physics oracle plays far better than a random policy."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.world.precision_ball.env import PrecisionBallEnv
from neurocoach.world.precision_ball.oracle import (
    _AIM_GAP_M,
    GRIPPER_GAIN_MPS,
    PhysicsOracle,
    measure_anchors,
    run_random_policy,
)
from neurocoach.world.precision_ball.physics import launch_speed_for_distance


@pytest.mark.parametrize(("stage", "ball", "friction"),
                         [(1, "default", 0.1), (2, "default", 0.1), (2, "boccia", 1.0),
                          (3, "bocce", 0.4)])
def test_oracle_wins_where_a_random_policy_does_not(stage, ball, friction):
    env = PrecisionBallEnv(stage=stage, ball=ball, friction=friction)
    oracle = PhysicsOracle(env, max_rollouts=8)
    results = [oracle.play(seed=100 + k) for k in range(3)]
    assert all(r["success"] for r in results)
    # The oracle never pays a touch penalty: its return is -1 per step before the hold.
    assert all(r["return"] == -(r["steps"] - 2) for r in results)
    random = run_random_policy(env, 3, seed=100)
    assert sum(r["success"] for r in random) < len(results)
    assert np.mean([r["return"] for r in random]) < np.mean([r["return"] for r in results])


def test_oracle_first_guess_comes_from_the_textbook():
    """On an open court the textbook launch speed is close enough to win in few tries."""
    env = PrecisionBallEnv(stage=3, n_opponent=0)
    oracle = PhysicsOracle(env)
    out = oracle.play(seed=0, options={"red_xy": [1.0, 0.75], "jack_xy": [1.6, 0.75]})
    assert out["success"] and out["rollouts"] <= 3


def test_textbook_shot_is_the_oracles_first_guess_unsimulated():
    """max_rollouts=0 plays straight at the jack with the textbook launch size."""
    env = PrecisionBallEnv(stage=3, n_opponent=0)
    env.reset(seed=0, options={"red_xy": [1.0, 0.75], "jack_xy": [1.6, 0.75]})
    textbook = PhysicsOracle(env, max_rollouts=0)
    plan = textbook.plan()
    assert textbook.rollouts_used == 0
    radius = env.sim.radii[0]  # the default set: every ball 0.11 m
    dist = 0.6 - 2 * radius - _AIM_GAP_M
    size = launch_speed_for_distance(dist, 0.1, 0.04) / GRIPPER_GAIN_MPS
    np.testing.assert_allclose(plan.strike, [size, 0.0, 0.0], atol=1e-12)


def test_textbook_shot_loses_where_a_ball_is_in_the_way_and_the_oracle_wins():
    """A start drawn by the env (seed found by a one-off search) with an opponent's ball
    across the line: the simulated search finds the shot, the textbook one misses."""
    env = PrecisionBallEnv(stage=3)
    assert not PhysicsOracle(env, max_rollouts=0).play(seed=2419282507)["success"]
    out = PhysicsOracle(env).play(seed=2419282507)
    assert out["success"] and out["rollouts"] <= 3


def test_measure_anchors_reports_all_three_on_the_same_starts():
    result = measure_anchors(n_episodes=3, seed=5, max_rollouts=4, stage=1)
    assert result.config["stage"] == 1 and result.n_episodes == 3
    assert result.oracle_success == 1.0 and result.random_success <= 1 / 3
    assert result.oracle_return > result.random_return
    # stage 1 has no strike to plan: the textbook reach is the oracle's
    assert (result.textbook_success, result.textbook_return) == (
        result.oracle_success, result.oracle_return)
    with pytest.raises(InputError, match=r"^n_episodes must lie in \[1, 100000\]; got 0\.$"):
        measure_anchors(n_episodes=0)
