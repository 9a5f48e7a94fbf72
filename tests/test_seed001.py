"""Seed 001's learning study: transcribed tables, learners, replay, seed001.json, refusals."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from neurocoach._validate import InputError
from neurocoach.cli.experiment import experiment_app
from neurocoach.experiments.decode.reported import SEED001_CONFUSION, derived_accuracies
from neurocoach.experiments.seed001 import study as s1
from neurocoach.learn.basket_learners import (
    PosteriorConfig,
    QLearningConfig,
    check_confusion,
    robust_likelihood,
    run_q_learning,
    run_target_posterior,
)


@pytest.mark.parametrize("tables", [SEED001_CONFUSION, s1.SEED001_TRANSFER])
def test_transcribed_rows_sum_to_100_percent(tables):
    for m in tables.values():
        np.testing.assert_allclose(np.sum(m, axis=1), 100.0, atol=0.02)


def test_derived_figures_the_seed_reports_come_out_of_tables_i_ii():
    for p, (large, small) in {"P1": (0.7208, 0.6833), "P2": (0.6042, 0.6083)}.items():
        d = derived_accuracies(SEED001_CONFUSION[p])
        assert d["large"] == pytest.approx(large, abs=2e-4)  # the paper truncates
        assert d["small"] == pytest.approx(small, abs=2e-4)
    # "detecting left and right errors achieved an accuracy over 90%": true of Table I;
    # Table II gives 85 % by the same reading (a discrepancy in the seed, kept visible)
    assert derived_accuracies(SEED001_CONFUSION["P1"])["left_vs_right"] > 0.9
    assert derived_accuracies(SEED001_CONFUSION["P2"])["left_vs_right"] == pytest.approx(
        0.85, abs=1e-3)


def test_transfer_cells_the_seed_quotes_come_out_of_tables_iii_iv():
    p1, p2 = s1.transfer_derived("P1"), s1.transfer_derived("P2")
    assert p1["correct"] == pytest.approx(0.525, abs=1e-4)
    assert p2["correct"] == pytest.approx(0.4833, abs=1e-4)
    assert p1["left_1"] == pytest.approx(0.4583, abs=1e-4)
    assert p1["right_1"] == pytest.approx(0.3167, abs=1e-4)
    m1, m2 = s1.transfer_confusion("P1"), s1.transfer_confusion("P2")
    assert m1[4, 4] == pytest.approx(0.60, abs=1e-4) and m1[0, 0] == pytest.approx(0.625, abs=1e-4)
    assert m2[3, 3] == pytest.approx(0.4167, abs=1e-4)
    assert m2[4, 4] == pytest.approx(0.4417, abs=1e-4)


def test_replay_decoder_draws_the_table_rows():
    m = s1.transfer_confusion("P2")
    decode = s1.replay_decoder(m)
    rng = np.random.default_rng(0)
    actions = np.repeat(np.arange(5), 20000)
    classes = decode(actions, rng)
    freq = np.stack([np.bincount(classes[actions == a], minlength=5) / 20000 for a in range(5)])
    np.testing.assert_allclose(freq, m, atol=0.015)


def _perfect(target):
    def decode(actions, rng):
        return np.clip(actions - target, -2, 2) + 2
    return decode


@pytest.mark.parametrize("target", [0, 3])
def test_learners_find_the_target_with_a_perfect_decoder(target):
    rng = np.random.default_rng(1)
    q = run_q_learning(_perfect(target), 50, QLearningConfig(), rng)
    assert q.found(target).all()
    assert np.all(q.steps >= QLearningConfig().patience)
    cal = s1.calibration_confusion("P1")
    post = run_target_posterior(_perfect(target), 50, cal, PosteriorConfig(), rng)
    assert post.found(target).all() and post.steps.max() < 40
    # the trace is the posterior: rows sum to one and are NaN after commitment
    step = post.steps[0]
    assert np.nansum(post.trace[step - 1, 0]) == pytest.approx(1.0)
    assert np.isnan(post.trace[step:, 0]).all()


def test_q_learning_with_an_uninformative_decoder_rarely_commits_right():
    def noise(actions, rng):
        return rng.integers(5, size=actions.shape[0])
    out = run_q_learning(noise, 300, QLearningConfig(), np.random.default_rng(2))
    assert out.found(2).mean() < 0.5
    post = run_target_posterior(noise, 300, s1.calibration_confusion("P1"),
                                PosteriorConfig(), np.random.default_rng(3))
    assert post.found(2).mean() < 0.5


def test_robust_likelihood_mixes_and_reads_far_errors_as_two_baskets():
    cal = s1.calibration_confusion("P1")
    like = robust_likelihood(cal, 0.2)
    np.testing.assert_allclose(like.sum(axis=-1), 1.0)
    np.testing.assert_allclose(like[4, 0], 0.8 * cal[4] + 0.04)  # Right-4 read as Right-2
    np.testing.assert_allclose(like[2, 2], 0.8 * cal[2] + 0.04)
    assert like.min() >= 0.04


def test_bad_input_is_refused():
    with pytest.raises(InputError, match="row"):
        check_confusion("c", np.full((5, 5), 0.3))
    with pytest.raises(InputError):
        check_confusion("c", np.eye(4))
    with pytest.raises(InputError):
        s1.calibration_confusion("P3")
    with pytest.raises(InputError):
        s1.Seed001Config(runs=0)
    with pytest.raises(InputError):
        s1.Seed001Config.preset("huge")
    with pytest.raises(InputError):
        PosteriorConfig(evidence="sides")
    with pytest.raises(InputError):
        QLearningConfig(alpha=0.0)


def test_seed001_json_has_what_the_issue_asks_for(tmp_path, monkeypatch):
    from figure_helpers import saved_figures, vertical_lines

    figures = saved_figures(monkeypatch)
    config = s1.Seed001Config(runs=60, selection_worlds=40, simulate=False)
    done = []
    results = s1.run(tmp_path, config, rng_seed=4, advance=done.append)
    assert sum(done) == s1.progress_total(config)  # the bar ends at its total
    on_disk = json.loads((tmp_path / s1.RESULTS_FILENAME).read_text())
    for key in ("replay", "simulation", "rng_seed", "config", "versions", "seed_reported"):
        assert key in on_disk
    assert on_disk["simulation"]["built"] is False and on_disk["simulation"]["participants"] == {}
    assert on_disk["seed_reported"]["q_learning"]["P1"]["success_share"] == 0.92
    assert on_disk["config"]["q_learning"]["epsilon"] == 0.1
    # issue 25 item 4: the printed table fits 80 columns, nothing cut
    import os

    from rich.console import Console

    from neurocoach.report.seed001_tables import learner_table

    console = Console(width=80, record=True, file=open(os.devnull, "w"))
    console.print(learner_table(on_disk, "replay"))
    text = console.export_text()
    assert "…" not in text and max(len(line) for line in text.splitlines()) <= 80
    assert "posterior_correct_only" in text and "92% in ~70 steps" in " ".join(text.split())
    for p in ("P1", "P2"):
        part = on_disk["replay"]["participants"][p]
        assert part["chosen_basket"] == s1.SEED001_CHOSEN_BASKET[p]
        assert set(part["learners"]) == set(s1.LEARNERS)
        assert part["new_learner"] in s1.ADAPTIVE_LEARNERS
        assert part["new_learner"] == part["selection"]["chosen"] == part["goal"]["learner"]
        for r in part["learners"].values():
            assert {"success_share", "median_steps", "runs", "budget"} <= set(r)
            assert r["runs"] == 60 and r["budget"] == 200
            lo, hi = r["success_ci95"]
            assert lo <= r["success_share"] <= hi
            lo, hi = r["median_steps_ci95"]
            assert lo <= r["median_steps"] <= hi
            assert sum(r["committed_basket_counts"]) + r["uncommitted_runs"] == 60
        assert (tmp_path / on_disk["replay"]["figures"][p]["file"]).stat().st_size > 1000
    # issue 25 item 5: every learner's found share and steps beside the seed's 92 % / 75 %
    assert on_disk["figures"] == [s1.LEARNER_FIGURE]
    assert (tmp_path / s1.LEARNER_FIGURE).stat().st_size > 1000
    drawn = figures[s1.LEARNER_FIGURE]
    assert sorted((i, x) for i, _, x in vertical_lines(drawn)) == [
        (0, 0.92), (1, 70.0), (2, 0.75), (3, 100.0)]  # P1 share, steps; P2 share, steps
    bars = [patch.get_width() for patch in drawn.axes[0].patches]
    assert bars == [on_disk["replay"]["participants"]["P1"]["learners"][n]["success_share"]
                    for n in s1.LEARNERS]
    assert results["rng_seed"] == 4
    (tmp_path / "again").mkdir()
    again = s1.run(tmp_path / "again", config, rng_seed=4)
    assert again["replay"] == json.loads(json.dumps(results["replay"]))
    with pytest.raises(InputError):  # never overwritten
        s1.run(tmp_path, config, rng_seed=4)


def test_goal_is_computed_from_the_numbers_not_asserted():
    q = {"success_share": 0.5, "median_steps": 60.0}
    good = {"q_learning": q, "x": {"success_share": 0.98, "median_steps": 20.0}}
    slow = {"q_learning": q, "x": {"success_share": 0.98, "median_steps": 70.0}}
    weak = {"q_learning": q, "x": {"success_share": 0.96, "median_steps": 20.0}}
    assert s1._goal(good, "x", "P1")["met"]
    assert not s1._goal(slow, "x", "P1")["met"]
    assert not s1._goal(weak, "x", "P1")["met"]
    assert s1._goal(weak, "x", "P2")["met"]  # P2 only has to beat Q-learning
    assert not s1._goal({"q_learning": q, "x": {"success_share": 0.5, "median_steps": 9.0}},
                        "x", "P2")["met"]


def test_median_interval_brackets_the_median_and_narrows_with_n():
    rng = np.random.default_rng(0)
    small = rng.exponential(size=50)
    big = rng.exponential(size=5000)
    lo, hi = s1.median_interval(small)
    assert lo <= np.median(small) <= hi
    lo2, hi2 = s1.median_interval(big)
    assert lo2 <= np.log(2) <= hi2  # the exponential's true median
    assert hi2 - lo2 < hi - lo
    with pytest.raises(InputError):
        s1.median_interval([])


class _Chosen(Exception):
    pass


@pytest.mark.parametrize("reading, target, expected", [
    ("labels", None, {"P1": 4, "P2": 1}),
    ("text", None, {"P1": 1, "P2": 4}),
    ("text", 3, {"P1": 3, "P2": 3}),  # --target wins over either reading
])
def test_the_simulated_observers_choose_as_the_reading_says(monkeypatch, reading, target,
                                                            expected):
    """Issue 24 item 7: the text's reading (P1 1, P2 4) is an option; labels stay default."""
    def capture(participant, size, rng_seed, chosen_basket=None, **kwargs):
        raise _Chosen(chosen_basket)

    monkeypatch.setattr(s1, "simulate_participant", capture)
    config = s1.Seed001Config(chosen_baskets=reading, sim_target=target)
    for participant, basket in expected.items():
        with pytest.raises(_Chosen) as chosen:
            s1.simulation_participant(participant, config, 0)
        assert chosen.value.args == (basket,)
    assert s1.Seed001Config().chosen_baskets == "labels"
    assert s1.replay_participant("P1", s1.Seed001Config(
        runs=2, selection_worlds=2, chosen_baskets=reading), 0)[0]["chosen_basket"] == 4


