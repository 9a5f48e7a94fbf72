"""``compare.json`` end to end on a tiny world, and the ``learn compare`` command's refusals."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from neurocoach._validate import InputError
from neurocoach.cli.learn import learn_app
from neurocoach.experiments.seed000 import learn_compare as lc


def tiny_config(**overrides):
    values = dict(
        n_runs=3, runs_per_batch=2, budgets=(5, 10), accuracies=(0.9, 1.0),
        n_pool_throws=10, n_eval_throws=10, oracle_search_throws=15, oracle_measure_throws=30,
        grid_elevation_deg=(35.0, 55.0), grid_along_m=(0.0, 0.06), grid_left_m=(-0.03, 0.0),
        learners=("seed-normalised", "thompson+posterior", "factored-lri"), junction_runs=0,
        n_jobs=1)
    return lc.CompareConfig.preset("small", **{**values, **overrides})


def test_compare_json_has_the_rows_the_issue_asks_for(tmp_path):
    out = tmp_path / "run"
    results = lc.run(out, tiny_config(), rng_seed=3)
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
