"""Seed 002's study: settings, exploration, convergence, the command, resume and bad input."""

import json
import os
import re

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")
import typer  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from neurocoach._validate import InputError  # noqa: E402
from neurocoach.cli.seed002 import seed002  # noqa: E402
from neurocoach.experiments.seed002 import config as cfg  # noqa: E402
from neurocoach.experiments.seed002 import study as s2  # noqa: E402
from neurocoach.experiments.seed002.agents import (  # noqa: E402
    BaselinesDDPG,
    baselines_exploration,
    make_vec_env,
)
from neurocoach.experiments.seed002.config import parse_condition  # noqa: E402
from neurocoach.experiments.seed002.gif import write_gif  # noqa: E402
from neurocoach.experiments.seed002.models import build_model  # noqa: E402
from neurocoach.experiments.seed002.reported import SEED002_REPORTED  # noqa: E402
from neurocoach.experiments.seed002.runs import RunSpec  # noqa: E402
from neurocoach.experiments.seed002.train import train_run  # noqa: E402
from progress_helpers import Killed, kill_after  # noqa: E402

app = typer.Typer()
app.command()(seed002)
runner = CliRunner()

TINY = ["--steps", "200", "--algos", "ddpg_her", "--stages", "1", "--no-eeg", "--no-gif"]


# -- settings -----------------------------------------------------------------------------
def test_every_setting_says_where_it_came_from():
    for name, algo in cfg.ALGORITHMS.items():
        assert algo["settings"], name
        for key, (value, source) in algo["settings"].items():
            assert isinstance(source, str) and len(source) > 10, (name, key)
    for key, (value, source) in cfg.STUDY.items():
        assert len(source) > 10, key


def test_ddpg_settings_are_baselines_her_defaults():
    s = cfg.algorithm_settings("ddpg_her", "paper")
    assert (s["learning_rate"], s["batch_size"], s["buffer_size"]) == (1e-3, 256, 1_000_000)
    assert s["tau"] == pytest.approx(1 - 0.95) and s["net_arch"] == [256, 256, 256]
    assert (s["random_eps"], s["noise_eps"], s["action_l2"]) == (0.3, 0.2, 1.0)
    assert (s["n_sampled_goal"], s["replay_strategy"]) == (4, "future")
    assert s["gamma"] == pytest.approx(1 - 1 / 80)
    assert cfg.algorithm_settings("ddpg", "paper")["replay_strategy"] == "none"
    assert set(cfg.EEG_ALGORITHMS) == {"ppo", "ddpg"}


def test_small_size_changes_only_the_documented_settings():
    for name in cfg.ALGORITHMS:
        paper = cfg.algorithm_settings(name, "paper")
        small = cfg.algorithm_settings(name, "small")
        changed = {k for k in paper if paper[k] != small[k]}
        assert changed == set(cfg.SMALL_OVERRIDES.get(name, {})), name
    assert cfg.algorithm_settings("tqc_her", "paper")["net_arch"] == [512, 512, 512]


def test_reported_table_i_is_the_seeds():
    rows = {r["condition"]: r for r in SEED002_REPORTED["table_i"]}
    assert len(rows) == 8
    assert rows["boccia:0.4"]["test_success_max"] == pytest.approx(0.927)
    assert rows["boccia:0.4"]["test_success_mean"] == pytest.approx(0.757)
    assert rows["bocce:1.0"]["episodes_to_converge"] == 1580


# -- exploration --------------------------------------------------------------------------
def test_exploration_replaces_30_percent_of_actions_by_uniform_ones():
    rng = np.random.default_rng(0)
    n = 20_000
    a = np.full((n, 3), 0.5)
    out = baselines_exploration(a, rng, random_eps=0.3, noise_eps=0.0)
    replaced = np.any(out != 0.5, axis=1)
    sigma = np.sqrt(0.3 * 0.7 / n)
    assert abs(replaced.mean() - 0.3) < 4 * sigma
    u = out[replaced]
    assert abs(u.mean()) < 0.02 and abs(u.var() - 1 / 3) < 0.02  # U(-1, 1)
    assert np.all(np.abs(out) <= 1.0)


