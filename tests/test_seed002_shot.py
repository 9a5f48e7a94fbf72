"""The shot agent: learnt aim and size, the oracle's stroke from the observation."""

import json

import numpy as np
import pytest

pytest.importorskip("sklearn")

from neurocoach._validate import InputError  # noqa: E402
from neurocoach.experiments.seed002.demos import play_demonstrations  # noqa: E402
from neurocoach.experiments.seed002.runs import RunSpec, evaluate_success  # noqa: E402
from neurocoach.experiments.seed002.shot import (  # noqa: E402
    FEATURE_NAMES,
    ShotPolicy,
    feature_names,
    fit_from_demonstrations,
    shot_features,
)
from neurocoach.world.precision_ball.env import PrecisionBallEnv  # noqa: E402
from neurocoach.world.precision_ball.oracle import PhysicsOracle, textbook_size  # noqa: E402

KW = {"stage": 3, "ball": "default", "friction": 0.1}


def _start(env, seed, **options):
    obs, _ = env.reset(seed=seed, options=options or None)
    return obs


def test_features_are_the_line_to_the_jack_and_the_blue_ball_on_it():
    obs = np.zeros(39)
    obs[9:12] = [1.0, 0.75, 0.455]  # red
    obs[15:18] = [1.3, 0.80, 0.455]  # the observed blue ball
    f = dict(zip(FEATURE_NAMES, shot_features(obs, [1.6, 0.75, 0.455])[0]))
    expected = {"jack_distance_m": 0.6, "line_x": 1.0, "line_y": 0.0, "red_x_m": 1.0,
                "red_y_m": 0.75, "blue_along_m": 0.3, "blue_across_m": 0.05,
                "blue_along_fraction": 0.5, "blue_off_line_m": 0.05, "blue_seen": 1.0}
    for k, v in expected.items():
        assert f[k] == pytest.approx(v, abs=1e-12), k
    obs[15:18] = 0.0  # no blue ball on the court: its slots are zeros
    f = dict(zip(FEATURE_NAMES, shot_features(obs, [1.6, 0.75, 0.455])[0]))
    assert f["blue_seen"] == 0.0 and f["blue_along_m"] == 0.0 and f["blue_across_m"] == 0.0


def test_with_every_opponent_seen_the_ball_in_the_way_comes_first():
    obs = np.zeros(39)
    obs[9:12] = [1.0, 0.75, 0.455]  # red; the jack at (1.6, 0.75)
    obs[15:18] = [1.55, 0.95, 0.455]  # the observed blue: nearer the jack, off the line
    opponents = np.array([1.55, 0.95, 0.455, 1.3, 0.77, 0.455])  # the second is in the way
    f = dict(zip(feature_names(2), shot_features(obs, [1.6, 0.75, 0.455], opponents)[0]))
    assert len(f) == 15
    assert (f["opp0_along_m"], f["opp0_across_m"]) == pytest.approx((0.3, 0.02))
    assert (f["opp1_along_m"], f["opp1_across_m"]) == pytest.approx((0.55, 0.2))
    # a ball off the court (zeros) goes last, unseen
    f = dict(zip(feature_names(2), shot_features(obs, [1.6, 0.75, 0.455],
                                                 [0, 0, 0, 1.3, 0.77, 0.455])[0]))
    assert f["opp0_seen"] == 1.0 and f["opp1_seen"] == 0.0 and f["opp1_along_m"] == 0.0
    # the observed blue ball alone gives the seed observation's columns
    np.testing.assert_array_equal(shot_features(obs, [1.6, 0.75, 0.455], obs[15:18]),
                                  shot_features(obs, [1.6, 0.75, 0.455]))
    with pytest.raises(InputError, match=r"opponents must be \(n, 3 k\)"):
        shot_features(obs, [1.6, 0.75, 0.455], np.zeros(4))


