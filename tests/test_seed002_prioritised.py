"""Issue 23's fourth ablation: a HER buffer that draws half of each batch from episodes in
which the red ball moved (neurocoach.experiments.seed002.prioritised)."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.vec_env import DummyVecEnv

from neurocoach._validate import InputError
from neurocoach.experiments.seed002 import config as cfg
from neurocoach.experiments.seed002.prioritised import MOVED_TOL_M, BallMovedReplayBuffer
from neurocoach.world.precision_ball.env import PrecisionBallEnv
from neurocoach.world.precision_ball.oracle import PhysicsOracle


def _episode(env, seed: int, strike: bool) -> list[tuple]:
    """One stage-3 episode's transitions: the textbook strike, or the gripper held still."""
    obs, _ = env.reset(seed=seed)
    plan = PhysicsOracle(env, max_rollouts=0).plan() if strike else None
    rows = []
    while True:
        action = plan.action(env) if strike else np.zeros(3, np.float32)
        nxt, reward, term, trunc, info = env.step(action)
        rows.append((obs, nxt, action, reward, term or trunc, info))
        obs = nxt
        if term or trunc:
            return rows


@pytest.fixture(scope="module")
def episodes():
    env = PrecisionBallEnv(stage=3)
    return {"still": [_episode(env, s, False) for s in (1, 2, 3)],
            "struck": [_episode(env, s, True) for s in (4, 5)]}


def _filled(cls, episodes, order, **kwargs):
    """A buffer of one env holding the episodes named in ``order``."""
    venv = DummyVecEnv([lambda: PrecisionBallEnv(stage=3)])
    buffer = cls(4000, venv.observation_space, venv.action_space, env=venv,
                 n_sampled_goal=4, goal_selection_strategy="future", copy_info_dict=True,
                 **kwargs)
    used = {"still": 0, "struck": 0}
    for kind in order:
        for obs, nxt, action, reward, done, info in episodes[kind][used[kind]]:
            buffer.add({k: v[None] for k, v in obs.items()},
                       {k: v[None] for k, v in nxt.items()}, action[None],
                       np.array([reward]), np.array([done]), [info])
        used[kind] += 1
    return buffer


def _goal_travel_m(rows) -> float:
    start = rows[0][0]["achieved_goal"]
    return max(float(np.linalg.norm(r[1]["achieved_goal"] - start)) for r in rows)


def test_a_resting_ball_stays_put_and_a_struck_one_travels(episodes):
    still = [_goal_travel_m(e) for e in episodes["still"]]
    struck = [_goal_travel_m(e) for e in episodes["struck"]]
    assert max(still) < 1e-3 < MOVED_TOL_M  # the module's stated bound
    assert min(struck) > 10 * MOVED_TOL_M


def test_episodes_are_marked_when_they_end(episodes):
    buffer = _filled(BallMovedReplayBuffer, episodes, ["still", "struck", "still"])
    n = [len(episodes["still"][0]), len(episodes["struck"][0]), len(episodes["still"][1])]
    flags = buffer.episode_moved[:sum(n), 0]
    expected = np.r_[np.zeros(n[0], bool), np.ones(n[1], bool), np.zeros(n[2], bool)]
    np.testing.assert_array_equal(flags, expected)
    assert (buffer.n_episodes, buffer.n_moved_episodes) == (3, 1)


def test_without_a_moved_episode_it_samples_exactly_as_sb3(episodes):
    """No ball moved (or a share of 0): the batch is SB3's own, draw for draw."""
    for order, fraction in ((["still", "still", "still"], 0.5),
                            (["still", "struck", "still"], 0.0)):
        ours = _filled(BallMovedReplayBuffer, episodes, order,
                       moved_batch_fraction=fraction)
        theirs = _filled(HerReplayBuffer, episodes, order)
        np.random.seed(7)
        a = ours.sample(64)
        np.random.seed(7)
        b = theirs.sample(64)
        for key in a.observations:
            np.testing.assert_array_equal(a.observations[key], b.observations[key])
        np.testing.assert_array_equal(a.rewards, b.rewards)
        np.testing.assert_array_equal(a.actions, b.actions)


def test_half_of_each_batch_comes_from_episodes_that_moved_the_ball(episodes):
    order = ["still", "struck", "still", "still"]
    buffer = _filled(BallMovedReplayBuffer, episodes, order, moved_batch_fraction=0.5)
    moved_rows = {tuple(np.round(o["observation"], 9))
                  for o, *_ in episodes["struck"][0]}
    n_moved = len(episodes["struck"][0])
    share = n_moved / int((buffer.ep_length[:, 0] > 0).sum())  # of the valid transitions
    np.random.seed(0)
    batch = buffer.sample(4000)
    drawn = np.asarray(batch.observations["observation"])
    from_moved = np.mean([tuple(np.round(row, 9)) in moved_rows for row in drawn])
    expected = 0.5 + 0.5 * share  # half from moved episodes, half from all
    assert abs(from_moved - expected) < 4 * np.sqrt(expected * (1 - expected) / 4000)
    # relabelled and real transitions both draw from them (the batch is shuffled first)
    n_virtual = int(buffer.her_ratio * 4000)
    real = np.mean([tuple(np.round(r, 9)) in moved_rows for r in drawn[n_virtual:]])
    assert real > share + 0.2