def test_exploration_noise_is_clipped_gaussian_of_the_given_std():
    rng = np.random.default_rng(1)
    out = baselines_exploration(np.zeros((20_000, 3)), rng, random_eps=0.0, noise_eps=0.2)
    assert abs(out.std() - 0.2) < 0.005 and abs(out.mean()) < 0.005
    edge = baselines_exploration(np.ones((5_000, 3)), rng, random_eps=0.0, noise_eps=0.2)
    assert edge.max() == 1.0 and abs(np.mean(edge == 1.0) - 0.5) < 0.03
    with pytest.raises(InputError, match="random_eps"):
        baselines_exploration(np.zeros((2, 3)), rng, random_eps=1.5, noise_eps=0.2)


def test_baselines_ddpg_explores_in_training_but_not_at_test():
    venv = make_vec_env(1, "default:0.1", 2, seed=0)
    settings = dict(cfg.algorithm_settings("ddpg_her", "paper"), net_arch=[16, 16],
                    learning_starts=0)
    model = build_model("BaselinesDDPG", settings, venv, seed=0, total_timesteps=1000, her=True)
    assert isinstance(model, BaselinesDDPG) and model.clip_return == pytest.approx(80.0)
    model._last_obs = venv.reset()
    model.num_timesteps = 10
    test_a, _ = model.predict(model._last_obs, deterministic=True)
    again, _ = model.predict(model._last_obs, deterministic=True)
    assert np.array_equal(test_a, again)
    explored = np.stack([model._sample_action(0, None, 2)[1] for _ in range(200)])
    assert np.std(explored - test_a[None]) > 0.1
    venv.close()


@pytest.mark.parametrize("target_update", ["cycle", "step"])
def test_the_targets_move_once_per_cycle_as_baselines_does(target_update):
    """Issue 23 item 1: Baselines HER moves the targets by polyak 0.95 once per cycle of 40
    updates; SB3 after each update. One cycle of ``train`` is counted, and its targets are
    checked against the formula: target' = 0.95 target + 0.05 live (after the cycle)."""
    import torch as th

    venv = make_vec_env(1, "default:0.1", 2, seed=0)
    settings = dict(cfg.algorithm_settings("ddpg_her", "paper"), net_arch=[16, 16],
                    target_update=target_update)
    model = build_model("BaselinesDDPG", settings, venv, seed=0, total_timesteps=1000, her=True)
    assert model.target_update == target_update
    model.learn(total_timesteps=160)  # the first cycle's rollout fills the buffer
    before = model.n_target_updates
    target0 = [p.detach().clone() for p in model.actor_target.parameters()]
    model.train(gradient_steps=40, batch_size=32)
    assert model.n_target_updates - before == (1 if target_update == "cycle" else 40)
    if target_update == "cycle":
        for old, live, new in zip(target0, model.actor.parameters(),
                                  model.actor_target.parameters()):
            assert th.allclose(new, 0.95 * old + 0.05 * live, atol=1e-6)
    venv.close()


def test_n_envs_scales_the_batch_as_the_seed_s_mpi_workers_and_seed_scale_is_its_budget():
    """Issue 23 item 2: 24 environments are the seed's 12 workers x 2 rollouts: 40 updates
    of 3,072 transitions a cycle; seed-scale is 80 epochs x 50 cycles of them."""
    her = cfg.algorithm_settings("ddpg_her", "paper", n_envs=24)
    assert (her["n_envs"], her["batch_size"], her["learning_starts"]) == (24, 3072, 1920)
    assert (her["train_freq"], her["gradient_steps"]) == (80, 40)  # a cycle: as Baselines
    assert her["buffer_size"] == 12 * 1_000_000  # a buffer per worker, as the seed's
    small_ppo = cfg.algorithm_settings("ppo", "small")
    assert cfg.algorithm_settings("ppo", "small", n_envs=small_ppo["n_envs"]) == small_ppo
    assert cfg.algorithm_settings("ddpg_her", "paper")["batch_size"] == 256  # 2 envs
    assert cfg.algorithm_settings("ppo", "paper", n_envs=24)["batch_size"] == 2048 * 24 // 32
    assert cfg.algorithm_settings("tqc_her", "paper", n_envs=8)["batch_size"] == \
        cfg.algorithm_settings("tqc_her", "paper")["batch_size"]  # not Baselines': n_envs only
    scale = s2.Seed002Config.preset("seed-scale")
    assert scale.total_timesteps == 80 * 50 * 24 * 80 and scale.n_envs == 24
    assert (scale.algorithms, scale.stages, scale.eeg, scale.subproc) == (("ddpg_her",), (3,),
                                                                         False, True)
    assert len(scale.table_conditions) == 8 and scale.n_seeds == 3
    with pytest.raises(InputError, match="n_envs"):
        s2.Seed002Config.preset("small", n_envs=0)
    # the cores an engine gives a run: one per subprocess environment, each algorithm's
    # own number where --n-envs is not given (paper: None; it once reached Ray as None)
    paper = s2.Seed002Config.preset("paper", algorithms=["ddpg_her"], stages=[3])
    assert paper.n_envs is None and paper.subproc
    assert s2.cpus_per_run(paper, s2.plan_runs(paper)) == 2
    mixed = s2.Seed002Config.preset("paper", algorithms=["sac_her", "ddpg_her"], stages=[3])
    assert s2.cpus_per_run(mixed, [RunSpec("sac_her", 3, "default:0.1", 0)]) == 1
    assert s2.cpus_per_run(mixed, s2.plan_runs(mixed)) == 2
    assert s2.cpus_per_run(scale, s2.plan_runs(scale)) == 24
    small = s2.Seed002Config.preset("small", algorithms=["ddpg_her"], stages=[3])
    assert s2.cpus_per_run(small, s2.plan_runs(small)) == 1  # environments in-process
    venv = make_vec_env(1, "default:0.1", 4, seed=0)
    settings = dict(cfg.algorithm_settings("ddpg_her", "paper", n_envs=4), net_arch=[16, 16])
    model = build_model("BaselinesDDPG", settings, venv, seed=0, total_timesteps=2000, her=True)
    assert (model.n_envs, model.batch_size, model.learning_starts) == (4, 512, 320)
    model.learn(total_timesteps=640)  # two cycles of 4 episodes: one trains (the first fills)
    assert model._n_updates == 40 and model.n_target_updates == 1
    venv.close()


