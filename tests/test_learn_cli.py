"""``compare.json`` end to end on a tiny world, its resume, and the command's refusals."""

import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from neurocoach._validate import InputError
from neurocoach.cli.learn import learn_app
from neurocoach.experiments.seed000 import learn_compare as lc
from neurocoach.store.run_store import STORE_FILENAME
from store_helpers import kill_after


def tiny_config(**overrides):
    values = dict(
        n_runs=3, runs_per_batch=2, budgets=(5, 10), accuracies=(0.9, 1.0),
        n_pool_throws=10, n_eval_throws=10, oracle_search_throws=15, oracle_measure_throws=30,
        grid_elevation_deg=(35.0, 55.0), grid_along_m=(0.0, 0.06), grid_left_m=(-0.03, 0.0),
        learners=("seed-normalised", "thompson+posterior", "factored-lri"), junction_runs=0,
        n_jobs=1)
    return lc.CompareConfig.preset("small", **{**values, **overrides})


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """An uninterrupted tiny comparison with two worker processes (n_jobs=2)."""
    out = tmp_path_factory.mktemp("compare") / "run"
    return out, lc.run(out, tiny_config(n_jobs=2), rng_seed=3)


def comparable(results, *also):
    """What a resumed run (or a run elsewhere) must give alike: all but the timings, the
    versions and where it ran."""
    return {k: v for k, v in json.loads(json.dumps(results)).items()
            if k not in ("timing_s", "versions", "engine", *also)}


def test_compare_json_has_the_rows_the_issue_asks_for(tiny_run):
    out, results = tiny_run
    on_disk = json.loads((out / lc.RESULTS_FILENAME).read_text())
    assert on_disk["results"] == json.loads(json.dumps(results["results"]))
    rows = on_disk["results"]
    assert len(rows) == 3 * 2 * 2
    for row in rows:
        assert {"learner", "decoder_accuracy", "budget", "oracle_ratio", "ci95", "runs"} <= set(row)
        assert row["runs"] == 3
        assert row["ci95"][0] <= row["oracle_ratio"] <= row["ci95"][1]
    for key in ("rng_seed", "config", "versions", "seed_reported", "oracle", "fig6", "goal"):
        assert key in on_disk
    assert on_disk["rng_seed"] == 3
    assert on_disk["config"]["n_runs"] == 3
    assert on_disk["goal"]["measured"] is False  # budget 50 was not run
    curve = on_disk["fig6"]["curves"]["thompson+posterior"]["0.9"]
    assert len(curve) == 10 and all(0 <= v <= 1 for v in curve)
    # a plan scores the evaluation table's success; the oracle is the yardstick
    oracle = np.array(on_disk["oracle"]["success"])
    best = np.array(on_disk["grid"]["best_action_success"])
    assert np.all(oracle > 0) and np.all(best <= 1)
    assert (out / lc.FIGURE_FILENAME).exists()
    with pytest.raises(InputError, match="already holds files"):
        lc.run(out, tiny_config(), rng_seed=3)
    with pytest.raises(InputError, match="complete"):
        lc.run(out, resume=True)


def test_the_figures_draw_every_curve_with_its_band_and_the_headline_references(
        tiny_run, tmp_path, monkeypatch):
    """Issue 25 item 5: Fig. 6 as one panel per kind of learner, each curve with its 95 %
    band over runs (from ``se``), the seed's rule in grey in the other panels; the oracle
    ratio against accuracy and budget with the goal and the grid's throws drawn."""
    from figure_helpers import horizontal_lines, lines, saved_figures
    from neurocoach.report.learn_figures import save_fig6, save_oracle_ratio

    out, results = tiny_run
    assert results["figures"] == [lc.FIGURE_FILENAME, lc.RATIO_FIGURE_FILENAME]
    fig6 = results["fig6"]
    for name, by_key in fig6["curves"].items():
        assert fig6["runs"][name]["0.9"] == 3
        assert len(fig6["se"][name]["0.9"]) == len(by_key["0.9"]) == 10
    figures = saved_figures(monkeypatch)
    save_fig6(fig6, tmp_path / "fig6.png")
    save_oracle_ratio(results, tmp_path / "ratio.png")
    drawn = figures["fig6.png"]
    titles = [ax.get_title() for ax in drawn.axes if ax.get_visible()]
    assert titles == ["seed 000's rules", "automata", "value learners and bandits"]
    curves = {(i, label): y for i, label, y in lines(drawn)}
    assert np.allclose(curves[(2, "thompson+posterior (3 runs)")],
                       fig6["curves"]["thompson+posterior"]["0.9"])
    assert (1, "seed-normalised (seed 000's rule)") in curves  # the grey reference
    assert sum(len(ax.collections) for ax in drawn.axes) == 3  # one band per curve
    ratio = horizontal_lines(figures["ratio.png"])
    for panel in (0, 1):
        assert (panel, "goal: 0.9 of the oracle", 0.9) in ratio
        assert (panel, "a random grid throw",
                results["reference"]["random_grid_action_ratio"]) in ratio


