"""The comparison's fairness: common random numbers, the channel, the scores and intervals."""

import numpy as np
import pytest
from scipy import stats

from neurocoach._validate import InputError
from neurocoach.learn.compare import (
    LearnerSpec,
    TableEvaluator,
    TableWorld,
    mean_and_ci95,
    oracle_ratio,
    run_learners,
)
from neurocoach.learn.linear_automata import LinearAutomaton
from neurocoach.learn.noisy_rewards import channel_rates


class Fixed:
    """A learner that always throws given actions and plans the first of them."""

    def __init__(self, n_rows, actions):
        self.n_rows, self.actions = n_rows, np.asarray(actions)
        self.seen = []

    def select(self, rows, rng):
        return np.resize(self.actions, len(rows))

    def update(self, rows, actions, observed, rng):
        self.seen.append(np.asarray(observed).copy())

    def plan(self, rng):
        return np.resize(self.actions, self.n_rows)


def world(p=None, runs=(0, 1), max_trials=50):
    p = np.array([[0.9, 0.1, 0.5], [0.2, 0.6, 0.4]]) if p is None else p
    return TableWorld(p, rng_seed=7, kind=4, max_trials=max_trials, runs=runs)


def test_throw_t_of_an_action_is_the_same_whoever_throws_it_and_whenever():
    w = world()
    rows = np.array([0, 3])  # state 0 of run 0 and state 1 of run 1
    first = w.outcomes(rows, np.array([2, 1]), np.array([5, 9]))
    # another learner, other actions before, other order: same (run, state, action, t)
    w.outcomes(np.array([1, 0]), np.array([0, 0]), np.array([0, 1]))
    again = w.outcomes(rows[::-1], np.array([1, 2]), np.array([9, 5]))
    np.testing.assert_array_equal(first[0], again[0][::-1])
    np.testing.assert_array_equal(first[1], again[1][::-1])


def test_tapes_do_not_depend_on_their_length_or_on_the_other_runs():
    a = world(runs=(0, 1), max_trials=20)
    b = world(runs=(1,), max_trials=50)
    rows_a, rows_b = np.array([2, 3]), np.array([0, 1])  # run 1 in both
    t = np.array([19, 4])
    np.testing.assert_array_equal(a.outcomes(rows_a, np.array([2, 0]), t)[1],
                                  b.outcomes(rows_b, np.array([2, 0]), t)[1])


def test_outcomes_have_the_tables_probabilities():
    p = np.array([[0.25, 0.8]])
    w = TableWorld(p, 1, 4, max_trials=20000, runs=(0,))
    t = np.arange(20000)
    hits = w.outcomes(np.zeros(20000, int), np.ones(20000, int), t)[0]
    assert hits.mean() == pytest.approx(0.8, abs=0.01)


def test_every_learner_sees_the_same_decoded_throws_of_the_same_action():
    w = world()
    seen = {}

    def make(name):
        def factory(n_rows, reward):
            seen[name] = Fixed(n_rows, [1])
            return seen[name]
        return LearnerSpec(name, factory)

    run_learners([(make("a"), 0.8, 0), (make("b"), 0.8, 0)], w,
                 TableEvaluator(w.success_probability), batch=0, budgets=[30], rng_seed=7,
                 learner_kind=5)
    np.testing.assert_array_equal(np.stack(seen["a"].seen), np.stack(seen["b"].seen))


def test_the_channel_in_the_loop_has_the_asked_balanced_accuracy():
    p = np.full((1, 2), 0.5)
    w = TableWorld(p, 2, 4, max_trials=4000, runs=range(10))
    learner = {}

    def factory(n_rows, reward):
        learner["x"] = Fixed(n_rows, [0])
        return learner["x"]

    run_learners([(LearnerSpec("fixed", factory), 0.7, 0)], w, TableEvaluator(p), batch=0,
                 budgets=[4000], rng_seed=2, learner_kind=5)
    observed = np.stack(learner["x"].seen)  # (trials, rows)
    rows = np.arange(10)
    truth = np.stack([w.outcomes(rows, np.zeros(10, int), np.full(10, t))[0]
                      for t in range(4000)])
    e_plus, e_minus = channel_rates(0.7)
    assert np.mean(~observed[truth]) == pytest.approx(e_plus, abs=0.01)
    assert np.mean(observed[~truth]) == pytest.approx(e_minus, abs=0.01)


def test_a_learner_is_scored_by_its_planned_throw_on_the_evaluation_table():
    teach = np.array([[0.1, 0.9], [0.9, 0.1]])
    evaluate = np.array([[0.2, 0.8], [0.7, 0.3]])
    w = TableWorld(teach, 3, 4, max_trials=200, runs=(0, 1, 2))

    def factory(n_rows, reward):
        return LinearAutomaton(n_rows, 2, a=0.2, reward=reward)

    (result,) = run_learners([(LearnerSpec("lri", factory), 1.0, 4)], w, TableEvaluator(evaluate),
                             batch=0, budgets=[5, 200], rng_seed=3, learner_kind=5)
    assert result.planned_success[200].shape == (3, 2)
    np.testing.assert_allclose(result.planned_success[200], [[0.8, 0.7]] * 3)
    ratio = oracle_ratio(result.planned_success[200], np.array([0.8, 0.7]))
    np.testing.assert_allclose(ratio, 1.0)


def test_runs_are_reproducible_from_the_seed():
    def factory(n_rows, reward):
        return LinearAutomaton(n_rows, 3, reward=reward)
    spec = LearnerSpec("lri+surrogate", factory, "surrogate")
    out = [run_learners([(spec, 0.8, 2)], world(), TableEvaluator(np.ones((2, 3))), batch=1,
                        budgets=[10, 40], rng_seed=9, learner_kind=5)[0] for _ in range(2)]
    np.testing.assert_array_equal(out[0].planned_success[40], out[1].planned_success[40])