def test_relabelled_rewards_keep_the_steps_penalties():
    """HER's virtual rewards come from compute_reward with the stored step info."""
    venv = make_vec_env(1, "default:0.1", 1, seed=0)
    settings = dict(cfg.algorithm_settings("ddpg_her", "paper"), net_arch=[16, 16])
    model = build_model("BaselinesDDPG", settings, venv, seed=0, total_timesteps=1000, her=True)
    buffer = model.replay_buffer
    obs = venv.reset()
    for t in range(5):
        action = np.zeros((1, 3), dtype=np.float32)
        next_obs, reward, done, infos = venv.step(action)
        infos = [dict(infos[0], penalty=-50.0)]  # as if every step touched the ball again
        buffer.add(obs, next_obs, action, reward - 50.0, np.array([t == 4]), infos)
        obs = next_obs
    batch = buffer.sample(200)
    rewards = batch.rewards.numpy().ravel()
    # real and relabelled samples alike: 0 or -1 for the goal, plus the -50
    assert np.all(np.isin(rewards, [-50.0, -51.0])), np.unique(rewards)
    assert np.any(rewards == -50.0)  # some relabelled goals were met
    venv.close()


def test_eeg_rewards_with_her_are_refused():
    venv = make_vec_env(1, "default:0.1", 1, seed=0)
    with pytest.raises(InputError, match="hindsight"):
        build_model("BaselinesDDPG", cfg.algorithm_settings("ddpg_her", "small"), venv, 0,
                    1000, her=True, eeg=True)
    venv.close()


# -- convergence --------------------------------------------------------------------------
def test_convergence_of_a_step_curve_is_where_the_average_settles():
    curve = [0.0] * 10 + [0.9] * 10
    c = s2.convergence(curve, window=5, tolerance=0.05)
    assert c["index"] == 14  # the first 5-wide window of 0.9s
    assert c["final_level"] == pytest.approx(0.9)
    assert c["max_after"] == pytest.approx(0.9) and c["mean_after"] == pytest.approx(0.9)


def test_convergence_of_a_flat_curve_is_at_once_and_late_swings_delay_it():
    assert s2.convergence([0.4] * 8)["index"] == 0
    swing = [0.8] * 10 + [0.2] + [0.8] * 6
    c = s2.convergence(swing, window=3, tolerance=0.05)
    assert c["index"] == 13 and c["max_after"] == 0.8
    with pytest.raises(InputError):
        s2.convergence([])