def test_the_ablation_is_ddpg_her_with_the_buffer_at_stages_2_and_3():
    from neurocoach.experiments.seed002.agents import her_kwargs
    from neurocoach.experiments.seed002.study import Seed002Config

    settings = cfg.algorithm_settings("ddpg_her_ball_moved", "small")
    base = cfg.algorithm_settings("ddpg_her", "small")
    assert {k: v for k, v in settings.items() if k != "moved_batch_fraction"} == base
    assert her_kwargs(settings)["replay_buffer_class"] is BallMovedReplayBuffer
    assert her_kwargs(settings)["replay_buffer_kwargs"]["moved_batch_fraction"] == 0.5
    assert her_kwargs(base)["replay_buffer_class"] is HerReplayBuffer
    with pytest.raises(InputError, match=r"ddpg_her_ball_moved runs at stages \[2, 3\] only"):
        Seed002Config(algorithms=("ddpg_her_ball_moved",), stages=(1, 3))
    with pytest.raises(InputError, match="moved_batch_fraction"):
        _filled(BallMovedReplayBuffer, {"still": []}, [], moved_batch_fraction=1.5)


def test_the_combined_ablation_is_both_changes_and_nothing_else():
    """``ddpg_her_seed_reward_ball_moved``: the seed's reward in training and the
    ball-moved batches, each as its own ablation has it."""
    from neurocoach.experiments.seed002.agents import her_kwargs
    from neurocoach.experiments.seed002.study import Seed002Config

    both = cfg.algorithm_settings("ddpg_her_seed_reward_ball_moved", "small")
    reward = cfg.algorithm_settings("ddpg_her_seed_reward", "small")
    moved = cfg.algorithm_settings("ddpg_her_ball_moved", "small")
    assert both == {**reward, "moved_batch_fraction": moved["moved_batch_fraction"]}
    assert both == {**moved, "train_our_penalties": reward["train_our_penalties"]}
    assert her_kwargs(both)["replay_buffer_class"] is BallMovedReplayBuffer
    assert cfg.train_env_options(both) == cfg.train_env_options(reward) != \
        cfg.train_env_options(moved)
    with pytest.raises(InputError, match=r"runs at stages \[2, 3\] only"):
        Seed002Config(algorithms=("ddpg_her_seed_reward_ball_moved",), stages=(1,))


def test_a_run_trains_with_the_buffer(tmp_path, monkeypatch):
    from neurocoach.experiments.seed002.study import RunSpec
    from neurocoach.experiments.seed002.train import train_run

    ended, sampled = [], []
    real_end, real_sample = (BallMovedReplayBuffer._compute_episode_length,
                             BallMovedReplayBuffer.sample)

    def end(self, env_idx):
        ended.append(env_idx)
        real_end(self, env_idx)

    def sample(self, batch_size, env=None):
        sampled.append(batch_size)
        return real_sample(self, batch_size, env)

    monkeypatch.setattr(BallMovedReplayBuffer, "_compute_episode_length", end)
    monkeypatch.setattr(BallMovedReplayBuffer, "sample", sample)
    settings = dict(cfg.algorithm_settings("ddpg_her_ball_moved", "small"), net_arch=[16, 16])
    spec = RunSpec("ddpg_her_ball_moved", 3, "default:0.1", 0)
    result = train_run(spec, tmp_path / spec.run_id, algo_class="BaselinesDDPG", her=True,
                       settings=settings, total_timesteps=320, rng_seed=0, eval_freq=320,
                       n_eval_episodes=1, n_final_episodes=1, checkpoint_freq=1000)
    assert result["timesteps"] >= 320
    assert sorted(ended) == [0, 0, 1, 1]  # 320 steps: two 80-step episodes per env
    assert sampled and set(sampled) == {int(settings["batch_size"])}


def test_the_buffer_survives_its_checkpoint(tmp_path, episodes):
    from stable_baselines3.common.save_util import load_from_pkl, save_to_pkl

    buffer = _filled(BallMovedReplayBuffer, episodes, ["still", "struck"],
                     moved_batch_fraction=0.25)
    save_to_pkl(tmp_path / "buffer", buffer)  # as SB3's save_replay_buffer does
    loaded = load_from_pkl(tmp_path / "buffer")  # a file this test wrote
    assert type(loaded) is BallMovedReplayBuffer and loaded.moved_batch_fraction == 0.25
    np.testing.assert_array_equal(loaded.episode_moved, buffer.episode_moved)
    assert (loaded.n_episodes, loaded.n_moved_episodes) == (2, 1)