def test_seeing_every_opponent_it_learns_from_and_plays_with_the_opponents_key():
    plain = play_demonstrations(3, "default:0.1", 3, seed=4)
    episodes = play_demonstrations(3, "default:0.1", 3, seed=4,
                                   env_options={"observe_opponents": True})
    for a, b in zip(plain, episodes):  # the same episodes, one key more
        assert a["shot"] == b["shot"]
        np.testing.assert_array_equal(a["actions"], b["actions"])
        assert b["obs"]["opponents"].shape == (len(b["actions"]), 6)
    kw = dict(KW, observe_opponents=True)
    policy = ShotPolicy(kw, n_estimators=5)
    with pytest.raises(InputError, match="demonstrations carry no 'opponents'"):
        fit_from_demonstrations(policy, plain)
    fit_from_demonstrations(policy, episodes)
    env = PrecisionBallEnv(**kw)
    seeds = [int(s) for s in np.random.SeedSequence(4).generate_state(3)]
    wins, _ = evaluate_success(policy, None, env, [s for s, e in zip(seeds, episodes)
                                                   if e["success"]])
    assert wins and all(wins)
    obs = _start(PrecisionBallEnv(**KW), seeds[0])
    with pytest.raises(InputError, match="the observation has no 'opponents'"):
        policy.predict(obs)


def test_the_size_margin_is_added_to_every_predicted_size():
    env = PrecisionBallEnv(**KW)
    data = _textbook_shots(env, range(6))
    plain = ShotPolicy(KW, n_estimators=5).fit(*data)
    harder = ShotPolicy(KW, n_estimators=5, size_margin=0.05).fit(*data)
    a, b = plain.shot(*data[:2]), harder.shot(*data[:2])
    np.testing.assert_array_equal(a[:, 0], b[:, 0])
    np.testing.assert_allclose(b[:, 1], np.minimum(a[:, 1] + 0.05, 1.0), atol=1e-12)
    with pytest.raises(InputError, match=r"size_margin must lie in \[0, 0.2\]; got 0.3"):
        ShotPolicy(KW, size_margin=0.3)


def _textbook_shots(env, seeds):
    """First observations and textbook shots (no turn) of some starts."""
    obs, goals, shots = [], [], []
    r = float(env.sim.radii[env._active_red])
    for s in seeds:
        o = _start(env, s)
        obs.append(o["observation"])
        goals.append(o["desired_goal"])
        shots.append([0.0, textbook_size(o["observation"][9:12], o["desired_goal"], r,
                                         float(env.sim.radii[0]), 0.1, 0.04)])
    return np.array(obs), np.array(goals), np.array(shots)


def test_taught_the_textbook_shot_it_plays_the_oracles_textbook_stroke_from_its_observation():
    """The stroke built from the observation equals the oracle's from the simulator."""
    env, twin = PrecisionBallEnv(**KW), PrecisionBallEnv(**KW)
    policy = ShotPolicy(KW, n_estimators=5).fit(*_textbook_shots(env, range(5)))
    textbook = PhysicsOracle(twin, max_rollouts=0)
    for seed in (11, 12):
        obs = _start(env, seed)
        twin.reset(seed=seed)
        plan, state, first = textbook.plan(), None, True
        while True:
            ours, state = policy.predict(obs, state=state, episode_start=np.array([first]))
            first = False
            theirs = plan.action(twin)
            np.testing.assert_allclose(ours, theirs, atol=1e-6)
            obs, _, term, trunc, info = env.step(ours)
            _, _, term2, trunc2, info2 = twin.step(theirs)
            assert (term, trunc, info["is_success"]) == (term2, trunc2, info2["is_success"])
            if term or trunc:
                break


def test_it_recovers_the_demonstrated_shots_on_the_starts_it_learnt_from():
    env = PrecisionBallEnv(**KW)
    obs, goals, shots = _textbook_shots(env, range(20))
    rng = np.random.default_rng(0)
    shots = np.column_stack([rng.uniform(-0.3, 0.3, 20), rng.uniform(0.3, 1.0, 20)])
    policy = ShotPolicy(KW, n_estimators=10).fit(obs, goals, shots)
    np.testing.assert_allclose(policy.shot(obs, goals), shots, atol=1e-9)