def test_the_max_after_convergence_is_never_below_the_final_test():
    """Issue 25 item 6: the table printed a max (10-episode evaluations) under the mean."""
    spec = {"algo": "tqc_her", "stage": 3, "condition": "bocce:0.4", "eeg_model": None,
            "eeg_accuracy": None, "seed_index": 0}
    evals = [{"test_success": v, "episodes": 10 * i, "timesteps": 500 * i}
             for i, v in enumerate([0.0, 0.3, 0.4, 0.4, 0.4])]
    result = {"spec": spec, "evals": evals, "final_test_success": 0.7,
              "final_test_successes": [1.0] * 7 + [0.0] * 3, "run_id": "r0",
              "timesteps": 2000, "train_episodes": [0] * 40, "wall_s": 1.0}
    (row,) = s2.summarize([result])
    assert row["test_success_mean"] == pytest.approx(0.7)
    assert row["test_success_max"] == pytest.approx(0.7)
    assert row["test_success_max"] >= row["test_success_mean"]
    assert row["test_success_mean_after_convergence"] == pytest.approx(0.4)


# -- the plan -----------------------------------------------------------------------------
def test_small_plan_has_stages_table_and_eeg_runs_without_her():
    config = s2.Seed002Config.preset("small")
    specs = s2.plan_runs(config)
    ids = [s.run_id for s in specs]
    assert len(ids) == len(set(ids))
    assert {s.stage for s in specs} == {1, 3}
    table = [s for s in specs if s.condition in ("boccia:0.4", "bocce:0.4")]
    assert {(s.algo, s.stage) for s in table} == {("ddpg_her", 3)}
    eeg = [s for s in specs if s.eeg_model is not None]
    assert {(s.eeg_model, s.eeg_accuracy) for s in eeg} == {
        ("raw", 1.0), ("raw", 0.8), ("surrogate", 0.8), ("raw", 0.6), ("surrogate", 0.6)}
    assert all(s.algo in cfg.EEG_ALGORITHMS for s in eeg)


def test_named_conditions_cross_with_algorithms_and_stages():
    config = s2.Seed002Config.preset("paper", algorithms=["ddpg_her", "tqc_her"], stages=[3],
                                     conditions=["bocce:0.1"])
    specs = s2.plan_runs(config)
    assert sorted(s.run_id for s in specs) == sorted(
        f"{a}-s3-bocce_0.1-seed{k}" for a in ("ddpg_her", "tqc_her") for k in range(3))


def test_paired_oracle_pools_the_rows_own_episodes_and_leaves_unplayed_rows_none():
    def row(condition, seed_indexes, mean):
        return {"stage": 3, "condition": condition, "test_success_mean": mean,
                "per_seed": [{"seed_index": k} for k in seed_indexes]}

    finals = [{"stage": 3, "condition": "default:0.1", "seed_index": 0,
               "successes": [True, True, False, True], "oracle_success": 0.75},
              {"stage": 3, "condition": "default:0.1", "seed_index": 1,
               "successes": [True, False], "oracle_success": 0.5},
              {"stage": 3, "condition": "bocce:0.4", "seed_index": 0,
               "successes": [False, False], "oracle_success": 0.0}]
    both, half, none_won = row("default:0.1", [0, 1], 0.5), row("default:0.1", [0, 2], 0.5), \
        row("bocce:0.4", [0], 0.0)
    s2.add_paired_oracle([both, half, none_won], finals)
    assert both["oracle_success_same_episodes"] == pytest.approx(4 / 6)  # pooled, not 0.625
    assert both["fraction_of_oracle"] == pytest.approx(0.5 / (4 / 6))
    assert [p["oracle_success_same_episodes"] for p in both["per_seed"]] == [0.75, 0.5]
    assert half["oracle_success_same_episodes"] is None and half["fraction_of_oracle"] is None
    assert half["per_seed"][0]["oracle_success_same_episodes"] == 0.75
    assert none_won["oracle_success_same_episodes"] == 0.0
    assert none_won["fraction_of_oracle"] is None


def test_parse_condition_refuses_bad_balls_and_frictions():
    assert parse_condition("bocce:0.4") == ("bocce", 0.4)
    for bad, match in [("marble:0.1", "ball"), ("bocce:0", r"\(0, 2\]"),
                       ("bocce:2.5", r"\(0, 2\]"), ("bocce", "ball:friction"),
                       ("bocce:x", "number")]:
        with pytest.raises(InputError, match=match):
            parse_condition(bad)


