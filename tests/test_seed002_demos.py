"""DDPG+HER with the physics oracle's demonstrations (Nair et al. 2018)."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch as th  # noqa: E402
from stable_baselines3.common.logger import Logger  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

from neurocoach._validate import InputError  # noqa: E402
from neurocoach.experiments.seed002 import config as cfg  # noqa: E402
from neurocoach.experiments.seed002.agents import make_vec_env  # noqa: E402
from neurocoach.experiments.seed002.demos import (  # noqa: E402
    DemoDDPG,
    attach_demonstrations,
    play_demonstrations,
)
from neurocoach.experiments.seed002.models import build_model, load_model  # noqa: E402


def _model(stage=2, **overrides):
    venv = make_vec_env(stage, "default:0.1", 2, seed=0)
    venv = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=5.0)
    settings = dict(cfg.algorithm_settings("ddpg_her_demo", "small"), net_arch=[32, 32],
                    **overrides)
    model = build_model("DemoDDPG", settings, venv, seed=0, total_timesteps=2000, her=True)
    model.set_logger(Logger(None, []))
    return model


def test_demonstrations_are_the_oracles_successful_episodes_and_repeat_by_seed():
    a, b = _model(), _model()
    info = attach_demonstrations(a, 2, "default:0.1", 4, seed=11)
    attach_demonstrations(b, 2, "default:0.1", 4, seed=11)
    assert info["episodes"] == 4 and info["success"] >= 0.75  # the oracle finds 0.99
    n = a.demo_buffer.size()
    assert n * 2 >= info["transitions"] > 0
    np.testing.assert_array_equal(a.demo_buffer.actions[:n], b.demo_buffer.actions[:n])
    assert np.abs(a.demo_buffer.actions[:n]).max() <= 1.0
    # every episode has ended, so relabelled samples can be drawn from all of them
    batch = a.demo_buffer.sample(64, env=a.get_vec_normalize_env())
    assert batch.actions.shape == (64, 3)
    assert set(np.unique(batch.rewards.numpy())) <= {0.0, -1.0, -50.0, -51.0}


def test_demonstrations_planned_in_workers_are_the_same_episodes():
    one = play_demonstrations(2, "default:0.1", 3, seed=7)
    two = play_demonstrations(2, "default:0.1", 3, seed=7, n_workers=2)
    assert [len(e["actions"]) for e in one] == [len(e["actions"]) for e in two]
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a["actions"], b["actions"])
        np.testing.assert_array_equal(a["obs"]["observation"], b["obs"]["observation"])
        # each step's next observation is the following step's observation
        np.testing.assert_array_equal(a["next_obs"]["observation"][:-1],
                                      a["obs"]["observation"][1:])
        assert a["dones"][-1] and not a["dones"][:-1].any()
    with pytest.raises(InputError, match="n_workers"):
        play_demonstrations(2, "default:0.1", 1, seed=7, n_workers=0)


def test_training_without_demonstrations_is_refused():
    model = _model()
    with pytest.raises(InputError, match="attach_demonstrations"):
        model.train(1, batch_size=8)


def test_behaviour_cloning_pulls_the_actor_to_the_demonstrated_actions():
    def imitation_error(bc_weight):
        model = _model(bc_weight=bc_weight)
        attach_demonstrations(model, 2, "default:0.1", 3, seed=5)
        model.replay_buffer = model.demo_buffer  # train on demonstrations alone
        th.manual_seed(0)
        batch = model.demo_buffer.sample(256, env=model.get_vec_normalize_env())

        def error():
            with th.no_grad():
                return float(((model.actor(batch.observations) - batch.actions) ** 2).mean())

        before = error()
        model.train(200, batch_size=64)
        return before, error()

    before, cloned = imitation_error(1000.0)
    _, plain = imitation_error(0.0)
    # measured: 0.245 at the start, 0.117 with BC, 0.201 without
    assert cloned < 0.6 * before and cloned < 0.7 * plain


def test_the_saved_model_leaves_the_demonstrations_out_and_loads(tmp_path):
    model = _model()
    attach_demonstrations(model, 2, "default:0.1", 2, seed=1)
    model.save(tmp_path / "m.zip")
    loaded = load_model("DemoDDPG", tmp_path / "m.zip", model.get_env())
    assert isinstance(loaded, DemoDDPG) and loaded.demo_buffer is None
    assert loaded.bc_weight == model.bc_weight
    obs = model.get_env().reset()
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0],
                               model.predict(obs, deterministic=True)[0], atol=1e-6)


def test_bad_settings_are_refused():
    with pytest.raises(InputError, match="bc_weight"):
        _model(bc_weight=-1.0)
    model = _model()
    with pytest.raises(InputError, match="demo_episodes"):
        attach_demonstrations(model, 2, "default:0.1", 0, seed=0)


def test_a_demo_run_resumes_with_the_same_demonstrations_replanned(tmp_path):
    from neurocoach.experiments.seed002.runs import RESULT_FILE, RunSpec
    from neurocoach.experiments.seed002.train import train_run

    settings = dict(cfg.algorithm_settings("ddpg_her_demo", "small"), net_arch=[16, 16],
                    demo_episodes=3)
    kwargs = dict(algo_class="DemoDDPG", her=True, settings=settings, total_timesteps=400,
                  rng_seed=0, eval_freq=200, n_eval_episodes=1, n_final_episodes=1,
                  checkpoint_freq=200)
    spec = RunSpec("ddpg_her_demo", 2, "default:0.1", 0)
    first = train_run(spec, tmp_path / "run", **kwargs)
    assert first["demonstrations"]["episodes"] == 3 and first["resumed_from"] is None
    (tmp_path / "run" / RESULT_FILE).unlink()  # as if stopped after the last checkpoint
    again = train_run(spec, tmp_path / "run", **kwargs)
    assert again["resumed_from"] is not None
    assert again["demonstrations"] == first["demonstrations"]


def test_unrelabelled_demonstrations_keep_the_goal_each_action_was_aimed_at():
    from stable_baselines3 import HerReplayBuffer

    def sampled_goals_not_stored(relabel):
        model = _model()
        attach_demonstrations(model, 2, "default:0.1", 3, seed=4, relabel=relabel)
        buf = model.demo_buffer
        n = buf.size()
        stored = {tuple(g) for g in buf.observations["desired_goal"][:n].reshape(-1, 3)}
        np.random.seed(0)  # SB3's buffers sample with numpy's global stream
        batch = buf.sample(256)  # raw, unnormalised samples
        assert set(np.unique(batch.rewards.numpy())) <= {0.0, -1.0, -50.0, -51.0}
        goals = batch.observations["desired_goal"].numpy().astype(buf.observations[
            "desired_goal"].dtype)
        return isinstance(buf, HerReplayBuffer), np.mean([tuple(g) not in stored
                                                          for g in goals])

    her, relabelled = sampled_goals_not_stored(True)
    plain, unrelabelled = sampled_goals_not_stored(False)
    assert her and not plain
    assert unrelabelled == 0.0  # every goal is one the oracle was shown
    assert relabelled > 0.5  # HER's "future" goals: 4 in 5 samples, most of them new


def test_pretraining_clones_the_demonstrations_before_any_interaction():
    model = _model()
    attach_demonstrations(model, 2, "default:0.1", 3, seed=5, relabel=False)
    th.manual_seed(0)
    batch = model.demo_buffer.sample(256, env=model.get_vec_normalize_env())

    def error(actor):
        with th.no_grad():
            return float(((actor(batch.observations) - batch.actions) ** 2).sum(1).mean())

    before = error(model.actor)
    critic_before = [p.detach().clone() for p in model.critic.parameters()]
    out = model.pretrain(300, batch_size=64)
    assert out["steps"] == 300 and np.isfinite(out["critic_loss"])
    assert model.num_timesteps == 0  # no environment step was taken
    # measured: 0.74 at the start, 0.074 after 300 steps (0.077 for the target; 32 x 32)
    assert error(model.actor) < 0.25 * before
    assert error(model.actor_target) < 0.25 * before  # the target follows by Polyak averaging
    assert any(not th.equal(a, b) for a, b in zip(critic_before, model.critic.parameters()))
    assert model.pretrain(0)["steps"] == 0
    critic_now = [p.detach().clone() for p in model.critic.parameters()]
    only_actor = model.pretrain(20, batch_size=64, critic=False)
    assert only_actor["critic_loss"] is None and only_actor["bc_loss"] > 0
    assert all(th.equal(a, b) for a, b in zip(critic_now, model.critic.parameters()))
    opt = model.actor.optimizer
    lr, step, rates = opt.param_groups[0]["lr"], opt.step, []

    def recording_step(*args, **kwargs):
        rates.append(opt.param_groups[0]["lr"])
        return step(*args, **kwargs)

    opt.step = recording_step
    decayed = model.pretrain(20, batch_size=64, lr_decay=True)
    assert np.isfinite(decayed["bc_loss"])
    np.testing.assert_allclose(rates, lr * (1.0 - np.arange(20) / 20))  # linear, to 1/20
    assert opt.param_groups[0]["lr"] == lr  # restored after the decay
    with pytest.raises(InputError, match="pretrain_steps"):
        model.pretrain(-1)
    with pytest.raises(InputError, match="attach_demonstrations"):
        _model().pretrain(1)


def test_a_pretrained_run_pretrains_once_and_keeps_it_across_a_resume(tmp_path):
    from neurocoach.experiments.seed002.runs import RESULT_FILE, RunSpec
    from neurocoach.experiments.seed002.train import train_run

    settings = dict(cfg.algorithm_settings("ddpg_her_demo", "small"), net_arch=[16, 16],
                    demo_episodes=2, demo_relabel=False, pretrain_steps=30)
    kwargs = dict(algo_class="DemoDDPG", her=True, settings=settings, total_timesteps=400,
                  rng_seed=0, eval_freq=200, n_eval_episodes=1, n_final_episodes=1,
                  checkpoint_freq=200)
    spec = RunSpec("ddpg_her_demo", 2, "default:0.1", 0)
    first = train_run(spec, tmp_path / "run", **kwargs)
    assert first["pretrain"]["steps"] == 30 and first["evals"][0]["timesteps"] == 0
    (tmp_path / "run" / RESULT_FILE).unlink()
    again = train_run(spec, tmp_path / "run", **kwargs)
    assert again["resumed_from"] is not None
    assert again["pretrain"] == first["pretrain"]  # loaded from the checkpoint, not rerun
    # the normaliser keeps Baselines' std floor (norm_eps 0.01) across the checkpoint
    vn = VecNormalize.load(str(tmp_path / "run" / "checkpoint" / "vecnormalize.pkl"),
                           make_vec_env(2, "default:0.1", 2, seed=0))
    assert vn.epsilon == pytest.approx(0.01 ** 2)


def test_bc_learns_the_reach_from_demonstrations_alone_without_an_env_step(tmp_path):
    from neurocoach.experiments.seed002.runs import RunSpec
    from neurocoach.experiments.seed002.train import train_run

    def bc_run(pretrain_steps):
        settings = dict(cfg.algorithm_settings("bc", "small"), net_arch=[64, 64],
                        demo_episodes=10, pretrain_steps=pretrain_steps)
        return train_run(RunSpec("bc", 1, "default:0.1", 0), tmp_path / str(pretrain_steps),
                         algo_class="BC", her=False, settings=settings, total_timesteps=2000,
                         rng_seed=0, eval_freq=500, n_eval_episodes=5, n_final_episodes=20,
                         checkpoint_freq=1000)

    cloned, untrained = bc_run(1500), bc_run(0)
    assert cloned["timesteps"] == 0 and cloned["train_episodes"] == []
    assert [e["timesteps"] for e in cloned["evals"]] == [0]
    assert cloned["pretrain"]["steps"] == 1500 and untrained["pretrain"] is None
    assert cloned["pretrain"]["critic_loss"] is None  # BC never trains its critic
    assert cloned["demonstrations"]["episodes"] == 10
    # measured over the 20 final episodes: success 0.85 and return -23 cloned, 0.55 and
    # -103 untrained (the oracle reaches 1.00, a random policy 0.12)
    assert cloned["final_test_success"] >= 0.7
    assert cloned["final_test_return"] > untrained["final_test_return"] + 40
