"""Tabular Q-learning and the double estimators: the update, and van Hasselt's roulette."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.learn.tabular import DoubleQLearning, MaxminQLearning, QLearning

#: American roulette bets: (net payout, win probability); every bet loses 2/38 per dollar.
BETS = [(35, 1 / 38), (17, 2 / 38), (11, 3 / 38), (8, 4 / 38), (5, 6 / 38), (2, 12 / 38),
        (1, 18 / 38)]


def roulette(learner_cls, n_runs=30, n_steps=4000, seed=0):
    """van Hasselt (2010), sec. 4: one state, 170 bets that continue and one that leaves.

    Action 0 walks away (reward 0, episode ends); every bet returns the payout or -1 and
    the game goes on. With gamma = 0.95 the true value of the state is 0 (walk away),
    every bet's is below it. Behaviour is uniform (Q-learning is off-policy).
    """
    n_actions = 171
    payout = np.array([0.0] + [BETS[i % 7][0] for i in range(170)])
    win = np.array([0.0] + [BETS[i % 7][1] for i in range(170)])
    learner = learner_cls(n_runs, n_actions, discount=0.95, step_exponent=0.8)
    rng = np.random.default_rng(seed)
    rows = np.arange(n_runs)
    for _ in range(n_steps):
        a = rng.integers(n_actions, size=n_runs)
        wins = rng.random(n_runs) < win[a]
        r = np.where(a == 0, 0.0, np.where(wins, payout[a], -1.0))
        learner.learn_transitions(rows, a, r, next_states=rows, terminal=a == 0, rng=rng)
    return learner.q_.max(axis=1).mean()


def test_double_estimators_remove_q_learnings_overestimation_on_van_hasselts_roulette():
    q = roulette(QLearning)
    double = roulette(DoubleQLearning)
    maxmin = roulette(MaxminQLearning)
    assert q > 10.0  # the max over noisy bet values, bootstrapped: far above the true 0
    assert abs(double) < 3.0 and abs(double) < q / 10  # van Hasselt: close to the truth
    # two tables' minimum removes part of the bias only: 170 bets' noise is large
    assert double < maxmin < q / 2


def test_one_step_q_learning_tracks_the_mean_reward():
    learner = QLearning(1, 2, learning_rate=0.01)
    rng = np.random.default_rng(1)
    for _ in range(3000):
        learner.learn_transitions([0], [1], [float(rng.random() < 0.3)])
    # stationary SD of a constant-step average: sqrt(alpha / (2 - alpha) p (1 - p)) = 0.032
    assert learner.q_[0, 1] == pytest.approx(0.3, abs=0.1)
    assert learner.q_[0, 0] == 0.0


def test_epsilon_greedy_selects_with_its_stated_probability():
    learner = QLearning(20000, 4, epsilon=0.2)
    learner.tables_[0, :] = [0.1, 0.5, 0.5, 0.2]
    rng = np.random.default_rng(2)
    picks = learner.select(np.arange(20000), rng)
    expected = np.array([learner.greedy_probability([0], [a])[0] for a in range(4)])
    np.testing.assert_allclose(expected, [0.05, 0.45, 0.45, 0.05])
    np.testing.assert_allclose(np.bincount(picks, minlength=4) / len(picks), expected, atol=0.015)


def test_double_q_updates_one_table_per_trial():
    learner = DoubleQLearning(1, 2, learning_rate=1.0)
    learner.update([0], [1], [True], np.random.default_rng(3))
    assert sorted(learner.tables_[:, 0, 1].tolist()) == [0.0, 1.0]
    assert learner.q_[0, 1] == 0.5


def test_bad_input_is_refused():
    with pytest.raises(InputError, match="rng"):
        DoubleQLearning(1, 2).learn_transitions([0], [0], [1.0])
    with pytest.raises(InputError, match="rewards"):
        QLearning(1, 2).learn_transitions([0], [0], [np.nan])
    with pytest.raises(InputError, match="epsilon"):
        QLearning(1, 2, epsilon=1.5)
    with pytest.raises(InputError, match="step_exponent"):
        QLearning(1, 2, step_exponent=0.3)
    with pytest.raises(InputError, match="next_states"):
        QLearning(2, 2).learn_transitions([0], [0], [1.0], next_states=[5])
