"""PrecisionBall anchors: the physics oracle plays far better than a random policy."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.world.precision_ball_env import PrecisionBallEnv
from neurocoach.world.precision_ball_oracle import (
    _AROUND_MARGIN_M,
    _AROUND_TRIES,
    PhysicsOracle,
    measure_anchors,
    run_random_policy,
)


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


def test_measure_anchors_reports_both_on_the_same_starts():
    result = measure_anchors(n_episodes=3, seed=5, max_rollouts=4, stage=1)
    assert result.config["stage"] == 1 and result.n_episodes == 3
    assert result.oracle_success == 1.0 and result.random_success <= 1 / 3
    assert result.oracle_return > result.random_return
    with pytest.raises(InputError, match=r"^n_episodes must lie in \[1, 100000\]; got 0\.$"):
        measure_anchors(n_episodes=0)


def _blocked_start(lateral_m):
    """Red ball at (1.0, 0.75), jack 0.6 m down the court, a blue ball half-way across."""
    env = PrecisionBallEnv(stage=3, n_opponent=1)
    options = {"red_xy": [1.0, 0.75], "jack_xy": [1.6, 0.75],
               "blue_xy": [[1.3, 0.75 + lateral_m]]}
    env.reset(seed=0, options=options)
    return env, options


@pytest.mark.parametrize("lateral_m", [0.05, -0.05, 0.09, -0.1])
def test_go_around_turns_away_from_the_blocker_just_enough_to_clear_it(lateral_m):
    env, _ = _blocked_start(lateral_m)
    turn = PhysicsOracle(env)._go_around(env)
    # Away from the blocker: clockwise (negative) when it lies to the left (+y).
    assert np.sign(turn) == -np.sign(lateral_m)
    # The turned line from the red ball passes the blue ball's centre at exactly the
    # two radii plus the margin (geometry, independent of the closed form used).
    direction = np.array([np.cos(turn), np.sin(turn)])
    to_blue = np.array([0.3, lateral_m])
    distance = abs(direction[0] * to_blue[1] - direction[1] * to_blue[0])
    radii = env.sim.radii
    clear_m = radii[env._active_red] + radii[env.sim.blue[0]] + _AROUND_MARGIN_M
    assert distance == pytest.approx(clear_m, abs=1e-9)


def test_go_around_falls_smoothly_to_no_turn_as_the_blocker_leaves_the_line():
    turns = []
    for lateral_m in (0.10, 0.11, 0.115, 0.119):
        env, _ = _blocked_start(lateral_m)
        turns.append(abs(PhysicsOracle(env)._go_around(env)))
    assert turns == sorted(turns, reverse=True) and turns[-1] < 0.005
    env, _ = _blocked_start(0.125)  # clear of the line by more than the margin
    assert PhysicsOracle(env)._go_around(env) is None
    env, _ = _blocked_start(0.0)  # dead ahead: the turn would miss the jack
    assert PhysicsOracle(env)._go_around(env) is None


def test_oracle_rolls_past_a_blocker_on_the_far_side():
    env, options = _blocked_start(0.09)
    out = PhysicsOracle(env).play(seed=0, options=options)
    assert out["success"] and out["rollouts"] <= _AROUND_TRIES
    assert env.sim.positions()[env._active_red][1] < 0.75