def test_fitted_on_the_oracles_demonstrations_it_wins_where_the_oracle_won():
    episodes = play_demonstrations(3, "default:0.1", 3, seed=4)
    policy = ShotPolicy(KW, n_estimators=5)
    fit = fit_from_demonstrations(policy, episodes)
    won = [e for e in episodes if e["success"]]
    assert fit["fitted"] == len(won) >= 2
    assert fit["transitions"] == sum(len(e["actions"]) for e in episodes)
    env = PrecisionBallEnv(**KW)
    seeds = [int(s) for s in np.random.SeedSequence(4).generate_state(3)]
    wins, _ = evaluate_success(policy, None, env, [s for s, e in zip(seeds, episodes)
                                                   if e["success"]])
    assert all(wins)


def test_predict_keeps_a_plan_per_env_and_replans_at_an_episode_start():
    env = PrecisionBallEnv(**KW)
    policy = ShotPolicy(KW, n_estimators=5).fit(*_textbook_shots(env, range(5)))
    a = _start(env, 1)
    b = _start(env, 2)
    batch = {k: np.stack([a[k], b[k]]) for k in ("observation", "desired_goal")}
    actions, state = policy.predict(batch)
    assert actions.shape == (2, 3) and actions.dtype == np.float32 and len(state) == 2
    alone, _ = policy.predict(b)
    np.testing.assert_array_equal(actions[1], alone)
    again, state2 = policy.predict(batch, state=state, episode_start=[False, True])
    assert state2[0] is state[0] and state2[1] is not state[1]
    with pytest.raises(InputError, match="state holds 2 plans for 1 observations"):
        policy.predict(a, state=state)


def test_save_and_load_keep_the_fitted_policy(tmp_path):
    env = PrecisionBallEnv(**KW)
    data = _textbook_shots(env, range(6))
    rng = np.random.default_rng(1)
    shots = np.column_stack([rng.uniform(-0.2, 0.2, 6), rng.uniform(0.3, 0.9, 6)])
    policy = ShotPolicy(KW, n_estimators=5).fit(data[0], data[1], shots)
    policy.save(tmp_path / "p.joblib")
    loaded = ShotPolicy.load(tmp_path / "p.joblib")
    np.testing.assert_array_equal(loaded.shot(*data[:2]), policy.shot(*data[:2]))
    import joblib

    joblib.dump({"not": "a policy"}, tmp_path / "x.joblib")
    with pytest.raises(InputError, match="not a ShotPolicy"):
        ShotPolicy.load(tmp_path / "x.joblib")


def test_bad_use_is_refused_clearly():
    with pytest.raises(InputError, match="needs stage 2 or 3; got stage 1"):
        ShotPolicy({"stage": 1})
    policy = ShotPolicy(KW)
    with pytest.raises(RuntimeError, match="fit must come before"):
        policy.shot(np.zeros(39), np.zeros(3))
    with pytest.raises(InputError, match=r"shots \(n, 2\)"):
        policy.fit(np.zeros((3, 39)), np.zeros((3, 3)), np.zeros((2, 2)))
    lost = [{"success": False, "shot": (0.0, 0.5), "actions": np.zeros((4, 3))}]
    with pytest.raises(InputError, match="none of the 1 demonstrations was won"):
        fit_from_demonstrations(policy, lost)


def test_a_shot_run_fits_without_an_environment_step_and_is_read_back_when_done(tmp_path):
    from neurocoach.experiments.seed002.train import train_run

    spec = RunSpec("shot", 3, "default:0.1", 0)
    kwargs = {"algo_class": "SHOT", "her": False,
              "settings": {"demo_episodes": 3, "n_estimators": 5, "min_samples_leaf": 1,
                           "n_envs": 2},
              "total_timesteps": 1000, "rng_seed": 0, "eval_freq": 500,
              "n_eval_episodes": 2, "n_final_episodes": 3, "checkpoint_freq": 500}
    result = train_run(spec, tmp_path / spec.run_id, **kwargs)
    assert result["timesteps"] == 0 and len(result["evals"]) == 1
    assert len(result["final_test_successes"]) == 3
    assert result["demonstrations"]["episodes"] == 3
    assert (tmp_path / spec.run_id / "checkpoint" / "model.joblib").exists()
    on_disk = json.loads((tmp_path / spec.run_id / "result.json").read_text())
    assert on_disk["final_test_success"] == result["final_test_success"]
    assert train_run(spec, tmp_path / spec.run_id, **kwargs) == on_disk
