"""DDPG+HER with the physics oracle's demonstrations (Nair et al. 2018)."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
import torch as th  # noqa: E402
from stable_baselines3.common.logger import Logger  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

from neurocoach._validate import InputError  # noqa: E402
from neurocoach.experiments import seed002_config as cfg  # noqa: E402
from neurocoach.experiments.seed002_agents import build_model, load_model, make_vec_env  # noqa: E402
from neurocoach.experiments.seed002_demos import DemoDDPG, attach_demonstrations  # noqa: E402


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
    from neurocoach.experiments.seed002_train import RESULT_FILE, RunSpec, train_run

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
