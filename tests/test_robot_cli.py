"""``robot.json`` end to end on a tiny teaching run, and ``robot evaluate``'s refusals."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from neurocoach._validate import InputError
from neurocoach.cli.robot import robot_app
from neurocoach.experiments.seed000 import robot_evaluate as re_
from neurocoach.experiments.seed000.reported import SEED_REPORTED
from store_helpers import kill_after

# the closed loop's robot-test row (neurocoach.experiments.seed000.summary.summarise)
CLOSED_LOOP_ROW = {"state", "distance_ft", "tilt_deg", "pan_deg", "action", "success_rate",
                   "within_6in", "within_8in", "within_10in", "expert_success_rate"}


def tiny_config(**overrides):
    values = dict(n_experts=1, throws_per_session=3, n_calibration_trials=40,
                  states=(0, 20, 35), throws_per_state=4, n_fk_configs=50, n_trainees=1,
                  coaching_throws_per_session=2)
    return re_.RobotEvaluateConfig.preset("small", **{**values, **overrides})


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("robot") / "run"
    return out, re_.run(out, tiny_config(), rng_seed=7)


def test_robot_json_has_the_closed_loops_fields_and_the_agreement_figures(tiny_run):
    out, results = tiny_run
    on_disk = json.loads((out / re_.RESULTS_FILENAME).read_text())
    assert [r["state"] for r in on_disk["by_state"]] == [0, 20, 35]
    for row in on_disk["by_state"]:
        assert CLOSED_LOOP_ROW <= set(row)
        assert row["n_throws"] == 4
        for key in ("success_rate", "within_6in", "within_8in", "within_10in"):
            assert 0.0 <= row[key] <= 1.0
        assert row["within_6in"] <= row["within_8in"] <= row["within_10in"]
    robot = on_disk["robot"]
    assert robot["n_throws"] == 12
    rates = [r["success_rate"] for r in on_disk["by_state"]]
    assert robot["success_rate"] == pytest.approx(np.mean(rates))
    first = on_disk["by_state"][0]  # state 0 is Fig. 7's bin at 4 ft; 5-7 ft's were not run
    for key in ("within_6in", "within_8in", "within_10in"):
        assert robot["fig7"]["by_distance"]["4"][key] == first[key]
        assert robot["fig7"]["by_distance"]["5"][key] is None  # NaN is written as null
    assert on_disk["fk_agreement"]["n_configs"] == 50
    assert on_disk["fk_agreement"]["max_error_m"] < 0.01
    assert on_disk["fk_agreement"]["mean_error_m"] <= on_disk["fk_agreement"]["max_error_m"]
    physics = on_disk["physics_agreement"]
    if physics["n_throws_compared"]:
        assert physics["max_landing_difference_m"] < 0.01
    assert on_disk["rng_seed"] == 7
    assert on_disk["config"]["throws_per_state"] == 4
    assert on_disk["seed_reported"]["robot"] == json.loads(json.dumps(SEED_REPORTED["robot"]))
    assert "mujoco" in on_disk["versions"]
    assert (out / "run.sqlite").exists()


def test_the_figures_draw_the_seed_s_values_beside_the_jaco_s(tiny_run, tmp_path,
                                                               monkeypatch):
    """Issue 25 item 5: robot evaluate draws the closed loop's three figures for the Jaco,
    each with seed 000's values (Table V per state, the text's 81 % within 6 in for
    Fig. 7, Table VI per distance)."""
    from figure_helpers import horizontal_lines, lines, saved_figures
    from neurocoach.report.seed000_figures import robot_figures

    out, results = tiny_run
    assert results["figures"] == ["robot_by_state.png", "robot_precision_by_distance.png",
                                  "coaching_by_distance.png"]
    for name in results["figures"]:
        assert (out / name).stat().st_size > 1000
    figures = saved_figures(monkeypatch)
    robot_figures(results["by_state"], results["robot"], results["coaching"],
                  results["seed_reported"], tmp_path, who="Jaco in MuJoCo")
    reported = {r["state"]: r for r in SEED_REPORTED["robot"]["by_state"]}
    (table_v,) = [y for _, label, y in lines(figures["robot_by_state.png"])
                  if "Table V" in label]
    assert table_v.tolist() == [reported[s]["robot_success"] for s in (0, 20, 35)]
    fig7 = horizontal_lines(figures["robot_precision_by_distance.png"])
    assert [(i, y) for i, _, y in fig7] == [(0, SEED_REPORTED["robot"]["within_6in_text"]),
                                            (1, SEED_REPORTED["robot"]["within_6in_text"])]
    seed_vi = SEED_REPORTED["coaching"]["by_distance"]
    drawn = [y.tolist() for _, label, y in lines(figures["coaching_by_distance.png"])]
    assert [seed_vi[d]["robot_within_6in"] for d in ("4", "5", "6", "7")] in drawn
    assert [seed_vi[d]["human_within_6in"] for d in ("4", "5", "6", "7")] in drawn


def test_children_are_coached_by_the_jaco_and_by_a_human(tiny_run):
    """Table VI: one child, 36 states, 2 throws per session in each condition; the
    human-coached column is the closed loop's (same children, boxes and streams)."""
    from neurocoach.experiments.seed000 import study as s0
    from neurocoach.experiments.seed000.summary import coaching_summary
    from neurocoach.store import run_store

    out, results = tiny_run
    coaching = results["coaching"]
    assert set(coaching["by_distance"]) == {"4", "5", "6", "7"}
    for row in coaching["by_distance"].values():
        assert row["n_robot_throws"] == row["n_human_throws"] == 2
    for key in ("robot_coached_success", "human_coached_success",
                "robot_coached_within_6in", "human_coached_within_6in"):
        assert 0.0 <= coaching[key] <= 1.0
    assert results["seed_reported"]["coaching"]["by_distance"]["4"]["robot_within_6in"] == 0.92
    cfg = tiny_config().teaching_config()
    panel = s0.make_panel(cfg, 7)
    other = out.parent / "closed-loop-coaching"
    other.mkdir()
    store = run_store.create(other)
    with store:
        run_id = store.add_run("seed000", cfg.to_dict(), 7)
        plan = np.full(36, -1)  # no robot plan: only the human column is compared
        s0.coach(cfg, panel, plan, None, store, run_id, 7, lambda k: None)
        human = coaching_summary(store, run_id)
    assert human["human_coached_within_6in"] == coaching["human_coached_within_6in"]
    assert human["human_coached_success"] == coaching["human_coached_success"]


