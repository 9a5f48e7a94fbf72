"""Stable-Baselines3 accepts every PrecisionBall id and trains DDPG+HER on it (smoke run)."""

import warnings

import gymnasium
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")
from stable_baselines3 import DDPG, HerReplayBuffer  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402

import neurocoach.world as world  # noqa: E402

ALL_IDS = [world.PRECISION_BALL_ID, *world.PRECISION_BALL_STAGE_IDS.values(),
           world.PRECISION_BALL_GAME_ID]


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sb3_checker_passes(env_id):
    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any SB3 complaint fails the test
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum)")
        check_env(env.unwrapped, warn=True, skip_render_check=True)
    env.close()


def test_sb3_checker_passes_with_every_opponent_observed():
    env = gymnasium.make(world.PRECISION_BALL_ID, observe_opponents=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum)")
        check_env(env.unwrapped, warn=True, skip_render_check=True)
    env.close()


def test_ddpg_her_runs_256_steps_and_relabels_with_compute_reward():
    env = gymnasium.make(world.PRECISION_BALL_STAGE_IDS[1])
    model = DDPG(
        "MultiInputPolicy", env, seed=0, learning_starts=192, batch_size=32, buffer_size=1024,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        policy_kwargs={"net_arch": [32, 32]}, device="cpu",
    )
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    buffer = model.replay_buffer
    assert buffer.size() > 0
    batch = buffer.sample(256, env=model.get_vec_normalize_env())
    rewards = batch.rewards.cpu().numpy().ravel()
    achieved = batch.next_observations["achieved_goal"].cpu().numpy()
    desired = batch.next_observations["desired_goal"].cpu().numpy()
    # Relabelled or not, each reward is compute_reward of the stored goals plus the
    # step's goal-independent penalty (a non-positive whole number).
    penalties = rewards - env.unwrapped.compute_reward(achieved, desired, None)
    assert np.all(penalties <= 0) and np.allclose(penalties, np.round(penalties))
    # Hindsight goals turn the random policy's failures into successes.
    assert np.mean(rewards == 0.0) > 0.1
