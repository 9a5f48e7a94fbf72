"""Linear, pursuit, factored and the seed's dense automata: formulas and convergence."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.learn.factored import FactoredAutomaton
from neurocoach.learn.linear_automata import LinearAutomaton, lri_step, lrp_step
from neurocoach.learn.pursuit import PursuitAutomaton
from neurocoach.learn.seed_rules import DenseSeedAutomaton, SeedAutomatonLearner


def play(learner, theta, n_trials, seed):
    """Rows are independent copies of one stationary Bernoulli bandit with arms theta."""
    rng = np.random.default_rng(seed)
    rows = np.arange(learner.n_states)
    for _ in range(n_trials):
        a = learner.select(rows, rng)
        learner.update(rows, a, rng.random(len(rows)) < theta[a], rng)
    return learner


def test_lri_step_is_the_textbook_formula():
    p = np.array([[0.2, 0.3, 0.5]])
    out = lri_step(p, np.array([1]), np.array([1.0]), 0.1)
    np.testing.assert_allclose(out, [[0.18, 0.37, 0.45]])
    np.testing.assert_allclose(lri_step(p, np.array([1]), np.array([0.0]), 0.1), p)


def test_lrp_step_moves_mass_away_from_a_penalised_action_and_keeps_the_sum():
    p = np.array([[0.2, 0.3, 0.5]])
    out = lrp_step(p, np.array([2]), np.array([0.0]), 0.1, 0.05)
    # P_j <- (1 - b) P_j ; P_k <- P_k + b (1/(m-1) - P_k)
    np.testing.assert_allclose(out, [[0.2 + 0.05 * (0.5 - 0.2), 0.3 + 0.05 * (0.5 - 0.3),
                                      0.5 * 0.95]])
    assert out.sum() == pytest.approx(1.0)


def test_surrogate_rewards_outside_the_unit_interval_stay_on_the_simplex():
    p = np.array([[0.001, 0.999]])
    out = lri_step(p, np.array([0]), np.array([-0.5]), 0.5)
    assert np.all(out >= 0) and out.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("make", [
    lambda n: LinearAutomaton(n, 4, scheme="lri", a=0.05),
    lambda n: LinearAutomaton(n, 4, scheme="lrp", a=0.05, b=0.005),
    lambda n: PursuitAutomaton(n, 4, rate=0.05),
])
def test_automata_learn_the_best_arm_of_a_known_bandit(make):
    theta = np.array([0.2, 0.4, 0.8, 0.5])
    learner = play(make(200), theta, 600, seed=1)
    plans = learner.plan(np.random.default_rng(0))
    assert np.mean(plans == 2) > 0.9
    assert learner.action_probabilities()[:, 2].mean() > 0.6


def test_lri_converges_by_its_documented_criterion():
    learner = play(LinearAutomaton(50, 3, a=0.1), np.array([0.1, 0.9, 0.3]), 800, seed=2)
    assert learner.converged().mean() > 0.9
    assert np.all(learner.probabilities_.max(axis=1)[learner.converged()] >= 0.95)


@pytest.mark.parametrize("scheme, share", [("lri", 0.9), ("pursuit", 0.7)])
def test_factored_team_learns_a_separable_product_bandit_in_few_trials(scheme, share):
    dims = (4, 3, 5)
    factors = [np.array([0.3, 0.9, 0.5, 0.4]), np.array([0.6, 0.2, 1.0]),
               np.array([0.5, 0.7, 1.0, 0.3, 0.6])]
    theta = np.einsum("i,j,k->ijk", *factors).ravel()  # 60 cells, best (1, 2, 2)
    assert theta.mean() / theta.max() < 0.25  # what a random cell gets
    learner = play(FactoredAutomaton(200, dims, scheme=scheme, rate=0.1), theta, 300, seed=3)
    plan = learner.plan(np.random.default_rng(0))
    assert theta[plan].mean() / theta.max() > share


def test_factored_automaton_learns_18_binary_dimensions_in_the_seeds_trial_count():
    dims = (2,) * 18
    good = np.random.default_rng(4).integers(2, size=18)
    learner = FactoredAutomaton(40, dims, scheme="lri", rate=0.05)
    rng = np.random.default_rng(5)
    rows = np.arange(40)
    for _ in range(500):
        a = learner.select(rows, rng)
        matches = (learner.levels(a) == good).mean(axis=1)  # fraction of right dimensions
        learner.update(rows, a, rng.random(40) < matches**2, rng)
    plans = learner.levels(learner.plan(np.random.default_rng(0)))
    # each dimension moves success by 1/18 only: ~0.89 right is what 250 trials per level
    # can tell apart (z = 0.056 / 0.045); a rule that learns nothing gets 0.5
    assert (plans == good).mean() > 0.8


def test_factored_joint_index_is_mixed_radix_with_the_first_dimension_most_significant():
    learner = FactoredAutomaton(1, (3, 4, 2))
    assert learner.joint_index(np.array([[2, 1, 1]]))[0] == 2 * 8 + 1 * 2 + 1
    np.testing.assert_array_equal(learner.levels([19]), [[2, 1, 1]])
    assert learner.action_probability([0], [19])[0] == pytest.approx(1 / 24)


@pytest.mark.parametrize("rule", ["paper", "paper-mended", "normalised"])
def test_dense_seed_rules_match_the_closed_loops_automaton(rule):
    m, n_rows = 7, 3
    dense = DenseSeedAutomaton(n_rows, m, rule=rule)
    sparse = LearningAutomaton(n_rows, m, rule=rule)
    rng = np.random.default_rng(6)
    for _ in range(300):
        a = rng.integers(m, size=n_rows)
        ok = rng.random(n_rows) < 0.4
        dense.update(np.arange(n_rows), a, ok)
        for s in range(n_rows):
            sparse.update(s, int(a[s]), bool(ok[s]))
    np.testing.assert_allclose(dense.probabilities_, sparse.probabilities, rtol=1e-10, atol=1e-13)
    np.testing.assert_array_equal(dense.plan(), [sparse.best(s) for s in range(n_rows)])


def test_seed_wrapper_runs_the_closed_loops_automaton_on_2_to_the_18_cells():
    learner = SeedAutomatonLearner(2, 2**18)
    rng = np.random.default_rng(7)
    a = learner.select(np.arange(2), rng)
    learner.update(np.arange(2), a, np.array([True, False]))
    plan = learner.plan()
    assert plan[0] == a[0]  # the one rewarded cell is the most probable
    assert learner.automaton.row_sum(1) == pytest.approx(1.0)


def test_bad_input_is_refused_with_the_parameter_named():
    with pytest.raises(InputError, match="scheme"):
        LinearAutomaton(2, 3, scheme="lrx")
    with pytest.raises(InputError, match="sum to 1"):
        LinearAutomaton(2, 3, initial=[0.5, 0.5, 0.5])
    with pytest.raises(InputError, match="initial must have shape"):
        LinearAutomaton(2, 3, initial=np.ones((3, 3)) / 3)
    learner = LinearAutomaton(2, 3)
    with pytest.raises(InputError, match="actions must lie"):
        learner.update([0, 1], [0, 3], [True, False])
    with pytest.raises(InputError, match="NaN"):
        learner.update([0, 1], [0, 1], [1.0, np.nan])
    with pytest.raises(InputError, match="distinct"):
        learner.update([1, 1], [0, 1], [True, False])
    with pytest.raises(InputError, match="rate"):
        PursuitAutomaton(2, 3, rate=0.0)
    with pytest.raises(InputError, match="dims"):
        FactoredAutomaton(2, (3, 1))
    with pytest.raises(InputError, match="rule"):
        DenseSeedAutomaton(2, 3, rule="sigmoid")


@pytest.mark.parametrize("m", [5, 5000])
def test_rows_are_sampled_with_their_probabilities(m):
    from scipy import stats

    from neurocoach.learn._common import random_argmax, sample_rows

    rng = np.random.default_rng(8)
    p = np.zeros(m)
    p[[0, 2, 4]] = [0.2, 0.5, 0.3]
    draws = sample_rows(np.tile(p, (30000 if m == 5 else 3000, 1)), rng)
    counts = np.bincount(draws, minlength=m)[[0, 2, 4]]
    assert counts.sum() == len(draws)  # never an action of probability 0
    assert stats.chisquare(counts, p[[0, 2, 4]] * len(draws)).pvalue > 0.001
    ties = random_argmax(np.tile([1.0, 3.0, 3.0, 0.0], (20000, 1)), rng)
    assert set(np.unique(ties)) == {1, 2}
    assert np.mean(ties == 1) == pytest.approx(0.5, abs=0.02)
