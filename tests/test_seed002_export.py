"""A trained policy shared without pickle: exported to .npz, rebuilt, the same actions."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from neurocoach._validate import InputError  # noqa: E402
from neurocoach.experiments.seed002 import config as cfg  # noqa: E402
from neurocoach.experiments.seed002 import models  # noqa: E402
from neurocoach.experiments.seed002.export import export_policy, load_exported_policy  # noqa: E402
from neurocoach.experiments.seed002.runs import RunSpec  # noqa: E402
from neurocoach.experiments.seed002.train import train_run  # noqa: E402
from neurocoach.world.precision_ball.env import PrecisionBallEnv  # noqa: E402


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    spec = RunSpec("ddpg_her", 1, "default:0.1", 0)
    settings = dict(cfg.algorithm_settings("ddpg_her", "small"), net_arch=[16, 16])
    run_dir = tmp_path_factory.mktemp("study") / spec.run_id
    train_run(spec, run_dir, algo_class="BaselinesDDPG", her=True, settings=settings,
              rng_seed=0, total_timesteps=240, eval_freq=240, n_eval_episodes=1,
              n_final_episodes=1, checkpoint_freq=240)
    return run_dir, settings


def test_the_exported_policy_acts_as_the_trained_model(trained_run, tmp_path):
    run_dir, settings = trained_run
    path = export_policy(run_dir, tmp_path / "policy")
    assert path.suffix == ".npz"
    with np.load(path, allow_pickle=False) as data:  # arrays only: no object entries
        assert all(data[k].dtype != object for k in data.files)
        config = json.loads(str(data["config"]))
    assert config["algo_class"] == "BaselinesDDPG" and config["run_id"] == run_dir.name
    exported = load_exported_policy(path)
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    ckpt = run_dir / "checkpoint"
    kwargs = cfg.env_kwargs(1, "default:0.1", settings)
    venv = DummyVecEnv([lambda: PrecisionBallEnv(**kwargs)])
    vn = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), venv) \
        if (ckpt / "vecnormalize.pkl").exists() else None
    model = models.load_model("BaselinesDDPG", ckpt / "model.zip", vn or venv)
    env = PrecisionBallEnv(**kwargs)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        ours, _ = exported.predict(obs)
        theirs, _ = model.predict(vn.normalize_obs(obs) if vn else obs, deterministic=True)
        np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-7)
    with pytest.raises(InputError, match="never overwritten"):
        export_policy(run_dir, path)


def test_a_file_that_is_not_an_export_is_refused(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, config=np.array(json.dumps({"format": "other"})))
    with pytest.raises(InputError, match="not an exported policy"):
        load_exported_policy(bad)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, config=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InputError, match="not an exported policy"):
        load_exported_policy(pickled)


def test_the_cli_exports_a_run(trained_run, tmp_path):
    from typer.testing import CliRunner

    from neurocoach.cli.experiment import experiment_app

    run_dir, _ = trained_run
    out = tmp_path / "shared.npz"
    res = CliRunner().invoke(experiment_app, ["export-policy", str(run_dir), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert load_exported_policy(out).config["run_id"] == run_dir.name
