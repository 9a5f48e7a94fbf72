"""PrecisionBallGame-v0: four balls a side, bocce scoring, turn order, the modified reward."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from neurocoach._validate import InputError
from neurocoach.world.precision_ball.game import (
    BALLS_PER_SIDE,
    PrecisionBallGameEnv,
    ScriptedOpponent,
    bocce_score,
)


def test_bocce_score_counts_balls_closer_than_the_opponents_best():
    assert bocce_score([0.1, 0.2, 0.5, 0.9], [0.3, 0.4]) == (2, 0)
    assert bocce_score([0.35, 0.5], [0.1, 0.2, 0.3, 0.6]) == (0, 3)
    assert bocce_score([0.2, 0.3], []) == (2, 0)
    assert bocce_score([], []) == (0, 0)
    assert bocce_score([0.2, 0.1], [0.1, 0.4]) == (0, 0)  # a tie for the point


def _idle_game(seed, opponent=None, options=None, until_reply=False):
    env = PrecisionBallGameEnv(opponent=opponent)
    obs, info = env.reset(seed=seed, options=options)
    steps = [(obs, None, False, False, info)]
    while True:
        out = env.step(np.zeros(3, dtype=np.float32))
        steps.append(out)
        if out[2] or out[3] or (until_reply and out[4]["throw_over"]):
            return env, steps


#: A board late in the end: the jack, two red and two blue balls already played.
_LATE_BOARD = {"jack_xy": [1.5, 0.8], "red_xy": [[1.3, 0.6], [1.7, 1.0]],
               "blue_xy": [[1.6, 0.55], [1.25, 1.05]]}


def test_an_end_plays_all_eight_balls_and_scores_the_final_board():
    env, steps = _idle_game(seed=2)
    obs, reward, term, trunc, info = steps[-1]
    assert term and not trunc and not info["void"]
    assert info["balls_left"] == {"red": 0, "blue": 0}
    # An idle robot leaves its four balls in its reach; each throw times out.
    assert len(steps) - 1 == BALLS_PER_SIDE * env.throw_time_limit
    pos = env.sim.positions()
    on = env.sim.on_court()
    dist = np.linalg.norm(pos - pos[0], axis=1)
    red = dist[env.sim.red][on[env.sim.red]]
    blue = dist[env.sim.blue][on[env.sim.blue]]
    assert len(red) == BALLS_PER_SIDE
    assert (info["score"]["red"], info["score"]["blue"]) == bocce_score(red, blue)
    # The opponent rolls its balls towards the jack from the far end.
    assert np.mean(blue) < np.mean(red)
    throws = [s[4]["balls_left"]["red"] for s in steps[1:] if s[4]["throw_over"]]
    assert throws == [3, 2, 1, 0]


def test_a_noiseless_opponent_stops_its_ball_at_the_jack():
    env, steps = _idle_game(seed=5, opponent=ScriptedOpponent(speed_noise=0.0, aim_noise_rad=0.0),
                            until_reply=True)
    first_reply = steps[-1]
    assert first_reply[4]["throw_over"]
    jack = first_reply[0]["desired_goal"]
    blue = first_reply[4]["opponent_positions"]
    played = blue[np.isfinite(blue[:, 0])]
    assert len(played) == 1
    gap = np.linalg.norm(played[0] - jack) - 2 * env.sim.radii[0]
    assert 0.0 <= gap < 0.05


def test_the_side_not_holding_the_point_throws_next():
    jack = [1.5, 0.75]
    env = PrecisionBallGameEnv(opponent=ScriptedOpponent(0.0, 0.0))
    # Red holds the point: blue throws next; and the other way round.
    env.reset(seed=0, options={"jack_xy": jack, "red_xy": [[1.5, 0.89]], "blue_xy": [[1.5, 0.3]]})
    assert env.score() == (1, 0)
    assert env._next_side() == "blue"
    env.reset(seed=0, options={"jack_xy": jack, "red_xy": [[1.5, 0.3]], "blue_xy": [[1.5, 0.89]]})
    assert env.score() == (0, 1)
    assert env._next_side() == "red"


def test_modified_reward_in_the_game_and_compute_reward_agree():
    env, steps = _idle_game(seed=3, options=_LATE_BOARD)
    assert steps[-1][2] and steps[-1][4]["balls_left"] == {"red": 0, "blue": 0}
    body = steps[1:]
    achieved = np.array([s[0]["achieved_goal"] for s in body])
    desired = np.array([s[0]["desired_goal"] for s in body])
    infos = np.array([s[4] for s in body], dtype=object)
    rewards = np.array([s[1] for s in body])
    assert env.compute_reward(achieved, desired, infos) == pytest.approx(rewards)
    assert set(rewards) == {-1.0}


def test_observe_opponents_adds_every_blue_ball_and_changes_nothing_else():
    seen = PrecisionBallGameEnv(opponent=ScriptedOpponent(0.0, 0.0), observe_opponents=True)
    plain = PrecisionBallGameEnv(opponent=ScriptedOpponent(0.0, 0.0))
    for options in (None, _LATE_BOARD):
        obs, info = seen.reset(seed=4, options=options)
        other, _ = plain.reset(seed=4, options=options)
        while True:
            blue = info["opponent_positions"]
            assert obs["opponents"].shape == (3 * BALLS_PER_SIDE,)
            assert np.array_equal(obs["opponents"].reshape(-1, 3),
                                  np.where(np.isfinite(blue), blue, 0.0))
            assert set(obs) - set(other) == {"opponents"}
            assert all(np.array_equal(obs[k], other[k]) for k in other)
            if info.get("throw_over"):
                break
            obs, _, _, _, info = seen.step(np.zeros(3, dtype=np.float32))
            other = plain.step(np.zeros(3, dtype=np.float32))[0]
        # the first end: blue's reply to the robot's first ball; the late board: its two
        assert np.isfinite(blue[:, 0]).sum() >= (1 if options is None else 2)
    assert seen.init_kwargs["observe_opponents"] is True
    check_env(PrecisionBallGameEnv(observe_opponents=True), skip_render_check=True)


def test_the_game_is_seeded():
    a = _idle_game(seed=9, options=_LATE_BOARD)[1]
    b = _idle_game(seed=9, options=_LATE_BOARD)[1]
    assert [s[4]["score"] for s in a] == [s[4]["score"] for s in b]
    assert np.array_equal(a[-1][0]["observation"], b[-1][0]["observation"])


def test_game_input_is_checked():
    with pytest.raises(InputError, match=r"^speed_noise must lie in \[0, 1\]; got 2\.$"):
        ScriptedOpponent(speed_noise=2.0)
    with pytest.raises(InputError, match="opponent must be a ScriptedOpponent"):
        PrecisionBallGameEnv(opponent="me")
    env = PrecisionBallGameEnv()
    with pytest.raises(InputError, match=r"options\['red_xy'\]"):
        env.reset(options={"red_xy": [[1.0, 0.5]] * 4})
    env.reset(seed=0)
    with pytest.raises(InputError, match=r"^action must be 3 finite numbers"):
        env.step(np.array([0.0, np.nan, 0.0]))