# -- the command --------------------------------------------------------------------------
@pytest.mark.parametrize("args, match", [
    (["--size", "huge"], "--size"),
    (["--algos", "ddpg,foo"], "--algos"),
    (["--stages", "4"], "--stages"),
    (["--conditions", "bocce:3"], r"\(0, 2\]"),
    (["--conditions", "marble:0.4"], "ball"),
    (["--seed", "-1"], "--seed"),
    (["--steps", "10"], "--steps"),
    (["--algos", ","], "--algos"),
    (["--eeg-accuracies", "1.0,0.4"], "--eeg-accuracies"),
    (["--eeg-accuracies", "x"], "--eeg-accuracies"),
    (["--algos", "shot", "--stages", "1,3"], r"--algos shot runs at stages \[2, 3\] only"),
])
def test_bad_input_is_one_input_error_and_creates_nothing(tmp_path, args, match):
    out = tmp_path / "out"
    result = runner.invoke(app, args + ["--out", str(out)])
    assert isinstance(result.exception, InputError)
    assert re.search(match, str(result.exception))
    assert not out.exists()


def test_out_that_holds_files_is_refused_and_out_with_resume_too(tmp_path):
    (tmp_path / "x").write_text("keep")
    result = runner.invoke(app, TINY + ["--out", str(tmp_path)])
    assert isinstance(result.exception, InputError) and "--resume" in str(result.exception)
    assert (tmp_path / "x").read_text() == "keep"
    result = runner.invoke(app, ["--out", str(tmp_path / "a"), "--resume", str(tmp_path)])
    assert isinstance(result.exception, InputError)