def test_the_robot_throws_the_closed_loops_plan(tiny_run):
    """Same seed and teaching settings: the same SAPM plan as seed 000's loop."""
    from neurocoach.experiments.seed000 import study as s0
    from neurocoach.learn.throw_library import plan_actions
    from neurocoach.store import run_store

    out, results = tiny_run
    cfg = tiny_config().teaching_config()
    panel = s0.make_panel(cfg, 7)
    calibration = s0.calibrate(cfg, panel, 7)
    other = out.parent / "closed-loop"
    other.mkdir()
    store = run_store.create(other)
    with store:
        run_id = store.add_run("seed000", cfg.to_dict(), 7)
        sapm, _, _ = s0.teach(cfg, panel, calibration, store, run_id, 7, lambda k: None)
    plan = plan_actions(sapm, by=cfg.planning)
    assert [r["action"] for r in results["by_state"]] == [int(plan[s]) for s in (0, 20, 35)]


def test_an_existing_run_directory_is_refused(tiny_run):
    out, _ = tiny_run
    with pytest.raises(InputError, match="already holds files"):
        re_.run(out, tiny_config(), rng_seed=7)


def test_config_refuses_bad_values():
    with pytest.raises(InputError, match="size"):
        re_.RobotEvaluateConfig.preset("huge")
    with pytest.raises(InputError, match="states"):
        tiny_config(states=(0, 36))
    with pytest.raises(InputError, match="states"):
        tiny_config(states=(3, 3))
    with pytest.raises(InputError, match="throws_per_state"):
        tiny_config(throws_per_state=0)
    with pytest.raises(InputError, match="planning"):
        tiny_config(planning="vibes")


@pytest.mark.parametrize("args, message", [
    (["evaluate", "--size", "huge"], "--size"),
    (["evaluate", "--seed", "-1"], "--seed"),
    (["evaluate", "--seed", "x"], "--seed"),
])
def test_command_checks_input_before_creating_anything(tmp_path, args, message):
    out = tmp_path / "never"
    result = CliRunner().invoke(robot_app, args + ["--out", str(out)])
    assert isinstance(result.exception, InputError)
    assert message in str(result.exception)
    assert not out.exists()


def test_command_refuses_a_directory_that_holds_files(tmp_path):
    (tmp_path / "old.json").write_text("{}")
    result = CliRunner().invoke(robot_app, ["evaluate", "--out", str(tmp_path)])
    assert isinstance(result.exception, InputError)
    assert "already holds files" in str(result.exception)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.json"]


KILLED_CHILD = """
import sys
from neurocoach.experiments.seed000 import robot_evaluate as re_
values = dict(n_experts=1, throws_per_session=3, n_calibration_trials=40,
              states=(0, 20, 35), throws_per_state=4, n_fk_configs=50, n_trainees=1,
              coaching_throws_per_session=2)
re_.run(sys.argv[1], re_.RobotEvaluateConfig.preset("small", **values), rng_seed=7)
"""


def _comparable(results):
    """robot.json without what a clock measures (throughput) or the environment sets."""
    return {k: v for k, v in results.items() if k not in ("throughput", "versions")}


@pytest.mark.parametrize("kill_after_trials", [110])  # in the robot test (demo tests the rest)
def test_an_evaluation_killed_by_sigkill_resumes_to_the_uninterrupted_results(
        tiny_run, tmp_path, kill_after_trials):
    """Issue 25 item 3: robot evaluate --resume, with demo's guarantee (but the timings)."""
    import subprocess
    import sys

    uninterrupted = json.loads((tiny_run[0] / re_.RESULTS_FILENAME).read_text())
    run_dir = tmp_path / "killed"
    run_dir.mkdir()
    child = subprocess.Popen([sys.executable, "-c", KILLED_CHILD, str(run_dir)])
    kill_after(child, run_dir / "run.sqlite", kill_after_trials, "evaluation")
    assert not (run_dir / re_.RESULTS_FILENAME).exists()
    result = CliRunner().invoke(robot_app, ["evaluate", "--resume", str(run_dir)])
    assert result.exit_code == 0, result.output
    resumed = json.loads((run_dir / re_.RESULTS_FILENAME).read_text())
    assert _comparable(resumed) == _comparable(uninterrupted)
    again = CliRunner().invoke(robot_app, ["evaluate", "--resume", str(run_dir)])
    assert isinstance(again.exception, InputError) and "complete" in str(again.exception)


def test_the_printed_table_fits_80_columns(tiny_run):
    """Issue 25 item 4: the bins were wrapped over two lines ("[-15," / "0)")."""
    import os

    from rich.console import Console

    from neurocoach.report.robot_tables import by_state_table

    console = Console(width=80, record=True, file=open(os.devnull, "w"))
    console.print(by_state_table(tiny_run[1]))
    text = console.export_text()
    assert "…" not in text and max(len(line) for line in text.splitlines()) <= 80
    assert "-15..0" in text  # state 0's pan bin, on one line
