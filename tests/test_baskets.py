"""Seed 001's five-basket robot env: spaces, rewards, kinematics, rendering, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import neurocoach.world  # noqa: F401  (registers the envs)
from neurocoach._validate import InputError
from neurocoach.world import BASKETS_ID, RING_THROW_ID
from neurocoach.world.baskets import BASKET_XY_M, BasketsEnv, basket_joints


def test_check_env_passes_and_registration_keeps_the_others():
    check_env(gym.make(BASKETS_ID, render_mode="rgb_array").unwrapped, skip_render_check=False)
    env = gym.make(BASKETS_ID)
    assert env.spec.max_episode_steps == 200
    assert RING_THROW_ID in gym.registry


@pytest.mark.parametrize("target, rewards", [
    (3, [-1.0, -1.0, -0.5, 1.0, -0.5]),
    (0, [1.0, -0.5, -1.0, -1.0, -1.0]),
])
def test_rewards_and_error_classes_follow_the_seed(target, rewards):
    env = BasketsEnv()
    env.reset(seed=1, options={"target": target})
    got, classes = [], []
    for a in range(5):
        _, r, term, trunc, info = env.step(a)
        got.append(r)
        classes.append(info["error_class"])
        assert info["error_baskets"] == a - target and not term and not trunc
    assert got == rewards
    assert classes == [int(np.clip(a - target, -2, 2) + 2) for a in range(5)]


def test_two_dof_kinematics_reach_each_basket():
    for b in range(5):
        angle, ext = basket_joints(b)
        tip = np.array([-np.sin(angle), np.cos(angle)]) * ext
        np.testing.assert_allclose(tip, BASKET_XY_M[b], atol=1e-12)
    assert basket_joints(0)[0] > 0 > basket_joints(4)[0]  # left baskets turn left
    assert len({round(basket_joints(b)[1], 6) for b in range(5)}) == 3  # extension varies


def test_render_draws_the_scene_and_shows_the_move():
    env = BasketsEnv(render_mode="rgb_array")
    env.reset(seed=0, options={"target": 2})
    start = env.render()
    assert start.shape == (480, 640, 3) and start.dtype == np.uint8
    env.step(4)
    moved = env.render()
    assert np.abs(moved.astype(int) - start.astype(int)).sum() > 1000
    assert BasketsEnv().render() is None


def test_random_target_uses_the_env_rng():
    env = BasketsEnv()
    targets = {env.reset(seed=s)[1]["target"] for s in range(40)}
    assert targets == set(range(5))
    assert env.reset(seed=7)[1] == BasketsEnv().reset(seed=7)[1]


def test_bad_input_is_refused():
    env = BasketsEnv()
    with pytest.raises(InputError):
        env.reset(options={"target": 5})
    env.reset(seed=0)
    with pytest.raises(InputError):
        env.step(7)
    with pytest.raises(InputError):
        BasketsEnv(render_mode="human")
    with pytest.raises(RuntimeError):
        BasketsEnv().step(0)


def test_the_ids_register_on_import_neurocoach_and_import_nothing_heavy():
    """As gymnasium_robotics's do: ``import neurocoach`` is enough for ``gymnasium.make``,
    and no environment module (nor MuJoCo) is imported until one is made."""
    import subprocess
    import sys

    code = ("import sys, gymnasium, neurocoach\n"
            "ids = sorted(k for k in gymnasium.registry if k.startswith('neurocoach/'))\n"
            "heavy = [m for m in ('mujoco', 'neurocoach.world.baskets',\n"
            "                     'neurocoach.world.precision_ball.env') if m in sys.modules]\n"
            "env = gymnasium.make('neurocoach/Baskets-v0')\n"
            "old = gymnasium.make('neurocoach.world:neurocoach/Baskets-v0')\n"
            "print(len(ids), heavy, type(env.unwrapped).__name__, type(old.unwrapped).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out == ["7", "[]", "BasketsEnv", "BasketsEnv"]