def test_command_writes_seed002_json_and_resume_skips_finished_runs(tmp_path):
    out = tmp_path / "study"
    result = runner.invoke(app, TINY + ["--seed", "3", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "Anchors" in result.output and "max/mean" in result.output
    assert max(map(len, result.output.splitlines())) <= 80  # issue 25 item 4
    data = json.loads((out / "seed002.json").read_text())
    assert data["rng_seed"] == 3 and data["size"] == "small"
    assert {"results", "anchors", "config", "versions", "seed_reported", "eeg"} <= set(data)
    assert data["versions"]["stable-baselines3"] != "not installed"
    (row,) = data["results"]
    assert (row["algorithm"], row["stage"], row["condition"]) == ("ddpg_her", 1, "default:0.1")
    for key in ("test_success_mean", "test_success_max", "test_success_mean_after_convergence"):
        assert 0.0 <= row[key] <= 1.0
    assert row["seeds"] == 1 and row["timesteps"] >= 200 and row["final_test_episodes"] == 10
    assert row["episodes_to_converge"] >= 0
    (anchor,) = data["anchors"]
    assert anchor["stage"] == 1 and 0.0 <= anchor["random_success"] <= 1.0
    assert anchor["textbook_success"] == anchor["oracle_success"]  # stage 1: one reach
    # the oracle on the row's own final episodes: a paired ratio
    (final,) = data["oracle_final_episodes"]
    run_result = json.loads((out / "runs" / row["per_seed"][0]["run_id"] / "result.json")
                            .read_text())
    assert final["final_base"] == run_result["seeds"]["final_base"]
    # issue 23 item 1: each run records the code it was trained with, each row its runs'
    from neurocoach import __version__

    (code,) = run_result["code"]  # one start, no resume
    assert code["neurocoach"] == __version__
    assert row["code_versions"] == s2._code_labels(run_result["code"])
    assert s2._code_labels(None) == ["not recorded"]
    assert final["n_episodes"] == 10
    assert row["oracle_success_same_episodes"] == final["oracle_success"] == 1.0  # a reach
    assert row["fraction_of_oracle"] == row["test_success_mean"]
    assert "of oracle: test success over the physics oracle's replayed" in " ".join(
        result.output.split())
    assert data["seed_reported"]["best"]["test_success_max"] == 0.927
    assert "seed_reported" not in json.dumps(data["results"])
    assert (out / "table1.csv").exists() and (out / "fig5_test_success.png").exists()
    # a GIF of the trained policy through rgb_array rendering (MuJoCo EGL, subprocess)
    gif = write_gif(out, [run_result], frames=4, size=48)
    if gif["path"] is None:  # no EGL here: the reason is reported, not hidden
        assert gif["reason"]
    else:
        from PIL import Image

        with Image.open(out / gif["path"]) as im:
            assert im.size == (48, 48) and im.n_frames >= 2
    # complete: resuming is refused
    again = runner.invoke(app, ["--resume", str(out)])
    assert isinstance(again.exception, InputError) and "complete" in str(again.exception)
    # interrupted after the run's last checkpoint: the study resumes and skips finished runs
    run_dir = out / "runs" / row["per_seed"][0]["run_id"]
    (out / "seed002.json").unlink()
    stamp = os.stat(run_dir / "result.json").st_mtime_ns
    again = runner.invoke(app, ["--resume", str(out)])
    assert again.exit_code == 0, again.output
    assert os.stat(run_dir / "result.json").st_mtime_ns == stamp  # skipped, not retrained
    assert json.loads((out / "seed002.json").read_text())["results"][0]["test_success_mean"] \
        == row["test_success_mean"]


class _Asked(Exception):
    """Raised by :class:`_AskingEngine` once it has been asked for cores."""


class _AskingEngine:
    """An engine outside this process that records the cores it is asked for per job."""

    in_process, name = False, "asking"

    def __init__(self):
        self.asked = []

    def imap(self, function, jobs, *, num_cpus=1):
        self.asked.append(num_cpus)
        raise _Asked


def test_a_paper_study_asks_an_engine_for_its_runs_subprocess_cores(tmp_path):
    from neurocoach.store.run_dir import new_run_dir

    engine = _AskingEngine()
    config = s2.Seed002Config.preset("paper", algorithms=["ddpg_her"], stages=[3],
                                     conditions=["default:0.1"], eeg=False, gif=False)
    with pytest.raises(_Asked):  # before this was fixed, a TypeError: None CPUs
        s2.run(new_run_dir(tmp_path / "study", s2.KIND, resumable=True), config, 0,
               engine=engine)
    assert engine.asked == [2]


def test_first_seed_trains_a_later_seed_as_a_longer_study_does(tmp_path):
    # seeds 1 and 2 on a second machine: seed 1 alone is seed 1 of a two-seed study
    both, later = tmp_path / "both", tmp_path / "later"
    for out, extra in ((both, ["--n-seeds", "2"]), (later, ["--first-seed", "1"])):
        result = runner.invoke(app, TINY + ["--seed", "3", *extra, "--out", str(out)])
        assert result.exit_code == 0, result.output
    run_id = "ddpg_her-s1-default_0.1-seed1"
    assert sorted(p.name for p in (later / "runs").iterdir()) == [run_id]

    def read(path):
        data = json.loads(path.read_text())
        return {k: v for k, v in data.items() if k not in ("wall_s", "code")}

    assert read(later / "runs" / run_id / "result.json") == \
        read(both / "runs" / run_id / "result.json")
    (row,) = json.loads((later / "seed002.json").read_text())["results"]
    assert [r["seed_index"] for r in row["per_seed"]] == [1] and row["seeds"] == 1
    assert json.loads((later / "seed002_plan.json").read_text())["config"]["first_seed"] == 1
    bad = runner.invoke(app, TINY + ["--first-seed", "-1", "--out", str(tmp_path / "bad")])
    assert isinstance(bad.exception, InputError) and "--first-seed" in str(bad.exception)
    assert not (tmp_path / "bad").exists()


def test_a_run_killed_after_a_checkpoint_resumes_from_it(tmp_path):
    spec = RunSpec("ddpg", 1, "default:0.1", 0)
    settings = dict(cfg.algorithm_settings("ddpg", "small"), net_arch=[16, 16])
    kwargs = dict(algo_class="BaselinesDDPG", her=False, settings=settings, rng_seed=0,
                  total_timesteps=480, eval_freq=160, n_eval_episodes=1, n_final_episodes=2,
                  checkpoint_freq=160)

    with pytest.raises(Killed):
        train_run(spec, tmp_path / spec.run_id, advance=kill_after(330), **kwargs)
    assert not (tmp_path / spec.run_id / "result.json").exists()
    state = json.loads((tmp_path / spec.run_id / "checkpoint" / "state.json").read_text())
    assert state["timesteps"] == 320
    result = train_run(spec, tmp_path / spec.run_id, **kwargs)
    assert result["resumed_from"] == 320 and result["timesteps"] == 480
    assert result["wall_s"] > state["wall_s"] > 0  # time before the kill is counted
    assert [e["timesteps"] for e in result["evals"]] == [0, 160, 320, 480]
    again = train_run(spec, tmp_path / spec.run_id, **kwargs)  # finished: read, not rerun
    assert again == result


def test_ppo_on_a_perfect_decoder_s_raw_reward_trains_as_on_the_env_s_reward(tmp_path):
    """Issue 25 item 6: PPO got 0.00 on the EEG reward at accuracy 1.0 and 0.40 on the
    env's. The rewards are the same; the runs were seeded by their ids, so the EEG run
    was another seed. Now both draw the same streams and train alike."""
    settings = dict(cfg.algorithm_settings("ppo", "small"), net_arch={"pi": [16], "vf": [16]},
                    n_steps=64,
                    batch_size=32)
    kwargs = dict(algo_class="PPO", her=False, settings=settings, rng_seed=0,
                  total_timesteps=256, eval_freq=128, n_eval_episodes=1, n_final_episodes=2,
                  checkpoint_freq=10_000, subproc=False)
    plain = RunSpec("ppo", 1, "default:0.1", 0)
    eeg = RunSpec("ppo", 1, "default:0.1", 0, eeg_model="raw", eeg_accuracy=1.0)
    assert plain.run_id != eeg.run_id and plain.learner_key == eeg.learner_key
    a = train_run(plain, tmp_path / plain.run_id, **kwargs)
    b = train_run(eeg, tmp_path / eeg.run_id, **kwargs)
    for key in ("evals", "train_episodes", "final_test_successes", "final_test_return"):
        assert a[key] == b[key], key


def test_behaviour_cloning_is_not_offered_for_eeg_rewards():
    # BC never sees a reward, so a decoded one would change nothing
    assert "bc" in cfg.ALGORITHM_NAMES and "bc" not in cfg.EEG_ALGORITHMS
    with pytest.raises(InputError, match="eeg_algorithm"):
        s2.Seed002Config.preset("small", eeg_algorithm="bc")


def test_the_normaliser_floors_each_std_as_baselines_norm_eps_does():
    from stable_baselines3.common.vec_env import VecNormalize

    from neurocoach.experiments.seed002.train import normalizer_epsilon

    settings = cfg.algorithm_settings("ddpg_her", "paper")
    assert settings["norm_eps"] == 0.01
    eps = normalizer_epsilon(settings)
    venv = make_vec_env(1, "default:0.1", 1, seed=0)
    vn = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=5.0, epsilon=eps)
    rms = vn.obs_rms["observation"]
    rms.mean[:] = 0.0
    rms.var[:] = 1e-8  # a ball at rest: std 1e-4
    rms.var[0] = 0.04  # a moving coordinate: std 0.2
    rms.var[2] = 1e-4  # where the floor and the std meet: std 0.01
    obs = {k: np.zeros(r.mean.shape) for k, r in vn.obs_rms.items()}
    obs["observation"][:3] = 0.01
    z = vn.normalize_obs(obs)["observation"][:3]
    # Baselines her/normalizer.py: (x - mean) / max(std, norm_eps)
    baselines = 0.01 / np.maximum(np.sqrt(rms.var[:3]), 0.01)  # 0.05, 1.0, 1.0
    np.testing.assert_allclose(z[:2], baselines[:2], rtol=2e-3)
    assert z[2] == pytest.approx(baselines[2] / np.sqrt(2), rel=1e-5)  # where they meet
    # SB3's own epsilon would blow the resting ball's 0.01 m up to the clip (5)
    raw = VecNormalize(make_vec_env(1, "default:0.1", 1, seed=0), norm_obs=True,
                       norm_reward=False, clip_obs=5.0)
    raw.obs_rms = vn.obs_rms
    assert raw.normalize_obs(obs)["observation"][1] == 5.0
    assert normalizer_epsilon({}) == 1e-8  # SB3's default where a setting has none


class _Payload:
    """Unpickling this writes a marker file: what a run directory from a stranger holds."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return _write_marker, (self.marker,)


def _write_marker(path):
    with open(path, "w") as handle:
        handle.write("ran")


def _killed_ddpg_run(tmp_path):
    """A DDPG run stopped after its first checkpoint: (spec, kwargs, checkpoint dir)."""
    spec = RunSpec("ddpg", 1, "default:0.1", 0)
    settings = dict(cfg.algorithm_settings("ddpg", "small"), net_arch=[16, 16])
    kwargs = dict(algo_class="BaselinesDDPG", her=False, settings=settings, rng_seed=0,
                  total_timesteps=320, eval_freq=160, n_eval_episodes=1, n_final_episodes=1,
                  checkpoint_freq=160)

    class Killed(Exception):
        pass

    def kill_after_170(n, seen=[0]):  # noqa: B006 (a counter)
        seen[0] += n
        if seen[0] > 170:
            raise Killed

    with pytest.raises(Killed):
        train_run(spec, tmp_path / spec.run_id, advance=kill_after_170, **kwargs)
    return spec, kwargs, tmp_path / spec.run_id / "checkpoint"


@pytest.mark.parametrize("victim", ["model.zip", "replay_buffer.pkl"])
def test_a_checkpoint_with_a_replaced_pickle_is_refused_before_loading(tmp_path, victim):
    import pickle
    import zipfile

    spec, kwargs, ckpt = _killed_ddpg_run(tmp_path)
    marker = tmp_path / "ran"
    evil = pickle.dumps(_Payload(marker))
    if victim == "model.zip":  # SB3's data entry is cloudpickled
        with zipfile.ZipFile(ckpt / victim, "w") as z:
            z.writestr("data", evil)
    else:
        (ckpt / victim).write_bytes(evil)
    with pytest.raises(InputError, match=f"{victim}: changed since the checkpoint was sealed"):
        train_run(spec, tmp_path / spec.run_id, **kwargs)
    assert not marker.exists()
    pickle.loads(evil)  # the payload is live: unpickled, it runs
    assert marker.exists()


def test_a_sealed_checkpoint_that_does_not_load_is_one_line(tmp_path):
    """The user's own model.zip cut short (and sealed so): one line, not a traceback."""
    from neurocoach.experiments.seed002.runs import STATE_FILE
    from neurocoach.store.sealed import seal_files

    spec, kwargs, ckpt = _killed_ddpg_run(tmp_path)
    data = (ckpt / "model.zip").read_bytes()
    (ckpt / "model.zip").write_bytes(data[: len(data) // 2])
    state = json.loads((ckpt / STATE_FILE).read_text())
    state["sealed"] = seal_files(ckpt, spec.run_id, exclude=(STATE_FILE,))
    (ckpt / STATE_FILE).write_text(json.dumps(state))
    with pytest.raises(InputError, match="the checkpoint cannot be loaded .*delete"):
        train_run(spec, tmp_path / spec.run_id, **kwargs)


def test_the_progress_of_a_run_ends_at_its_total(tmp_path):
    """Two envs step in pairs past an odd total: the progress told stops at the total."""
    spec = RunSpec("ddpg", 1, "default:0.1", 0)
    settings = dict(cfg.algorithm_settings("ddpg", "small"), net_arch=[16, 16])
    told = []
    result = train_run(spec, tmp_path / spec.run_id, algo_class="BaselinesDDPG", her=False,
                       settings=settings, rng_seed=0, total_timesteps=161, eval_freq=160,
                       n_eval_episodes=1, n_final_episodes=1, checkpoint_freq=1000,
                       advance=told.append)
    assert result["timesteps"] > 161 and sum(told) == 161


@pytest.mark.parametrize("algo, setting, keyword, trained, tested", [
    ("ddpg_her_seed_reward", "train_our_penalties", "our_penalties", False, True),
    ("ddpg_her_near_ball", "train_near_ball_start", "near_ball_start", 0.5, 0.0),
])
def test_an_ablation_changes_the_training_envs_only_and_is_tested_on_v0(
        tmp_path, monkeypatch, algo, setting, keyword, trained, tested):
    """Issue 23 item 4's ablations are ``ddpg_her`` whose training envs change (the seed's
    reward without our foul and out-of-court penalties; half the episodes starting with
    the gripper near the red ball); their test envs keep v0's rules and starts."""
    from neurocoach.experiments.seed002 import agents, train
    from neurocoach.world.precision_ball.env import PrecisionBallEnv

    settings = cfg.algorithm_settings(algo, "small")
    base = cfg.algorithm_settings("ddpg_her", "small")
    assert {k: v for k, v in settings.items() if k != setting} == base
    made = {}
    real_vec, real_env = agents.make_vec_env, train.PrecisionBallEnv

    def vec(*args, **kwargs):
        venv = real_vec(*args, **kwargs)
        made["train"] = venv.get_attr(keyword)
        return venv

    def env(**kwargs):
        made.setdefault("test", []).append(getattr(real_env(**kwargs), keyword))
        return real_env(**kwargs)

    monkeypatch.setattr(agents, "make_vec_env", vec)
    monkeypatch.setattr(train, "PrecisionBallEnv", env)
    spec = RunSpec(algo, 3, "default:0.1", 0)
    train_run(spec, tmp_path / spec.run_id, algo_class="BaselinesDDPG", her=True,
              settings=dict(settings, net_arch=[16, 16]), total_timesteps=200, rng_seed=0,
              eval_freq=200, n_eval_episodes=1, n_final_episodes=1, checkpoint_freq=1000)
    assert made["train"] == [trained] * int(settings["n_envs"])
    assert made["test"] == [tested]
    assert getattr(PrecisionBallEnv(stage=3), keyword) == tested  # v0's
