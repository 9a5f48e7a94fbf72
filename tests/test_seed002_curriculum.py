"""Issue 23's third ablation: a curriculum from stage 2 to stage 3, the jack's spawn region
widened over training (PrecisionBallEnv.jack_spread, seed002.curriculum)."""

from __future__ import annotations

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.experiments.seed002 import config as cfg
from neurocoach.experiments.seed002.curriculum import jack_spread_at
from neurocoach.world.precision_ball.env import PrecisionBallEnv
from neurocoach.world.precision_ball.scene import COURT_SPAWN, JACK_SPAWN_STAGE2, REACH
from progress_helpers import Killed, kill_after


def _jacks(env, seeds) -> np.ndarray:
    return np.array([env.reset(seed=s)[0]["desired_goal"][:2] for s in seeds])


def test_the_region_moves_from_one_rectangle_to_the_other():
    assert JACK_SPAWN_STAGE2.toward(COURT_SPAWN, 0.0) == JACK_SPAWN_STAGE2
    assert JACK_SPAWN_STAGE2.toward(COURT_SPAWN, 1.0) == COURT_SPAWN  # exactly
    half = JACK_SPAWN_STAGE2.toward(COURT_SPAWN, 0.5)
    for got, a, b in ((half.x, REACH.x, COURT_SPAWN.x), (half.y, REACH.y, COURT_SPAWN.y)):
        np.testing.assert_allclose(got, (np.add(a, b)) / 2, rtol=0, atol=1e-15)


def test_a_spread_of_0_is_stage_2_s_jack_and_1_is_v0_s():
    seeds = range(30)
    stage2 = _jacks(PrecisionBallEnv(stage=2), seeds)
    np.testing.assert_array_equal(_jacks(PrecisionBallEnv(stage=3, jack_spread=0.0), seeds),
                                  stage2)
    v0 = _jacks(PrecisionBallEnv(stage=3), seeds)
    np.testing.assert_array_equal(_jacks(PrecisionBallEnv(stage=3, jack_spread=1.0), seeds), v0)
    # v0's episode at seed 3, as the code before the curriculum drew it (558e674)
    np.testing.assert_allclose(v0[3], [1.640757248467, 0.807697645245], atol=1e-9)
    assert REACH.contains(stage2).all() and not REACH.contains(v0).all()


def test_a_spread_between_keeps_the_jack_in_its_rectangle_and_changes_between_episodes():
    env = PrecisionBallEnv(stage=3, jack_spread=0.0)
    env.set_jack_spread(0.5)
    half = JACK_SPAWN_STAGE2.toward(COURT_SPAWN, 0.5)
    jacks = _jacks(env, range(60))
    assert half.contains(jacks).all() and not REACH.contains(jacks).all()
    assert env.init_kwargs["jack_spread"] == 0.5
    with pytest.raises(InputError, match="jack_spread"):
        env.set_jack_spread(1.2)
    with pytest.raises(InputError, match="stage 3"):
        PrecisionBallEnv(stage=2, jack_spread=0.5)


def test_the_schedule_holds_widens_and_holds():
    widen = (0.2, 0.8)
    got = [jack_spread_at(t, 1000, widen) for t in (0, 200, 350, 500, 800, 1000)]
    np.testing.assert_allclose(got, [0.0, 0.0, 0.25, 0.5, 1.0, 1.0])


@pytest.mark.filterwarnings("ignore:The last trajectory in the replay buffer")  # resume
def test_a_curriculum_run_widens_from_stage_2_to_v0_resumes_on_schedule_and_tests_on_v0(
        tmp_path, monkeypatch):
    from neurocoach.experiments.seed002 import agents, train
    from neurocoach.experiments.seed002.study import RunSpec

    settings = cfg.algorithm_settings("ddpg_her_curriculum", "small")
    base = cfg.algorithm_settings("ddpg_her", "small")
    extra = {"train_jack_spread", "jack_spread_widen"}
    assert {k: v for k, v in settings.items() if k not in extra} == base
    assert settings["train_jack_spread"] == 0.0
    spreads, tested, built = [], [], []
    real_set, real_env, real_vec = (PrecisionBallEnv.set_jack_spread, train.PrecisionBallEnv,
                                    agents.make_vec_env)

    def set_spread(self, value):
        spreads.append((self, float(value)))
        real_set(self, value)

    def env(**kwargs):
        made = real_env(**kwargs)
        tested.append(made)
        return made

    def vec(*args, env_options=None, **kwargs):
        built.append(env_options["jack_spread"])
        return real_vec(*args, env_options=env_options, **kwargs)

    monkeypatch.setattr(PrecisionBallEnv, "set_jack_spread", set_spread)
    monkeypatch.setattr(train, "PrecisionBallEnv", env)
    monkeypatch.setattr(agents, "make_vec_env", vec)

    spec = RunSpec("ddpg_her_curriculum", 3, "default:0.1", 0)
    n_envs = int(settings["n_envs"])
    kwargs = dict(algo_class="BaselinesDDPG", her=True, total_timesteps=480, rng_seed=0,
                  settings=dict(settings, net_arch=[16, 16], jack_spread_widen=(0.0, 0.5)),
                  eval_freq=480, n_eval_episodes=1, n_final_episodes=1, checkpoint_freq=160)

    def training_values() -> list[float]:
        """The spreads set on the training envs, once per change (each reaches all)."""
        mine = [v for e, v in spreads if all(e is not t for t in tested)]
        assert mine[:n_envs] == [mine[0]] * n_envs  # as each env was built
        changes = mine[n_envs:]
        assert changes == [v for v in changes[::n_envs] for _ in range(n_envs)]
        spreads.clear()
        return [mine[0], *changes[::n_envs]]

    with pytest.raises(Killed):
        train.train_run(spec, tmp_path / spec.run_id, advance=kill_after(170), **kwargs)
    # built on stage 2's jacks; a rollout of 80 steps per env starts every 160 steps
    np.testing.assert_allclose(training_values(), [0.0, 0.0, 2 / 3])
    result = train.train_run(spec, tmp_path / spec.run_id, **kwargs)
    assert result["resumed_from"] == 160
    np.testing.assert_allclose(built, [0.0, 2 / 3])  # the resume builds on schedule
    np.testing.assert_allclose(training_values(), [2 / 3, 2 / 3, 1.0])  # at 160, 320
    assert {e.jack_spread for e in tested} == {1.0}  # evaluation and final episodes: v0
    with pytest.raises(InputError, match=r"ddpg_her_curriculum runs at stages \[3\] only"):
        from neurocoach.experiments.seed002.study import Seed002Config
        Seed002Config(algorithms=("ddpg_her_curriculum",), stages=(2, 3))