def test_learners_are_scored_on_transfer_but_told_only_calibration(monkeypatch):
    seen = []
    original = s1.run_target_posterior

    def spy(decode, n, calibration, config, rng):
        seen.append(np.asarray(calibration))
        return original(decode, n, calibration, config, rng)

    original_adaptive = s1.run_target_adaptive

    def spy_adaptive(decode, n, calibration, config, rng):
        seen.append(np.asarray(calibration))
        return original_adaptive(decode, n, calibration, config, rng)

    monkeypatch.setattr(s1, "run_target_posterior", spy)
    monkeypatch.setattr(s1, "run_target_adaptive", spy_adaptive)
    s1.replay_participant("P2", s1.Seed001Config(runs=5, selection_worlds=5), 0)
    # 2 posterior learners, then every adaptive candidate on the replay and on the worlds
    assert len(seen) == 2 + 2 * len(s1.ADAPTIVE_LEARNERS)
    assert all(np.allclose(c, s1.calibration_confusion("P2")) for c in seen)
    assert not any(np.allclose(c, s1.transfer_confusion("P2")) for c in seen)


def test_cli_writes_the_run_and_refuses_bad_input(tmp_path):
    runner = CliRunner()
    out = tmp_path / "run"
    result = runner.invoke(experiment_app, ["seed001", "--runs", "20", "--no-simulation",
                                            "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "P1" in result.output and (out / "seed001.json").exists()
    assert "not yet built" not in result.output
    assert json.loads((out / "seed001.json").read_text())["config"]["runs"] == 20
    for args in (["--runs", "0"], ["--size", "huge"], ["--runs", "x"],
                 ["--participant", "P3"], ["--target", "0"], ["--target", "6"],
                 ["--chosen-baskets", "rows"]):
        bad = tmp_path / "bad"
        result = runner.invoke(experiment_app, ["seed001", *args, "--out", str(bad)])
        assert isinstance(result.exception, InputError), args
        assert not bad.exists()  # nothing written half-way
    result = runner.invoke(experiment_app, ["seed001", "--runs", "5", "--out", str(out)])
    assert isinstance(result.exception, InputError)  # a directory holding files is refused


@pytest.mark.parametrize("args, words", [
    (["--participant", "P3"], ["--participant", "'P3'"]),
    (["--target", "7"], ["--target", "7"]),
    (["--target", "0"], ["--target", "0"]),
    (["--runs", "0"], ["--runs", "0"]),
])
def test_entry_point_prints_one_line_and_exits_2(tmp_path, capsys, args, words):
    from neurocoach.cli import main

    bad = tmp_path / "bad"
    code = main(["experiment", "seed001", *args, "--out", str(bad)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert all(w in err[0] for w in words), err
    assert not bad.exists()


def test_adaptive_candidates_cover_every_rule_and_grid_and_keep_the_null_reading():
    assert len(s1.ADAPTIVE_LEARNERS) == len(s1.CONCENTRATION_GRIDS) * 2
    config = s1.Seed001Config(runs=5)
    assert config.adaptive.null_reading
    cal = s1.calibration_confusion("P1")

    def noise(actions, rng):
        return rng.integers(5, size=actions.shape[0])

    for name in s1.ADAPTIVE_LEARNERS:
        out = s1._learner(name, config, cal)(noise, 150, np.random.default_rng(8))
        # a decoder that says nothing: no candidate may commit in more than 1 run of 20
        assert (out.committed_basket >= 0).mean() <= 0.05, name