def test_ci95_is_scipy_s_percentile_bootstrap_and_stays_in_the_values_range():
    """Issue 25 item 6: a ratio of successes got the t-interval [-0.017, 0.162]."""
    v = np.array([0.8, 0.9, 0.85, 0.95, 0.7])
    mean, (lo, hi) = mean_and_ci95(v)
    ref = stats.bootstrap((v,), np.mean, method="percentile", rng=np.random.default_rng(0))
    assert mean == pytest.approx(v.mean())
    assert (lo, hi) == pytest.approx(tuple(ref.confidence_interval))
    assert mean_and_ci95(v) == (mean, (lo, hi))  # seeded
    mostly_zero = np.array([0.0] * 9 + [0.7])
    _, (lo, hi) = mean_and_ci95(mostly_zero)
    t_low = stats.t.interval(0.95, 9, loc=mostly_zero.mean(), scale=stats.sem(mostly_zero))[0]
    assert t_low < 0.0 <= lo < hi <= 0.7
    big = np.random.default_rng(3).normal(0.5, 0.1, 2000)  # near the t-interval when n is big
    _, (lo, hi) = mean_and_ci95(big)
    t = stats.t.interval(0.95, big.size - 1, loc=big.mean(), scale=stats.sem(big))
    assert (lo, hi) == pytest.approx(t, abs=0.002)
    assert mean_and_ci95([0.5]) == (0.5, (0.5, 0.5))
    assert mean_and_ci95([0.2, 0.2]) == (0.2, (0.2, 0.2))


def test_bad_input_is_refused():
    with pytest.raises(InputError, match="probabilities"):
        TableWorld(np.array([[1.5]]), 0, 4, 10, runs=(0,))
    with pytest.raises(InputError, match="max_trials"):
        world(max_trials=3).outcomes(np.array([0]), np.array([0]), np.array([3]))
    with pytest.raises(InputError, match="accuracy"):
        run_learners([(LearnerSpec("x", lambda n, r: Fixed(n, [0])), 0.5, 0)], world(),
                     TableEvaluator(np.ones((2, 3))), batch=0, budgets=[1], rng_seed=0,
                     learner_kind=5)
    with pytest.raises(InputError, match="reward"):
        LearnerSpec("x", lambda n, r: None, reward="bayes")


def test_the_binary_channel_decodes_as_decode_outcomes_and_uses_every_trial():
    from neurocoach.learn.compare import BinaryChannel
    from neurocoach.learn.noisy_rewards import decode_outcomes

    rng = np.random.default_rng(0)
    success, u = rng.random(500) < 0.4, rng.random(500)
    observed, used = BinaryChannel(0.8).decode(success, u)
    np.testing.assert_array_equal(observed, decode_outcomes(success, u, 0.2, 0.2))
    assert used.all()


def test_a_channel_is_an_accuracy_or_has_the_channel_attributes():
    from neurocoach.learn.compare import BinaryChannel, as_channel

    assert isinstance(as_channel(0.9), BinaryChannel) and as_channel(0.9).accuracy == 0.9
    with pytest.raises(InputError, match="drops_trials"):
        as_channel(type("Half", (), {"name": "x", "accuracy": 0.7, "false_alarm": 0.3,
                                     "miss": 0.3})())


def test_learners_are_chosen_by_name_and_group_on_the_command_line():
    from neurocoach.cli.learn import parse_channels, parse_learners
    from neurocoach.experiments.seed000.learn_compare import learner_groups

    groups = learner_groups()
    assert "ppo" in groups["deep"] and "ppo" not in groups["table"]
    assert set(groups["all"]) == set(groups["table"]) | set(groups["deep"])
    assert parse_learners("thompson, ppo,thompson") == ("thompson", "ppo")
    assert parse_learners("deep") == groups["deep"]
    with pytest.raises(InputError, match="--learners.*'rainbow'"):
        parse_learners("thompson,rainbow")
    assert parse_channels("eeg,binary") == ("eeg", "binary")
    with pytest.raises(InputError, match="--channels"):
        parse_channels("eeg,fmri")


def test_the_goal_is_judged_on_rows_of_100_runs_and_a_shorter_best_row_is_reported_apart():
    from neurocoach.experiments.seed000.learn_compare import goal_check

    def row(name, ratio, runs, family="table"):
        return {"learner": name, "decoder_accuracy": 0.9, "budget": 50, "oracle_ratio": ratio,
                "ci95": [ratio - 0.01, ratio + 0.01], "runs": runs, "channel": "binary",
                "family": family}

    rows = [row("pursuit", 0.91, 100), row("ppo", 0.97, 10, "deep"), row("seed-paper", 0.2, 100),
            {**row("pursuit", 0.99, 100), "channel": "eeg"}]
    goal = goal_check(rows)
    assert (goal["best_learner"], goal["met"], goal["runs"]) == ("pursuit", True, 100)
    assert goal["best_any_runs"]["learner"] == "ppo" and goal["deep_learners"]["ppo"]["runs"] == 10
    assert goal_check([row("ppo", 0.97, 10, "deep")])["met"] is False


def test_deep_learners_without_the_binary_channel_are_refused():
    from neurocoach.experiments.seed000.learn_compare import CompareConfig

    with pytest.raises(InputError, match="binary channel only"):
        CompareConfig(learners=("ppo", "thompson"), channels=("eeg",))
    with pytest.raises(InputError, match="channels"):
        CompareConfig(channels=("fmri",))
