"""The decoder channel through the closed loop's simulated EEG and detectors."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.bci.eeg_channel import (
    FAILURE,
    SUCCESS,
    UNUSED,
    EEGChannel,
    EEGChannelConfig,
    build_eeg_channel,
)
from neurocoach.learn.compare import LearnerSpec, TableEvaluator, TableWorld, run_learners


def hand_made():
    # success pool: 3 decoded successes, 1 decoded failure, 1 unused (of 5)
    # failure pool: 2 decoded failures, 2 decoded successes, 1 unused
    return EEGChannel([SUCCESS, SUCCESS, FAILURE, UNUSED, SUCCESS],
                      [FAILURE, SUCCESS, UNUSED, FAILURE, SUCCESS], false_alarm=0.2, miss=0.3)


def test_the_error_draw_picks_the_pool_trial_of_the_throws_true_class():
    channel = hand_made()
    u = np.array([0.0, 0.45, 0.65, 0.99, 0.0, 0.25, 0.5])
    success = np.array([True, True, True, True, False, False, False])
    observed, used = channel.decode(success, u)
    # pool indices floor(5 u): 0, 2, 3, 4 of the success pool; 0, 1, 2 of the failure pool
    np.testing.assert_array_equal(observed, [True, False, False, True, False, True, False])
    np.testing.assert_array_equal(used, [True, True, False, True, True, True, False])


def test_measured_confusion_counts_the_used_trials_of_each_pool():
    m = hand_made().measured_confusion()
    assert m["errp_specificity"] == pytest.approx(3 / 4)
    assert m["errp_sensitivity"] == pytest.approx(2 / 4)
    assert m["balanced_accuracy"] == pytest.approx(0.625)
    assert (m["used_share_success"], m["used_share_failure"]) == (0.8, 0.8)
    assert hand_made().accuracy == pytest.approx(0.625)


def test_bad_pools_and_rates_are_refused():
    with pytest.raises(InputError, match="one length"):
        EEGChannel([1, 0], [1], 0.1, 0.1)
    with pytest.raises(InputError, match="codes"):
        EEGChannel([1, 2], [1, 0], 0.1, 0.1)
    with pytest.raises(InputError, match="better than chance"):
        EEGChannel([1, 0], [1, 0], 0.6, 0.5)
    with pytest.raises(InputError, match="unused"):
        EEGChannel([UNUSED, UNUSED], [1, 0], 0.1, 0.1)
    with pytest.raises(InputError, match="error_draw"):
        hand_made().decode(np.array([True]), np.array([1.0]))
    with pytest.raises(InputError, match="detectors"):
        EEGChannelConfig(detectors="best")


def test_a_detector_no_better_than_chance_in_calibration_is_refused_with_a_remedy():
    # 200 calibration trials of this person: the ErrP detector's CV is below chance
    with pytest.raises(InputError, match="no better than chance.*more calibration trials"):
        build_eeg_channel(EEGChannelConfig(n_calibration_trials=200, n_pool_trials=10),
                          rng_seed=0, kind=9)


class Counting:
    """Records how many rows each update got."""

    def __init__(self, n_rows):
        self.n_rows, self.updated = n_rows, []

    def select(self, rows, rng):
        return np.zeros(len(rows), dtype=int)

    def update(self, rows, actions, observed, rng):
        self.updated.append(len(rows))

    def plan(self, rng):
        return np.zeros(self.n_rows, dtype=int)


def test_unused_trials_count_in_the_budget_but_teach_nothing():
    channel = hand_made()
    p = np.full((2, 3), 0.5)
    world = TableWorld(p, 4, 4, max_trials=200, runs=(0, 1, 2))
    made = {}

    def factory(n_rows, reward):
        made["x"] = Counting(n_rows)
        return made["x"]

    (record,) = run_learners([(LearnerSpec("count", factory), channel, 1000)], world,
                             TableEvaluator(p), batch=0, budgets=[200], rng_seed=4,
                             learner_kind=5)
    assert len(made["x"].updated) <= 200  # one update per trial at most, never more rows
    assert sum(made["x"].updated) == pytest.approx(0.8 * 200 * 6, rel=0.08)
    assert record.used_share == pytest.approx(sum(made["x"].updated) / 1200)
    assert record.channel == "eeg" and record.accuracy == pytest.approx(0.625)


@pytest.fixture(scope="module")
def simulated():
    return build_eeg_channel(EEGChannelConfig(n_calibration_trials=400, n_pool_trials=400),
                             rng_seed=0, kind=9)


def test_the_simulated_detectors_decode_failures_as_failures_more_often(simulated):
    m = simulated.metrics["measured"]
    # a decoded failure is more likely after a true failure than after a success
    assert m["errp_sensitivity"] > 1.0 - m["errp_specificity"] + 0.05
    assert simulated.accuracy == pytest.approx(m["balanced_accuracy"])
    # the ERD/ERS detector misses some throws: those trials are unused
    assert 0.3 < m["used_share_success"] < 1.0 and 0.3 < m["used_share_failure"] < 1.0
    cv = simulated.metrics["calibration_cv"]["errp"]
    assert simulated.false_alarm == pytest.approx(1 - cv["specificity"])
    assert simulated.miss == pytest.approx(1 - cv["sensitivity"])


def test_the_channel_is_reproducible_and_decodes_a_throw_the_same_way_every_time(simulated):
    again = build_eeg_channel(EEGChannelConfig(n_calibration_trials=400, n_pool_trials=400),
                              rng_seed=0, kind=9)
    np.testing.assert_array_equal(simulated.success_pool, again.success_pool)
    np.testing.assert_array_equal(simulated.failure_pool, again.failure_pool)
    u = np.random.default_rng(0).random(50)
    s = u < 0.5
    first = simulated.decode(s, u)
    np.testing.assert_array_equal(first[0], again.decode(s, u)[0])
    np.testing.assert_array_equal(first[1], again.decode(s, u)[1])


def test_compare_json_reports_the_eeg_rows_their_channel_and_the_deep_rows(tmp_path, simulated,
                                                                           monkeypatch):
    pytest.importorskip("stable_baselines3")
    from neurocoach.experiments.seed000 import learn_compare as lc

    monkeypatch.setattr(lc, "build_eeg_channel", lambda config, rng_seed, kind: simulated)
    config = lc.CompareConfig.preset(
        "small", n_runs=2, runs_per_batch=2, budgets=(4, 8), accuracies=(0.9,),
        n_pool_throws=10, n_eval_throws=10, oracle_search_throws=15, oracle_measure_throws=30,
        grid_elevation_deg=(35.0, 55.0), grid_along_m=(0.0, 0.06), grid_left_m=(-0.03, 0.0),
        learners=("thompson+posterior", "a2c"), junction_runs=0, deep_runs=1,
        deep_accuracies=(0.9,), channels=("binary", "eeg"), n_jobs=1)
    results = lc.run(tmp_path / "run", config, rng_seed=1)
    eeg = [r for r in results["results"] if r["channel"] == "eeg"]
    assert [r["learner"] for r in eeg] == ["thompson+posterior"] * 2  # deep: binary only
    for row in eeg:
        assert row["decoder_accuracy"] == pytest.approx(simulated.accuracy)
        assert 0.3 < row["used_share"] < 1.0 and row["runs"] == 2
    deep = [r for r in results["results"] if r["family"] == "deep"]
    assert {(r["learner"], r["decoder_accuracy"], r["runs"]) for r in deep} == {("a2c", 0.9, 1)}
    assert results["channels"]["eeg"]["measured"]["balanced_accuracy"] == simulated.accuracy
    assert "rainbow" in results["deep"] and results["deep"]["runs"] == 1
    assert set(results["fig6"]["curves"]["thompson+posterior"]) == {"0.9", "eeg"}
