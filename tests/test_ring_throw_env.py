"""Tests of the ring-throw Gymnasium environment."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import neurocoach.world
from neurocoach._validate import InputError
from neurocoach.people.throwers import ExpertThrower
from neurocoach.world.ring_throw import RingConfiguration, state_index_of
from neurocoach.world.ring_throw_env import RingThrowEnv


@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space")
def test_env_passes_gymnasium_checker():
    env = gymnasium.make("neurocoach/RingThrow-v0")
    check_env(env.unwrapped)


def test_make_after_import_and_registration_is_idempotent():
    neurocoach.world.register_envs()
    neurocoach.world.register_envs()
    env = gymnasium.make("neurocoach/RingThrow-v0")
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert 0 <= info["state_index"] < 36
    env.close()


def test_reset_picks_the_requested_state():
    env = RingThrowEnv()
    for state in (0, 17, 35):
        obs, info = env.reset(seed=1, options={"state": state})
        assert info["state_index"] == state
        assert state_index_of([obs[0]], [obs[1]], [obs[2]])[0] == state
    with pytest.raises(InputError, match="state"):
        env.reset(options={"state": 36})


def test_same_seed_gives_identical_rollouts():
    def rollout(seed):
        env = RingThrowEnv()
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        records = []
        for _ in range(10):
            action = env.action_space.sample()
            obs2, reward, terminated, truncated, info = env.step(action)
            records.append((obs.tobytes(), action.tobytes(), reward, terminated, truncated,
                            info["miss_radial_m"], info["state_index"]))
            obs, _ = env.reset()
        return records

    assert rollout(11) == rollout(11)
    assert rollout(11) != rollout(12)


def test_noiseless_expert_throw_earns_reward_one():
    env = RingThrowEnv()
    obs, _ = env.reset(seed=0, options={"state": 4})
    cfg = RingConfiguration(obs[:1].astype(float), obs[1:2].astype(float), obs[2:].astype(float))
    expert = ExpertThrower(joint_noise_rad=0.0, velocity_noise_fraction=0.0)
    throw = expert.intended_throw(cfg, np.radians(40.0))
    action = np.concatenate([throw.release_position_m[0], throw.release_velocity_mps[0]])
    _, reward, terminated, truncated, info = env.step(action.astype(np.float32))
    assert reward == 1.0 and info["success"] and terminated and not truncated
    assert info["miss_radial_m"] < 0.01


def test_bad_action_raises_input_error():
    env = RingThrowEnv()
    env.reset(seed=0)
    with pytest.raises(InputError, match="action"):
        env.step(np.zeros(5))