KILLED_CHILD = """
import sys
sys.path.insert(0, {tests!r})
from test_learn_cli import tiny_config
from neurocoach.experiments.seed000 import learn_compare as lc
lc.run(sys.argv[1], tiny_config(n_jobs=2), rng_seed=3)
"""


def test_a_comparison_killed_by_sigkill_resumes_to_the_uninterrupted_results(tiny_run,
                                                                              tmp_path):
    """Issue 25 item 3: killed (with its two workers alive) while the oracle is searched,
    after the tables were committed; ``--resume`` at once is not refused by the workers'
    copy of the lock, and ends with the uninterrupted compare.json."""
    from pathlib import Path

    run_dir = tmp_path / "killed"
    child = subprocess.Popen([sys.executable, "-c", KILLED_CHILD.format(
        tests=str(Path(__file__).parent)), str(run_dir)])
    kill_after(child, run_dir / STORE_FILENAME, 1, "comparison", table="checkpoints")
    assert not (run_dir / lc.RESULTS_FILENAME).exists()
    result = CliRunner().invoke(learn_app, ["compare", "--resume", str(run_dir)])
    assert result.exit_code == 0, result.output
    resumed = json.loads((run_dir / lc.RESULTS_FILENAME).read_text())
    assert comparable(resumed) == comparable(tiny_run[1])


def test_a_resumed_comparison_reads_its_finished_batches_instead_of_running_them(
        tiny_run, tmp_path, monkeypatch):
    """Stopped (Ctrl-C) in the second of the two batches of runs: the resume runs that one
    only, and the batch read back from the store gives the rows it gave."""
    real, calls = lc._run_batch, []

    def second_interrupts(context, batch, runs, space):
        calls.append(batch)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(context, batch, runs, space)

    monkeypatch.setattr(lc, "_run_batch", second_interrupts)
    out = tmp_path / "stopped"
    with pytest.raises(KeyboardInterrupt):
        lc.run(out, tiny_config(n_jobs=1), rng_seed=3)
    calls.clear()
    monkeypatch.setattr(lc, "_run_batch", lambda *job: calls.append(job[1]) or real(*job))
    resumed = lc.run(out, resume=True)
    assert calls == [1]
    assert comparable(resumed, "config") == comparable(tiny_run[1], "config")
    config = json.loads(json.dumps(tiny_run[1]["config"]))
    assert json.loads(json.dumps(resumed["config"])) == {**config, "n_jobs": 1}


def test_config_refuses_bad_values():
    with pytest.raises(InputError, match="size"):
        lc.CompareConfig.preset("huge")
    with pytest.raises(InputError, match="accuracies"):
        tiny_config(accuracies=(0.5,))
    with pytest.raises(InputError, match="learners"):
        tiny_config(learners=("rainbow",))
    with pytest.raises(InputError, match="performer"):
        tiny_config(performer="child")


@pytest.mark.parametrize("args, words", [
    (["compare", "--size", "huge"], ["--size", "'huge'"]),
    (["compare", "--seed", "-3"], ["--seed", "-3"]),
    (["compare", "--seed", "abc"], ["--seed", "'abc'"]),
])
def test_command_refuses_bad_input_before_any_work(args, words):
    result = CliRunner().invoke(learn_app, args)
    assert isinstance(result.exception, InputError)
    for word in words:
        assert word in str(result.exception)


def test_command_refuses_a_directory_that_holds_anything(tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    result = CliRunner().invoke(learn_app, ["compare", "--out", str(tmp_path)])
    assert isinstance(result.exception, InputError)
    assert "already holds files" in str(result.exception)
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


def test_help_lists_the_options():
    result = CliRunner().invoke(learn_app, ["compare", "--help"])
    assert result.exit_code == 0
    for option in ("--size", "--seed", "--out"):
        assert option in result.output
