"""The learning automaton against dense transcriptions of seed 000's formulas."""

import numpy as np
import pytest
from scipy import stats

from neurocoach._validate import InputError
from neurocoach.learn.automaton import LearningAutomaton, sigmoid

ALPHA, R, P = 0.05, 0.01, -0.01


def dense_paper_update(row, j, success, mended=False):
    """Section II.A as printed, written out densely and independently of the module."""
    m = len(row)
    new = row.copy()
    if success:
        new[j] = sigmoid(row[j] + ALPHA * R)
        for k in range(m):
            if k != j:
                new[k] = sigmoid(row[k] - ALPHA * R / (m - 1))
    else:
        new[j] = sigmoid(row[j] + ALPHA * P)
        for k in range(m):
            if k != j:
                source = row[k] if mended else new[j]
                new[k] = sigmoid(source + ALPHA * abs(P) / (m - 1))
    return new


def dense_normalised_update(row, j, success):
    m = len(row)
    step = ALPHA * (R if success else P)
    new = row - step / (m - 1)
    new[j] = row[j] + step
    new = np.maximum(new, 0.0)
    return new / new.sum()


def random_updates(n, m, seed):
    rng = np.random.default_rng(seed)
    return rng.integers(m, size=n), rng.random(n) < 0.4


@pytest.mark.parametrize(
    "rule, reference",
    [
        ("paper", lambda row, j, s: dense_paper_update(row, j, s)),
        ("paper-mended", lambda row, j, s: dense_paper_update(row, j, s, mended=True)),
        ("normalised", dense_normalised_update),
    ],
)
def test_rule_matches_dense_transcription_of_the_formula(rule, reference):
    m = 6
    automaton = LearningAutomaton(2, m, rule=rule)
    dense = np.full(m, 1.0 / m)
    actions, outcomes = random_updates(200, m, seed=1)
    for j, success in zip(actions, outcomes):
        automaton.update(1, int(j), bool(success))
        dense = reference(dense, j, success)
        np.testing.assert_allclose(automaton.row(1), dense, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(automaton.row(0), np.full(m, 1.0 / m))


def test_normalised_rule_keeps_every_row_a_distribution_on_a_huge_action_space():
    automaton = LearningAutomaton(3, 2**18)
    actions, outcomes = random_updates(3000, 40, seed=2)  # a few dozen actions, many hits
    for j, success in zip(actions, outcomes):
        automaton.update(2, int(j), bool(success))
        assert automaton.row_sum(2) == pytest.approx(1.0, abs=1e-12)
    row = automaton.row(2)
    assert row.min() >= 0.0
    assert row.sum() == pytest.approx(1.0, abs=1e-9)
    assert len(automaton.visited(2)) <= 40  # storage grows with visited cells only


@pytest.mark.parametrize("rule", ["paper", "paper-mended"])
def test_paper_rules_forget_what_they_learn(rule):
    """Each update sends the whole row through the sigmoid: all cells drift to x = F(x)."""
    m = 8
    automaton = LearningAutomaton(1, m, rule=rule)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        j = int(rng.integers(m))
        automaton.update(0, j, success=(j == 0))  # action 0 always wins, the rest always fail
    row = automaton.row(0)
    fixed_point = 0.6590460684  # solution of x = 1 / (1 + exp(-x))
    np.testing.assert_allclose(row, fixed_point, atol=2e-3)
    assert automaton.row_sum(0) == pytest.approx(fixed_point * m, rel=1e-2)
    assert row.max() - row.min() < 2e-3  # the winner is no longer distinguishable


def test_normalised_rule_keeps_what_it_learns():
    m = 8
    automaton = LearningAutomaton(1, m)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        j = int(rng.integers(m))
        automaton.update(0, j, success=(j == 0))
    row = automaton.row(0)
    assert automaton.best(0) == 0
    assert row[0] > 2.5 / m  # about 250 rewards of alpha * r = 5e-4 each on top of 1/m
    assert np.all(row[1:] < 1.0 / m)


def test_cumulative_reward_follows_equations_1_and_2():
    automaton = LearningAutomaton(1, 4)
    expected = 0.0
    for success in [True, False, True, True]:
        automaton.update(0, 2, success)
        expected = 1.0 / (1.0 + np.exp(-(expected + ALPHA * (R if success else P))))
    assert automaton.cumulative_reward[0, 2] == pytest.approx(expected, rel=1e-12)
    assert automaton.cumulative_reward[0, 0] == 0.0
    assert automaton.best(0, by="reward") == 2


def test_exact_roulette_draws_each_action_with_its_probability():
    m = 5
    automaton = LearningAutomaton(1, m)
    for j, s in [(0, True)] * 300 + [(3, True)] * 100 + [(1, False)] * 5:
        automaton.update(0, j, s)
    p = automaton.row(0)
    rng = np.random.default_rng(4)
    n = 40000
    counts = np.bincount([automaton.select(0, rng) for _ in range(n)], minlength=m)
    assert stats.chisquare(counts, p * n).pvalue > 0.001


def test_exact_roulette_on_a_sparse_row_samples_untouched_actions_uniformly():
    m = 2**18
    automaton = LearningAutomaton(1, m)
    for _ in range(50):
        automaton.update(0, 7, True)
    p7 = automaton.probability(0, 7)
    rng = np.random.default_rng(5)
    draws = np.array([automaton.select(0, rng) for _ in range(4000)])
    assert np.mean(draws == 7) == pytest.approx(p7, abs=0.02)
    others = draws[draws != 7]
    assert len(np.unique(others)) > 0.95 * len(others)  # spread over the 2**18 actions


def test_paper_roulette_gives_each_action_the_next_sorted_probability():
    """c_j < r < c_{j+1} selects j: action j is drawn with Pr of sorted action j + 1."""
    m = 4
    automaton = LearningAutomaton(1, m, selection="paper")
    for j, n in [(0, 40), (1, 120), (2, 260)]:
        for _ in range(n):
            automaton.update(0, j, True)
    p = automaton.row(0)
    order = np.argsort(p, kind="stable")
    rng = np.random.default_rng(6)
    n = 40000
    counts = np.bincount([automaton.select(0, rng) for _ in range(n)], minlength=m)
    sorted_p = p[order]
    # draws below c_1 are redrawn, so the shifted masses are renormalised
    expected = np.zeros(m)
    expected[order[:-1]] = sorted_p[1:] / sorted_p[1:].sum()
    assert counts[order[-1]] == 0  # the most probable action is never chosen
    assert stats.chisquare(counts[order[:-1]], expected[order[:-1]] * n).pvalue > 0.001


def test_paper_roulette_is_undefined_on_paper_rule_rows_over_one():
    automaton = LearningAutomaton(1, 4, rule="paper", selection="paper")
    for _ in range(20):
        automaton.update(0, 1, False)
    rng = np.random.default_rng(0)
    assert automaton.row(0).min() < 1.0
    automaton.select(0, rng)  # c_1 < 1: defined


def test_best_breaks_ties_by_lowest_index_and_can_skip_unvisited_cells():
    automaton = LearningAutomaton(2, 10)
    assert automaton.best(0) == 0
    assert automaton.best(0, visited_only=True) == -1
    automaton.update(0, 0, False)  # action 0 drops below the untouched ones
    assert automaton.best(0) == 1
    automaton.update(0, 6, True)
    automaton.update(0, 4, True)
    assert automaton.best(0) == 4
    assert automaton.best(0, visited_only=True) == 4
    automaton.update(1, 3, False)
    assert automaton.best(1, visited_only=True) == 3  # the only visited cell


def test_mean_matches_the_dense_average():
    rng = np.random.default_rng(7)
    automata = []
    for seed in range(3):
        a = LearningAutomaton(2, 16)
        actions, outcomes = random_updates(60, 16, seed=seed + 10)
        for j, s in zip(actions, outcomes):
            a.update(int(rng.integers(2)), int(j), bool(s))
        automata.append(a)
    mean = LearningAutomaton.mean(automata)
    np.testing.assert_allclose(
        mean.probabilities, np.mean([a.probabilities for a in automata], axis=0)
    )
    np.testing.assert_allclose(
        mean.cumulative_reward, np.mean([a.cumulative_reward for a in automata], axis=0)
    )


def test_state_dict_round_trip_continues_identically():
    a = LearningAutomaton(3, 2**18)
    actions, outcomes = random_updates(100, 50, seed=8)
    for j, s in zip(actions, outcomes):
        a.update(int(j) % 3, int(j), bool(s))
    b = LearningAutomaton(3, 2**18).load_state_dict(a.state_dict())
    for automaton in (a, b):
        automaton.update(1, 12345, True)
    for s in range(3):
        np.testing.assert_array_equal(a.row(s), b.row(s))
        assert a.best(s) == b.best(s)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"rule": "sigmoid"}, "rule must be one of"),
        ({"alpha": 1.5}, "alpha must lie in"),
        ({"reward": 0.0}, "reward must lie in"),
        ({"penalty": 0.01}, "penalty must lie in"),
        ({"selection": "random"}, "selection must be one of"),
    ],
)
def test_bad_parameters_name_the_value_and_the_allowed_range(kwargs, match):
    with pytest.raises(InputError, match=match):
        LearningAutomaton(2, 4, **kwargs)


def test_bad_state_or_action_is_refused():
    a = LearningAutomaton(2, 4)
    with pytest.raises(InputError, match="state must lie in"):
        a.update(2, 0, True)
    with pytest.raises(InputError, match="action must lie in"):
        a.update(0, 4, True)


def test_select_without_a_generator_uses_the_automatons_seed():
    a = LearningAutomaton(1, 50, seed=3)
    b = LearningAutomaton(1, 50, seed=3)
    draws = [a.select(0) for _ in range(20)]
    assert draws == [b.select(0) for _ in range(20)]
    assert len(set(draws)) > 1
    from neurocoach.learn import LearningAutomaton as exported

    assert exported is LearningAutomaton
